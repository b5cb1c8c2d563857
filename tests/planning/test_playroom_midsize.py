"""Playroom at a mid sample count: the learned model's own goal (the monkey cries) is planned for.

5 000 random-option samples hold only two crying transitions (in two episodes) and 14
episodes. Before the fix the crying option was skipped as too small, so no factor held
``cry`` and the goal was grounded to necessary conditions (plans stopped short), and small
start-state partitions made layout-specific symbols no other episode could satisfy.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from kinesym.domains import make_domain
from kinesym.errors import PlanningError
from kinesym.planning import evaluate, make_controller, plan
from kinesym.planning.problem_io import load_problem
from kinesym.symbols import collect, learn_model
from kinesym.symbols.ppddl import (
    abstraction,
    ground_goal,
    unmodelled_goal_variables,
    write_planning_files,
)

CRY = 32  # index of "cry" in the Playroom state


@pytest.fixture(scope="module")
def midsize(tmp_path_factory):
    data = collect(make_domain("playroom"), 5000, seed=0)
    model = learn_model(data, seed=0)
    out = tmp_path_factory.mktemp("playroom_5k")
    write_planning_files(model, out, domain=make_domain("playroom"), seed=0, data=data)
    return data, model, out


def test_the_rare_crying_effect_gets_its_own_factor_and_goal(midsize):
    data, model, out = midsize
    crying = np.flatnonzero((data.s_next[:, CRY] > 0.5) & (data.s[:, CRY] < 0.5))
    assert 2 <= crying.size < 5  # fewer than min_samples: the case the fix is about
    assert (CRY,) in [tuple(f) for f in model.factors]
    pb, meta = load_problem(out / "problem.json")
    goal = {meta["symbols"][g] for g in pb.goal}
    assert goal and all(model.symbol(g).variables == (CRY,) for g in goal)


def test_the_plan_reaches_the_real_goal_closed_loop(midsize):
    _, model, out = midsize
    pb, meta = load_problem(out / "problem.json")
    result = plan(pb, "vi")
    assert result.success_probability > 0.0 and result.plan[-1].startswith("interact_ball")
    abstract = abstraction(model, {m: p for p, m in meta["symbols"].items()})
    report = evaluate(make_domain("playroom"), make_controller(pb, "vi"), abstract, trials=3, seed=1)
    assert report.success_rate >= 2 / 3, report.reasons


def test_a_goal_variable_without_a_factor_is_refused_not_approximated():
    model = SimpleNamespace(factors=[(0,)], state_names=["light", "cry"])
    goal_states = np.array([[1.0, 1.0], [0.0, 1.0]])
    others = np.array([[1.0, 0.0], [0.0, 0.0]])
    assert unmodelled_goal_variables(model, goal_states, others) == ["cry"]
    assert unmodelled_goal_variables(SimpleNamespace(factors=[(0,), (1,)], state_names=["light", "cry"]),
                                     goal_states, others) == []
    with pytest.raises(PlanningError, match="cry"):
        ground_goal(model, goal_states, others)
