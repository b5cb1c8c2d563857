"""Classical planning on the all-outcomes determinization: Fast Downward and pyperplan.

Fast Downward runs through unified-planning's ``up-fast-downward`` engine (the binary ships
with the wheel, nothing is downloaded); the task is built with unified-planning's Python
API, so replanning from a new abstract state does not round-trip through files. pyperplan
(pure Python, unit costs) is the fallback: its A* + h_FF finds a short plan.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

from kinesym.errors import DependencyError, PlanningError, UnsolvableGoal
from kinesym.planning.determinize import DeterministicAction, determinize
from kinesym.planning.space import State
from kinesym.types import PlanningProblem

#: Fast Downward's invariant synthesis (mutex groups) costs seconds on tasks with hundreds
#: of 0-ary actions and buys nothing here; measured 7 s -> 0.05 s on a learned Playroom task.
_FD_PARAMS = {"fast_downward_translate_options": ["--invariant-generation-max-candidates", "0"]}


@dataclass(frozen=True)
class ClassicalPlan:
    """A sequence of determinized actions that reaches the goal in the determinization.

    Attributes
    ----------
    actions : tuple of DeterministicAction
    planner : str
        ``"fast-downward"``, ``"fast-downward-opt"`` or ``"pyperplan"``.
    seconds : float
        Wall-clock planning time.
    """

    actions: tuple[DeterministicAction, ...]
    planner: str
    seconds: float

    @property
    def cost(self) -> int:
        """Total eq.-(1) cost of the plan."""
        return sum(a.cost for a in self.actions)

    @property
    def probability(self) -> float:
        """Probability that every option takes the planned outcome."""
        p = 1.0
        for a in self.actions:
            p *= a.probability
        return p


def _inputs(
    problem: PlanningProblem, actions: Sequence[DeterministicAction] | None, init: State | None
) -> tuple[Sequence[DeterministicAction], frozenset[str]]:
    acts = determinize(problem) if actions is None else actions
    start = frozenset(problem.init if init is None else init)
    return acts, start


def fast_downward(
    problem: PlanningProblem,
    init: State | None = None,
    *,
    actions: Sequence[DeterministicAction] | None = None,
    optimal: bool = True,
) -> ClassicalPlan:
    """Solve the determinization with Fast Downward (A* + LM-cut if ``optimal``, else LAMA-style).

    Parameters
    ----------
    problem : PlanningProblem
    init : frozenset of str, optional
        Start state (default ``problem.init``), e.g. the re-estimated state when replanning.
    actions : sequence of DeterministicAction, optional
        A precomputed :func:`determinize` of ``problem``.
    optimal : bool
        Minimum total cost, i.e. the most probable outcome sequence (eq. 1).

    Raises
    ------
    UnsolvableGoal
        If Fast Downward proves the goal unreachable in the determinization.
    PlanningError, DependencyError
        If the planner fails or is not installed.
    """
    try:
        from unified_planning.engines import PlanGenerationResultStatus as Status
        from unified_planning.shortcuts import (
            BoolType,
            Fluent,
            InstantaneousAction,
            Int,
            MinimizeActionCosts,
            OneshotPlanner,
            Problem,
            get_environment,
        )
    except ImportError as exc:  # pragma: no cover - installed with kinesym
        raise DependencyError(f"unified-planning is not installed ({exc})") from None
    acts, start = _inputs(problem, actions, init)
    t0 = time.perf_counter()
    env = get_environment()
    env.credits_stream = None
    up = Problem(problem.name)
    fluents = {}
    for k, name in enumerate(problem.predicates):
        fluents[name] = Fluent(f"p{k}", BoolType())
        up.add_fluent(fluents[name], default_initial_value=False)
    by_name, costs = {}, {}
    for k, a in enumerate(acts):
        ua = InstantaneousAction(f"a{k}")
        for s in sorted(a.precondition):
            ua.add_precondition(fluents[s])
        for s in sorted(a.delete):
            ua.add_effect(fluents[s], False)
        for s in sorted(a.add):
            ua.add_effect(fluents[s], True)
        up.add_action(ua)
        by_name[ua.name] = a
        costs[ua] = Int(int(a.cost))
    for s in sorted(start):
        up.set_initial_value(fluents[s], True)
    for s in sorted(problem.goal):
        up.add_goal(fluents[s])
    up.add_quality_metric(MinimizeActionCosts(costs))
    params = dict(_FD_PARAMS)
    if optimal:  # A* with the admissible LM-cut heuristic (what "fast-downward-opt" runs)
        params["fast_downward_search_config"] = "astar(lmcut())"
    engine = "fast-downward-opt" if optimal else "fast-downward"
    try:
        with OneshotPlanner(name="fast-downward", params=params) as planner:
            result = planner.solve(up)
    except Exception as exc:  # unified-planning raises many types; report one
        raise PlanningError(f"{engine} failed: {type(exc).__name__}: {exc}") from None
    if result.status in (Status.UNSOLVABLE_PROVEN, Status.UNSOLVABLE_INCOMPLETELY):
        raise UnsolvableGoal(
            f"{engine}: goal {sorted(problem.goal)} unreachable from the start state"
        )
    if result.plan is None:
        raise PlanningError(f"{engine} returned no plan (status {result.status.name})")
    plan = tuple(by_name[ai.action.name] for ai in result.plan.actions)
    return ClassicalPlan(actions=plan, planner=engine, seconds=time.perf_counter() - t0)


def pyperplan(
    problem: PlanningProblem,
    init: State | None = None,
    *,
    actions: Sequence[DeterministicAction] | None = None,
) -> ClassicalPlan:
    """Solve the determinization with pyperplan's A* and the FF heuristic (unit costs).

    Parameters and errors as :func:`fast_downward`.
    """
    try:
        from pyperplan.heuristics.relaxation import hFFHeuristic
        from pyperplan.search.a_star import astar_search
        from pyperplan.task import Operator as PyOperator
        from pyperplan.task import Task
    except ImportError as exc:  # pragma: no cover - installed with kinesym
        raise DependencyError(f"pyperplan is not installed ({exc})") from None
    acts, start = _inputs(problem, actions, init)
    t0 = time.perf_counter()
    by_name = {a.name: a for a in acts}
    ops = [PyOperator(a.name, a.precondition, a.add, a.delete) for a in acts]
    task = Task(problem.name, frozenset(problem.predicates), start, frozenset(problem.goal), ops)
    found = astar_search(task, hFFHeuristic(task))
    if found is None:
        raise UnsolvableGoal(
            f"pyperplan: goal {sorted(problem.goal)} unreachable from the start state"
        )
    plan = tuple(by_name[op.name] for op in found)
    return ClassicalPlan(actions=plan, planner="pyperplan", seconds=time.perf_counter() - t0)
