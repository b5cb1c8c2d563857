"""One entry point over the planners, and the controllers that execute their output.

``plan(problem, planner)`` runs value iteration (``"vi"``), Fast Downward (``"fd"``) or
pyperplan (``"pyperplan"``) and reports the plan as operator names, the determinized
action names (Fast Downward's plan-file vocabulary) and the model's probability that the
plan reaches the goal. Controllers turn a planner into a closed-loop agent: after every
option the abstract state is re-estimated and the policy is looked up (value iteration) or,
when the outcome differs from the planned one, the classical planner replans (FF-Replan;
Yoon, Fern & Givan, ICAPS 2007).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from kinesym.errors import InvalidParameterError, PlanningError, UnsolvableGoal
from kinesym.planning import classical, value_iteration
from kinesym.planning.determinize import (
    DeterministicAction,
    action_name,
    determinize,
    validate_problem,
)
from kinesym.planning.diagnose import explain_unreachable
from kinesym.planning.space import State, successor
from kinesym.types import Operator, PlanningProblem

PLANNERS = ("vi", "fd", "pyperplan")


@dataclass(frozen=True)
class PlanResult:
    """What a planner found for one start state.

    Attributes
    ----------
    planner : str
    plan : list of str
        Operator names (for ``"vi"``: the policy's most likely path).
    actions : list of str
        Determinized action names of the same steps, as written to plan files.
    success_probability : float
        Model probability of reaching the goal: the policy's, closed loop, for ``"vi"``;
        the open-loop plan's for the classical planners.
    expected_reward : float or None
        The policy's expected reward (``"vi"`` only).
    seconds : float
    """

    planner: str
    plan: list[str]
    actions: list[str]
    success_probability: float
    expected_reward: float | None
    seconds: float
    extra: dict = field(default_factory=dict)


def plan_success_probability(
    problem: PlanningProblem, operators: Sequence[Operator], init: State
) -> float:
    """Probability that executing ``operators`` open loop from ``init`` reaches the goal.

    Propagates the distribution over abstract states through the plan; an operator whose
    precondition fails in a state loses that state's mass, and so does an operator's
    remainder (failure, as in :mod:`kinesym.planning.space`); reaching the goal early counts.
    """
    dist: dict[State, float] = {frozenset(init): 1.0}
    reached = 0.0
    for op in operators:
        done = sum(p for x, p in dist.items() if problem.goal <= x)
        reached += done
        nxt: dict[State, float] = {}
        for x, p in dist.items():
            if problem.goal <= x or not op.precondition <= x:
                continue
            for out in op.outcomes:
                y = successor(x, out.add, out.delete - out.add)
                nxt[y] = nxt.get(y, 0.0) + p * out.probability
        dist = nxt
    return min(1.0, reached + sum(p for x, p in dist.items() if problem.goal <= x))


def plan(problem: PlanningProblem, planner: str = "vi", init: State | None = None) -> PlanResult:
    """Plan from ``init`` (default ``problem.init``) with the named planner.

    Raises
    ------
    InvalidParameterError
        For an unknown planner name.
    UnsolvableGoal
        If the goal cannot be reached from ``init`` under the model.
    """
    validate_problem(problem)
    start = frozenset(problem.init if init is None else init)
    unknown = sorted(start - set(problem.predicates))
    if unknown:
        raise PlanningError(f"start state uses symbols {unknown[:5]} that are not predicates of the problem")
    t0 = time.perf_counter()
    if planner == "vi":
        policy = value_iteration.solve(problem, [start])
        p = policy.success_probability(start)
        if p <= 0.0:
            raise UnsolvableGoal(
                f"goal {sorted(problem.goal)} unreachable from the start state under the model"
                + _why(problem, start)
            )
        names = value_iteration.most_likely_path(problem, policy, start)
        by_name = {op.name: op for op in problem.operators}
        acts = [action_name(by_name[n], _most_likely(by_name[n])) for n in names]
        i = policy.space.index[start]
        return PlanResult(
            "vi",
            names,
            acts,
            p,
            float(policy.reward[i]),
            time.perf_counter() - t0,
            {"n_states": policy.space.n_states, "iterations": policy.iterations},
        )
    solver = _classical(planner)
    try:
        found = solver(problem, start)
    except UnsolvableGoal as exc:
        raise UnsolvableGoal(f"{exc}{_why(problem, start)}") from None
    ops = [problem.operators[a.operator] for a in found.actions]
    return PlanResult(
        planner,
        [op.name for op in ops],
        [a.name for a in found.actions],
        plan_success_probability(problem, ops, start),
        None,
        time.perf_counter() - t0,
        {"cost": found.cost, "outcome_probability": found.probability},
    )


def _why(problem: PlanningProblem, start: State) -> str:
    why = explain_unreachable(problem, start)
    return f" ({why})" if why else ""


def _most_likely(op: Operator) -> int:
    return max(range(len(op.outcomes)), key=lambda k: op.outcomes[k].probability)


def _classical(planner: str) -> Callable[..., classical.ClassicalPlan]:
    if planner == "fd":
        return classical.fast_downward
    if planner == "pyperplan":
        return classical.pyperplan
    raise InvalidParameterError(f"planner must be one of {', '.join(PLANNERS)}, got {planner!r}")


# --- controllers -------------------------------------------------------------------------


class PolicyController:
    """Closed-loop execution of the value-iteration policy, re-solving from unseen states.

    :meth:`block` marks an operator as inapplicable in an abstract state for the rest of
    the episode (the simulator said its option is unavailable there) and re-solves.
    """

    def __init__(self, problem: PlanningProblem) -> None:
        self.problem = problem
        self.policies: list[value_iteration.Policy] = []
        self.banned: set[tuple[State, str]] = set()
        self.replans = 0

    def reset(self) -> None:
        """Start a new episode: forget blocked pairs (policies without any are kept)."""
        if self.banned:
            self.policies = []
        self.banned = set()

    def block(self, state: State, operator: Operator) -> None:
        """Treat ``operator`` as inapplicable in ``state`` from now on in this episode."""
        self.banned.add((frozenset(state), operator.name))
        self.policies = []

    def act(self, state: State) -> Operator | None:
        """The policy's operator for the re-estimated abstract ``state`` (None: goal or give up)."""
        x = frozenset(state)
        for policy in self.policies:
            if x in policy.space.index:
                return policy.operator_for(self.problem, x)
        self.replans += 1
        policy = value_iteration.solve(self.problem, [x], banned=frozenset(self.banned))
        self.policies.append(policy)
        return policy.operator_for(self.problem, x)


class ReplanningController:
    """Follow a classical plan; replan from the observed state when an outcome differs.

    ``replans`` counts planner calls; a state planned from once is answered from a cache.
    """

    def __init__(self, problem: PlanningProblem, planner: str = "fd") -> None:
        self.problem = problem
        self.solver = _classical(planner)
        self.actions: tuple[DeterministicAction, ...] = determinize(problem)
        self.cache: dict[tuple[State, frozenset[str]], tuple[DeterministicAction, ...] | None] = {}
        self.replans = 0
        self.reset()

    def reset(self) -> None:
        """Forget the current plan and the blocked pairs."""
        self.queue: list[DeterministicAction] = []
        self.expected: State | None = None
        self.banned: set[tuple[State, str]] = set()

    def block(self, state: State, operator: Operator) -> None:
        """Plan from ``state`` without ``operator`` for the rest of the episode."""
        self.banned.add((frozenset(state), operator.name))
        self.queue = []

    def act(self, state: State) -> Operator | None:
        """Next planned operator; replans if ``state`` is not the state the plan predicted."""
        x = frozenset(state)
        if self.problem.goal <= x:
            return None
        if not self.queue or x != self.expected:
            banned = frozenset(n for y, n in self.banned if y == x)
            key = (x, banned)
            if key not in self.cache:  # plans depend only on these: solve each once
                self.replans += 1
                allowed = [
                    a for a in self.actions if self.problem.operators[a.operator].name not in banned
                ]
                try:
                    self.cache[key] = self.solver(self.problem, x, actions=allowed).actions
                except UnsolvableGoal:
                    self.cache[key] = None
            found = self.cache[key]
            if not found:
                return None
            self.queue = list(found)
        a = self.queue.pop(0)
        self.expected = successor(x, a.add, a.delete)
        return self.problem.operators[a.operator]


class OpenLoopController:
    """Execute a fixed operator sequence regardless of what happens."""

    def __init__(self, operators: Sequence[Operator]) -> None:
        self.operators = list(operators)
        self.replans = 0
        self.reset()

    def reset(self) -> None:
        """Rewind to the first operator."""
        self.position = 0

    def act(self, state: State) -> Operator | None:  # noqa: ARG002 - open loop ignores the state
        """The next operator of the plan, or None when it is exhausted."""
        if self.position >= len(self.operators):
            return None
        self.position += 1
        return self.operators[self.position - 1]


def make_controller(problem: PlanningProblem, planner: str = "vi"):
    """Closed-loop controller for ``planner`` (``"vi"`` policy or replanning ``"fd"``/``"pyperplan"``)."""
    validate_problem(problem)
    if planner == "vi":
        return PolicyController(problem)
    _classical(planner)
    return ReplanningController(problem, planner)
