"""Learning the Playroom's model from a modest data set: partitions, factors, preconditions."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.domains import make_domain
from kinesym.domains.playroom import LIGHT, MUSIC, offset_index
from kinesym.errors import ModelFileError
from kinesym.symbols import SymbolicModel, collect, learn_model

N = 10_000


@pytest.fixture(scope="module")
def learned():
    data = collect(make_domain("playroom"), N, seed=0)
    return data, learn_model(data, seed=0)


def _partitions(model, option):
    return [p for p in model.partitions if p["option"] == option]


def test_deterministic_options_have_the_expected_masks(learned):
    data, model = learned
    hand = sorted(offset_index("hand", o) + k for o in ("light", "red", "green", "ball", "bell") for k in (0, 1))
    moves = _partitions(model, "move_hand_light")
    assert moves and all(p["mask"] == hand for p in moves)
    sizes = sorted(p["n_samples"] for p in moves)
    assert sizes[-1] >= 0.85 * sum(sizes)  # one subgoal ("hand at the switch") holds nearly all
    toggles = _partitions(model, "interact_light")
    assert len(toggles) == 2 and all(p["mask"] == [LIGHT] for p in toggles)
    assert {p["mask"][0] for p in _partitions(model, "interact_green")} == {MUSIC}
    assert model.stats["n_samples"] == N and model.stats["n_partitions"] == len(model.partitions)


def test_light_and_music_are_factors_of_their_own(learned):
    _, model = learned
    assert (LIGHT,) in model.factors and (MUSIC,) in model.factors
    light = model.factors.index((LIGHT,))
    means = sorted(float(s.examples.mean()) for s in model.factor_symbols(light))
    assert means == pytest.approx([0.0, 1.0])
    assert all(s.name.startswith("light_s") for s in model.factor_symbols(light))


def test_green_button_requires_the_light_on(learned):
    _, model = learned
    light_on = next(s.name for s in model.factor_symbols(model.factors.index((LIGHT,))) if s.examples.mean() > 0.5)
    ops = [op for op in model.operators if op.option == "interact_green"]
    assert ops
    assert all(light_on in op.precondition for op in ops)
    assert all(sum(o.probability for o in op.outcomes) <= 1.0 for op in model.operators)


def test_abstract_state_holds_the_effect_symbols_of_visited_states(learned):
    data, model = learned
    env = make_domain("playroom")
    hits = total = 0
    for seed in range(5):
        s = env.reset(100 + seed)
        for option in ("move_hand_light", "move_eye_light", "interact_light", "move_marker_bell"):
            s, *_ = env.step(option)
        state = model.abstract_state(s)
        light = model.factors.index((LIGHT,))
        on = [sym.name for sym in model.factor_symbols(light) if sym.examples.mean() > 0.5]
        hits += on[0] in state
        total += 1
    assert hits == total


def test_save_load_round_trip_and_bad_files(learned, tmp_path):
    data, model = learned
    model.save(tmp_path / "m")
    back = SymbolicModel.load(tmp_path / "m")
    assert back.operators == model.operators and back.factors == model.factors
    for s in data.s_next[:50]:
        assert back.abstract_state(s) == model.abstract_state(s)
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "model.npz").write_bytes(b"not a zip")
    with pytest.raises(ModelFileError):
        SymbolicModel.load(tmp_path / "bad")
    with pytest.raises(ModelFileError):
        SymbolicModel.load(tmp_path / "missing")
    probs = model.symbol_probabilities(data.s[0])
    assert set(probs) == {s.name for s in model.symbols} and all(0 <= p <= 1 for p in probs.values())
    assert np.isfinite(list(probs.values())).all()
