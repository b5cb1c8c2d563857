"""What the learned model predicts for the policy that is executed, from the states it starts in.

A model's success probability is only comparable with an executed success rate when both are
about the same thing: the same policy, from the same start states. Execution starts each
episode in the abstract state it *observes* after ``reset`` — which need not be the problem's
``init``, the most frequent start — and it follows a controller, not one fixed plan. So the
prediction here is

    predicted_success = (1 / E) Σ_e  P_model(goal | π, x_e)                          (1)

over the executed episodes' observed start states ``x_e``, where ``π`` is the policy the
controller follows and ``P_model`` the probability that following it in the learned model
reaches the goal: the value of the policy (Bellman's policy evaluation,
``V(x) = Σ_k p_k V(x'_k)``, goal states 1, dead ends and the outcome remainder 0).

* value iteration: ``π`` is the value-iteration policy solved from ``x_e``
  (:func:`kinesym.planning.value_iteration.solve`, whose policy is evaluated exactly);
* a replanning classical planner: ``π(x)`` is the first action of the plan from ``x`` — what
  the controller does after every outcome its plan did not expect;
* a fixed plan (open loop): the plan's own success probability from ``x_e``.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable, Sequence

import numpy as np

from kinesym.errors import InvalidParameterError, PlanningError
from kinesym.planning.planner import ReplanningController, plan_success_probability
from kinesym.planning.space import State, successor
from kinesym.planning.value_iteration import solve
from kinesym.types import Operator, PlanningProblem

#: States explored under one policy before giving up (a safety cap).
MAX_POLICY_STATES = 200_000


def policy_success(
    problem: PlanningProblem,
    act: Callable[[State], Operator | None],
    start: State,
    *,
    tol: float = 1e-12,
    max_states: int = MAX_POLICY_STATES,
) -> float:
    """Probability that following ``act`` from ``start`` reaches ``problem.goal`` in the model.

    Parameters
    ----------
    problem : PlanningProblem
    act : callable(frozenset) -> Operator or None
        The (memoryless) policy; ``None`` stops (worth 0 off the goal). An operator whose
        precondition does not hold is worth 0 too.
    start : frozenset of str
    tol : float
        Stop iterating when no value changes by more than ``tol``.
    max_states : int

    Returns
    -------
    float
        ``V(start)`` of eq. (1)'s policy evaluation, in [0, 1].

    Raises
    ------
    PlanningError
        If more than ``max_states`` states are reachable under the policy.
    """
    start = frozenset(start)
    index: dict[State, int] = {start: 0}
    states: list[State] = [start]
    rows: list[tuple[int, int, float]] = []  # (state, successor, probability)
    queue = deque([start])
    goal_flags = [problem.goal <= start]
    while queue:
        x = queue.popleft()
        i = index[x]
        if goal_flags[i]:
            continue
        op = act(x)
        if op is None or not op.precondition <= x:
            continue
        for out in op.outcomes:
            if out.probability <= 0.0:
                continue
            y = successor(x, out.add, out.delete - out.add)
            if y not in index:
                if len(states) >= max_states:
                    raise PlanningError(f"more than {max_states} abstract states reachable under the policy")
                index[y] = len(states)
                states.append(y)
                goal_flags.append(problem.goal <= y)
                queue.append(y)
            rows.append((i, index[y], float(out.probability)))
    goal = np.asarray(goal_flags, dtype=bool)
    if not rows:
        return float(goal[0])
    src, dst, prob = (np.asarray(c) for c in zip(*rows, strict=True))
    v = goal.astype(float)
    for _ in range(1_000_000):
        new = goal.astype(float) + np.bincount(src, weights=prob * v[dst], minlength=len(states))
        new[goal] = 1.0
        if np.max(np.abs(new - v)) <= tol:
            v = new
            break
        v = new
    return float(min(1.0, v[0]))


def predicted_success(
    problem: PlanningProblem,
    starts: Iterable[State],
    planner: str = "vi",
    plan: Sequence[Operator] | None = None,
) -> float:
    """Eq. (1): the mean model success of the executed policy over the observed ``starts``.

    Parameters
    ----------
    problem : PlanningProblem
    starts : iterable of frozenset
        The abstract state each executed episode observed first.
    planner : {"vi", "fd", "pyperplan"}
        The closed-loop controller that was executed (ignored when ``plan`` is given).
    plan : sequence of Operator, optional
        A fixed plan executed open loop.

    Raises
    ------
    InvalidParameterError
        If ``starts`` is empty.
    """
    starts = [frozenset(x) for x in starts]
    if not starts:
        raise InvalidParameterError("predicted_success needs at least one start state")
    values: dict[State, float] = {}
    if plan is not None:
        for x in set(starts):
            values[x] = plan_success_probability(problem, list(plan), x)
    elif planner == "vi":
        for x in set(starts):
            values[x] = solve(problem, [x]).success_probability(x)
    else:
        controller = ReplanningController(problem, planner)

        def first_action(x: State) -> Operator | None:
            controller.queue = []  # plan from x, as after an unexpected outcome
            return controller.act(x)

        for x in set(starts):
            values[x] = policy_success(problem, first_action, x)
    return float(np.mean([values[x] for x in starts]))
