"""Value iteration, Fast Downward and pyperplan on the corridor's known abstract model."""

from __future__ import annotations

import pytest

from kinesym.errors import InvalidParameterError, PlanningError, UnsolvableGoal
from kinesym.planning import planner, value_iteration
from kinesym.planning.determinize import determinize, outcome_cost
from kinesym.planning.diagnose import relaxed_reachable
from kinesym.planning.space import explore
from kinesym.types import Operator, Outcome, PlanningProblem

EXPECTED = ["to_key_0", "to_door_1", "open_0", "to_goal_0"]


def test_reachable_space_has_the_six_corridor_states(problem):
    space = explore(problem, [problem.init])
    # start, at key, at door without key (a dead end), at door with key, door open, at goal
    assert space.n_states == 6
    assert space.is_goal.sum() == 1
    # the sticking door (explicit 0.2 "no change" outcome) is a self-loop
    loops = space.tr_next == space.sa_state[space.tr_pair]
    assert pytest.approx(space.tr_prob[loops].sum()) == 0.2


@pytest.mark.parametrize("name", ["vi", "fd", "pyperplan"])
def test_every_planner_finds_the_key_door_plan(problem, name):
    result = planner.plan(problem, name)
    assert result.plan == EXPECTED
    assert result.actions == [f"{n}__o0" for n in EXPECTED]


def test_missing_outcome_mass_is_failure_unless_told_to_stay(problem):
    ops = tuple(
        Operator(op.name, op.option, op.precondition, op.outcomes[:1], op.partition)
        for op in problem.operators
    )
    pb = PlanningProblem(problem.name, problem.predicates, ops, problem.init, problem.goal)
    # remainder 0.2 of "open" = failure: one try only
    assert value_iteration.solve(pb).success_probability(pb.init) == pytest.approx(0.8)
    assert value_iteration.solve(pb, remainder="stay").success_probability(
        pb.init
    ) == pytest.approx(1.0)


def test_vi_success_is_one_with_retries_and_classical_plan_is_point_eight(problem):
    vi = planner.plan(problem, "vi")
    assert vi.success_probability == pytest.approx(1.0, abs=1e-9)
    # expected reward: walks -5 -9 -7 plus open's -1 per try, 1 / 0.8 tries on average
    assert vi.expected_reward == pytest.approx(-21.0 - 1.0 / 0.8, abs=1e-3)
    fd = planner.plan(problem, "fd")
    assert fd.success_probability == pytest.approx(0.8)
    assert fd.extra["cost"] == sum(outcome_cost(p) for p in (1.0, 1.0, 0.8, 1.0))


def test_vi_prefers_higher_probability_over_higher_reward():
    # two routes to g: a cheap one that dead-ends half of the time, an expensive sure one
    ops = (
        Operator(
            "cheap",
            "c",
            frozenset({"s"}),
            (
                Outcome(0.5, frozenset({"g"}), frozenset({"s"}), -1.0),
                Outcome(0.5, frozenset({"dead"}), frozenset({"s"}), -1.0),
            ),
        ),
        Operator(
            "sure",
            "d",
            frozenset({"s"}),
            (Outcome(1.0, frozenset({"g"}), frozenset({"s"}), -50.0),),
        ),
    )
    pb = PlanningProblem("t", ("s", "g", "dead"), ops, frozenset({"s"}), frozenset({"g"}))
    result = planner.plan(pb, "vi")
    assert result.plan == ["sure"]
    assert result.success_probability == pytest.approx(1.0)
    # equal probabilities: reward decides
    ops2 = (
        ops[1],
        Operator(
            "sure_cheap",
            "e",
            frozenset({"s"}),
            (Outcome(1.0, frozenset({"g"}), frozenset({"s"}), -2.0),),
        ),
    )
    pb2 = PlanningProblem("t", ("s", "g", "dead"), ops2, frozenset({"s"}), frozenset({"g"}))
    assert planner.plan(pb2, "vi").plan == ["sure_cheap"]


def test_vi_success_probability_matches_closed_form_with_dead_end():
    # each try: 0.6 progress, 0.1 dead end, 0.3 nothing -> success 0.6 / 0.7
    op = Operator(
        "try",
        "t",
        frozenset({"s"}),
        (
            Outcome(0.6, frozenset({"g"}), frozenset({"s"}), -1.0),
            Outcome(0.1, frozenset({"dead"}), frozenset({"s"}), -1.0),
        ),
    )
    pb = PlanningProblem("t", ("s", "g", "dead"), (op,), frozenset({"s"}), frozenset({"g"}))
    policy = value_iteration.solve(pb, remainder="stay")
    assert policy.success_probability(pb.init) == pytest.approx(0.6 / 0.7, abs=1e-9)
    # the same remainder read as failure: one try only
    assert value_iteration.solve(pb).success_probability(pb.init) == pytest.approx(0.6)


@pytest.mark.parametrize("name", ["vi", "fd", "pyperplan"])
def test_unreachable_goal_raises_unsolvable(problem, name):
    pb = PlanningProblem(
        problem.name, problem.predicates, problem.operators[1:], problem.init, problem.goal
    )
    with pytest.raises(UnsolvableGoal):
        planner.plan(pb, name)


def test_bad_inputs_raise_specific_errors(problem):
    with pytest.raises(InvalidParameterError, match="planner"):
        planner.plan(problem, "astar")
    with pytest.raises(PlanningError, match="unknown symbols"):
        planner.plan(
            PlanningProblem(
                "p", problem.predicates, problem.operators, problem.init, frozenset({"nope"})
            )
        )
    bad = Operator(
        "b",
        "b",
        frozenset(),
        (
            Outcome(0.7, frozenset({"x_goal"}), frozenset(), 0.0),
            Outcome(0.6, frozenset(), frozenset(), 0.0),
        ),
    )
    with pytest.raises(InvalidParameterError, match="sum"):
        determinize(PlanningProblem("p", problem.predicates, (bad,), problem.init, problem.goal))


def test_replanning_from_a_later_state(problem):
    mid = frozenset({"x_door", "key_yes", "door_closed"})
    for name in ("vi", "fd", "pyperplan"):
        assert planner.plan(problem, name, init=mid).plan == ["open_0", "to_goal_0"]


def test_no_applicable_operator_is_unsolvable_not_a_crash(problem):
    pb = PlanningProblem(
        problem.name, problem.predicates, problem.operators, frozenset(), problem.goal
    )
    with pytest.raises(UnsolvableGoal):
        planner.plan(pb, "vi")
    policy = value_iteration.solve(pb)
    assert policy.action.tolist() == [-1] and policy.success.tolist() == [0.0]


def test_unsolvable_message_names_the_blocking_precondition(problem):
    no_key = tuple(op for op in problem.operators if op.option != "to_key")
    pb = PlanningProblem(problem.name, problem.predicates, no_key, problem.init, problem.goal)
    with pytest.raises(UnsolvableGoal, match=r"x_goal: to_goal_0 needs \['door_open'\]"):
        planner.plan(pb, "vi")
    assert relaxed_reachable(pb) == {"x_start", "key_no", "door_closed", "x_door"}


@pytest.mark.parametrize("name", ["vi", "fd", "pyperplan"])
def test_start_state_with_unknown_symbols_is_a_planning_error(problem, name):
    with pytest.raises(PlanningError, match="not predicates"):
        planner.plan(problem, name, init=frozenset({"no_such_symbol", *problem.init}))
