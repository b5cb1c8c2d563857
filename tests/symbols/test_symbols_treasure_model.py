"""The Treasure Game's learned model covers the intended route, step by step."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from kinesym.domains import make_domain
from kinesym.domains import treasure_level as lv
from kinesym.symbols import collect, learn_model

_route = importlib.util.spec_from_file_location(
    "treasure_route", Path(__file__).parents[1] / "domains" / "test_treasure_route.py")
ROUTE = importlib.util.module_from_spec(_route)
_route.loader.exec_module(ROUTE)


@pytest.fixture(scope="module")
def model():
    return learn_model(collect(make_domain("treasure"), 16_000, seed=0), seed=0)


def test_factors_separate_position_handles_and_objects(model):
    names = [tuple(model.state_names[v] for v in f) for f in model.factors]
    for var in ("player_x", "player_y", "handle1", "handle2", "bolt"):
        assert (var,) in names
    assert len(model.factor_symbols(model.factors.index((model.state_names.index("bolt"),)))) == 2


def test_every_route_step_has_an_operator_predicting_its_abstract_outcome(model):
    env = make_domain("treasure")
    s = env.reset(7)
    covered = steps = 0
    for option in ROUTE.ROUTE:
        while True:
            before = model.abstract_state(s)
            ops = [op for op in model.operators if op.option == option and op.precondition <= before]
            s, _, _, info = env.step(option)
            after = model.abstract_state(s)
            steps += 1
            covered += any((before - o.delete) | o.add == after for op in ops for o in op.outcomes)
            if option == "interact" and lv.cell_of(s[0] * lv.WIDTH_PX, s[1] * lv.HEIGHT_PX) != lv.BOLT \
                    and not info["flipped"]:
                continue
            break
    assert env.is_goal(s)
    assert covered >= steps - 2  # at most two steps the model does not predict exactly
