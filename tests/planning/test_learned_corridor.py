"""Learn the corridor with kinesym.symbols, write its (P)PDDL, plan and execute — end to end."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.errors import PlanningError
from kinesym.planning import OpenLoopController, evaluate, make_controller, plan
from kinesym.planning.prediction import predicted_success
from kinesym.planning.problem_io import load_problem
from kinesym.symbols import collect, learn_model
from kinesym.symbols.ppddl import abstraction, write_planning_files


@pytest.fixture(scope="module")
def learned(tmp_path_factory, corridor_cls):
    Corridor = corridor_cls  # noqa: N806 - a class
    data = collect(Corridor(), 1500, seed=0, backend="sequential")
    model = learn_model(data, seed=0, domain=Corridor())
    out = tmp_path_factory.mktemp("corridor_model")
    paths = write_planning_files(model, out, domain=Corridor(), seed=0, data=data)
    problem, meta = load_problem(paths["problem.json"])
    names = {m: p for p, m in meta["symbols"].items()}
    yield {
        "model": model,
        "problem": problem,
        "meta": meta,
        "paths": paths,
        "abstract": abstraction(model, names),
        "domain": Corridor,
    }


def _symbol_for(learned, s, factor_var):
    """The PDDL name of the symbol over variable ``factor_var`` holding in state ``s``."""
    model = learned["model"]
    names = {m: p for p, m in learned["meta"]["symbols"].items()}
    return next(
        names[x] for x in model.abstract_state(s) if model.symbol(x).variables == (factor_var,)
    )


def test_learned_operators_are_the_corridors(learned):
    problem = learned["problem"]
    options = {op.option for op in problem.operators}
    assert {"to_home", "to_key", "to_door", "drop", "open", "to_goal"} <= options
    key_held = _symbol_for(learned, np.array([0.1, 1.0, 0.0]), 1)
    at_door = _symbol_for(learned, np.array([0.55, 1.0, 0.0]), 0)
    door_open = _symbol_for(learned, np.array([0.55, 1.0, 1.0]), 2)
    (open_op,) = [op for op in problem.operators if op.option == "open"]
    assert {key_held, at_door} <= open_op.precondition
    # the door opens with probability 0.8 and otherwise sticks (nothing changes): both
    # outcomes are learned, with their true probabilities, and no mass is left for failure
    learned_p = {o.add: o.probability for o in open_op.outcomes}
    assert set(learned_p) == {frozenset({door_open}), frozenset()}
    assert learned_p[frozenset({door_open})] == pytest.approx(0.8, abs=0.06)
    assert learned_p[frozenset()] == pytest.approx(0.2, abs=0.06)
    assert sum(learned_p.values()) == pytest.approx(1.0, abs=1e-9)
    to_goal = [op for op in problem.operators if op.option == "to_goal"]
    assert all({door_open, at_door} <= op.precondition for op in to_goal)
    assert learned["meta"]["init"]["frequency"] == 1.0  # every start is "home, no key"


def test_ppddl_file_has_one_action_per_learned_operator(learned):
    text = learned["paths"]["domain.ppddl"].read_text()
    assert text.count("(:action ") == len(learned["problem"].operators)
    assert "(probabilistic" in text
    # the remainder of an operator's outcome mass is written as an explicit failure outcome
    incomplete = [op for op in learned["problem"].operators
                  if sum(o.probability for o in op.outcomes) < 1 - 1e-4]
    assert ("(not (notfailed))" in text) == bool(incomplete)


@pytest.mark.parametrize("planner", ["vi", "fd", "pyperplan"])
def test_every_planner_plans_key_door_open_goal(learned, planner):
    result = plan(learned["problem"], planner)
    options = [
        next(op.option for op in learned["problem"].operators if op.name == n) for n in result.plan
    ]
    assert options[0] == "to_key" and options[-2:] == ["open", "to_goal"]
    assert "to_door" in options
    assert 0.5 < result.success_probability <= 1.0


@pytest.mark.parametrize("planner", ["vi", "fd"])
def test_closed_loop_execution_of_the_learned_model_reaches_the_goal(learned, planner):
    report = evaluate(
        learned["domain"](),
        make_controller(learned["problem"], planner),
        learned["abstract"],
        trials=20,
        seed=500,
    )
    assert report.success_rate >= 0.9, report.reasons


@pytest.mark.parametrize("planner", ["vi", "fd"])
def test_predicted_success_matches_closed_loop_execution(learned, planner):
    problem = learned["problem"]
    report = evaluate(
        learned["domain"](), make_controller(problem, planner), learned["abstract"],
        trials=30, seed=700,
    )
    predicted = predicted_success(problem, [e.start for e in report.episodes], planner)
    # retrying a sticking door is modelled: the model expects (almost) every episode to succeed
    assert predicted == pytest.approx(report.success_rate, abs=0.10)
    assert predicted > 0.9


def test_predicted_success_of_a_fixed_plan_is_its_open_loop_rate(learned):
    problem = learned["problem"]
    ops = [next(op for op in problem.operators if op.name == n) for n in plan(problem, "fd").plan]
    report = evaluate(
        learned["domain"](), OpenLoopController(ops), learned["abstract"], trials=40, seed=900
    )
    predicted = predicted_success(problem, [e.start for e in report.episodes], plan=ops)
    assert predicted == pytest.approx(0.8, abs=0.07)  # one door attempt
    assert predicted == pytest.approx(report.success_rate, abs=0.15)


def test_open_loop_is_worse_than_closed_loop_when_the_door_sticks(learned):
    problem = learned["problem"]
    ops = [next(op for op in problem.operators if op.name == n) for n in plan(problem, "fd").plan]
    report = evaluate(
        learned["domain"](), OpenLoopController(ops), learned["abstract"], trials=30, seed=500
    )
    assert 0.5 <= report.success_rate < 1.0  # one door attempt: succeeds ~80 % of the time


def test_goal_is_grounded_to_the_behind_the_door_symbol(learned):
    behind = _symbol_for(learned, np.array([0.9, 1.0, 1.0]), 0)
    assert learned["problem"].goal == {behind}
    assert learned["meta"]["goal_source"].startswith("grounded from")


def test_bad_goals_raise_but_domain_files_are_written(learned, tmp_path):
    model, corridor = learned["model"], learned["domain"]
    with pytest.raises(PlanningError, match="not symbols of the model"):
        write_planning_files(model, tmp_path / "a", domain=corridor(), goal=["no_such_symbol"])
    with pytest.raises(PlanningError, match="no goal states"):
        write_planning_files(
            model,
            tmp_path / "b",
            domain=corridor(),
            goal_states=np.zeros((0, 3)),
            n_goal_episodes=0,
        )
    assert (tmp_path / "b" / "domain.ppddl").is_file() and not (
        tmp_path / "b" / "problem.pddl"
    ).exists()
