"""Closed- and open-loop execution of plans in the corridor simulator."""

from __future__ import annotations

import pytest

from kinesym.errors import InvalidParameterError, PlanningError
from kinesym.planning import execute, planner
from kinesym.planning.planfile import read_plan_file, write_plan_file
from kinesym.types import Operator, Outcome, PlanningProblem


@pytest.mark.parametrize("name", ["vi", "fd"])
def test_closed_loop_reaches_goal_every_time(corridor, problem, abstract, name):
    report = execute.evaluate(
        corridor, planner.make_controller(problem, name), abstract, trials=25, seed=3
    )
    assert report.success_rate == 1.0
    assert report.reasons == {"goal": 25}
    # 4 options plus the retries of the 0.8-reliable door
    assert 4.0 <= report.mean_options < 5.0


def test_open_loop_plan_file_fails_when_the_door_sticks(tmp_path, corridor, problem, abstract):
    result = planner.plan(problem, "fd")
    path = write_plan_file(tmp_path / "plan.txt", problem, result.actions)
    text = path.read_text()
    assert text.splitlines()[0] == "(to_key_0__o0)" and text.rstrip().endswith("(general cost)")
    ops = read_plan_file(path, problem)
    assert [op.name for op in ops] == result.plan
    report = execute.evaluate(
        corridor, planner.OpenLoopController(ops), abstract, trials=40, seed=0
    )
    # the plan succeeds iff the single door attempt works (p = 0.8); 40 trials: well inside [0.55, 0.97]
    assert 0.55 <= report.success_rate <= 0.97
    assert set(report.reasons) <= {"goal", "option unavailable: to_goal"}
    assert report.replans == 0


def test_execution_is_reproducible_from_the_seed(corridor, problem, abstract):
    ops = [
        next(op for op in problem.operators if op.name == n)
        for n in planner.plan(problem, "pyperplan").plan
    ]
    a = execute.evaluate(corridor, planner.OpenLoopController(ops), abstract, trials=10, seed=7)
    b = execute.evaluate(corridor, planner.OpenLoopController(ops), abstract, trials=10, seed=7)
    assert [e.success for e in a.episodes] == [e.success for e in b.episodes]
    assert a.mean_reward == b.mean_reward


def test_plan_success_probability_counts_inapplicable_steps(problem):
    ops = {op.name: op for op in problem.operators}
    # skipping the key makes "open" inapplicable: probability 0
    assert (
        planner.plan_success_probability(
            problem, [ops["to_door_0"], ops["open_0"], ops["to_goal_0"]], problem.init
        )
        == 0.0
    )
    # a second "open" is inapplicable once the door opened: only "fail, then succeed" survives
    plan = [ops[n] for n in ("to_key_0", "to_door_1", "open_0", "open_0", "to_goal_0")]
    assert planner.plan_success_probability(problem, plan, problem.init) == pytest.approx(0.2 * 0.8)


def test_bad_plan_file_and_trials(tmp_path, corridor, problem, abstract):
    bad = tmp_path / "bad.txt"
    bad.write_text("(to_key_0)\n(fly_away)\n")
    with pytest.raises(PlanningError, match="fly_away"):
        read_plan_file(bad, problem)
    with pytest.raises(InvalidParameterError, match="trials"):
        execute.evaluate(corridor, planner.OpenLoopController([]), abstract, trials=0)


@pytest.mark.parametrize("name", ["vi", "fd"])
def test_a_wrong_precondition_is_blocked_and_planned_around(corridor, problem, abstract, name):
    # the model wrongly believes the goal is one walk away from home
    shortcut = Operator(
        "shortcut",
        "to_goal",
        frozenset({"x_start"}),
        (Outcome(1.0, frozenset({"x_goal"}), frozenset({"x_start"}), -2.0),),
    )
    pb = PlanningProblem(
        problem.name, problem.predicates, (shortcut, *problem.operators), problem.init, problem.goal
    )
    assert planner.plan(pb, name).plan == ["shortcut"]
    report = execute.evaluate(
        corridor, planner.make_controller(pb, name), abstract, trials=10, seed=0
    )
    assert report.success_rate == 1.0
    blind = execute.evaluate(
        corridor, planner.OpenLoopController([shortcut]), abstract, trials=3, seed=0
    )
    assert blind.success_rate == 0.0 and blind.reasons == {"option unavailable: to_goal": 3}


def test_an_option_that_never_does_what_the_model_says_is_blocked_after_repeats(
    corridor, problem, abstract
):
    # the model wrongly believes walking home picks up the key (cheaper than fetching it)
    fake = Operator(
        "fake_key",
        "to_home",
        frozenset({"x_start", "key_no"}),
        (Outcome(1.0, frozenset({"x_key", "key_yes"}), frozenset({"x_start", "key_no"}), -0.1),),
    )
    pb = PlanningProblem(
        problem.name, problem.predicates, (fake, *problem.operators), problem.init, problem.goal
    )
    assert planner.plan(pb, "vi").plan[0] == "fake_key"
    report = execute.evaluate(
        corridor, planner.make_controller(pb, "vi"), abstract, trials=5, seed=0
    )
    assert report.success_rate == 1.0
    # four futile walks home, then the real route (4 options plus door retries)
    assert all(e.options[:5] == ["to_home"] * 4 + ["to_key"] for e in report.episodes)
