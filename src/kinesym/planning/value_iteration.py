"""Exact planning on the reachable abstract MDP: maximize goal probability, then reward.

The lexicographic objective "highest probability of reaching the goal, ties broken by
expected reward" is solved as a stochastic shortest-path problem with a finite give-up
penalty ``D`` (fSSPUDE; Kolobov, Mausam & Weld, "A Theory of Goal-Oriented MDPs with Dead
Ends", UAI 2012). Bellman backup, with goal states absorbing at value 0:

    Q(x, o) = Σ_k p_k (r_k − ε + V(x'_k))                                      (2)
    V(x)    = max(−D, max_o Q(x, o))                                            (3)

For ``D`` much larger than any plan's cost, an optimal policy of (2)–(3) maximizes the goal
probability first; ``ε`` (a tiny per-option cost) makes zero-reward loops improper.
Iteration starts from the pessimistic ``V = −D`` so it converges monotonically from below.
The chosen policy is then evaluated exactly for its goal probability and expected reward.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from kinesym.planning.space import State, StateSpace, explore, successor
from kinesym.types import Operator, PlanningProblem


@dataclass(frozen=True, eq=False)
class Policy:
    """A stationary policy over a reachable abstract state space.

    Attributes
    ----------
    space : StateSpace
    action : ndarray, shape (n_states,), int
        Operator index per state; −1 for goal states and states where the policy gives up.
    success : ndarray, shape (n_states,), float
        Probability of reaching the goal from each state under the policy.
    reward : ndarray, shape (n_states,), float
        Expected reward collected until the goal (or giving up) under the policy.
    iterations : int
        Bellman sweeps used.
    """

    space: StateSpace
    action: np.ndarray
    success: np.ndarray
    reward: np.ndarray
    iterations: int

    def operator_for(self, problem: PlanningProblem, state: State) -> Operator | None:
        """The operator the policy applies in ``state`` (None at the goal, on give-up or if unknown)."""
        i = self.space.index.get(frozenset(state))
        if i is None or self.action[i] < 0:
            return None
        return problem.operators[int(self.action[i])]

    def success_probability(self, state: State) -> float:
        """Goal probability of the policy from ``state`` (0 for states it never reached)."""
        i = self.space.index.get(frozenset(state))
        return 0.0 if i is None else float(self.success[i])


def _pair_q(space: StateSpace, v: np.ndarray, step_cost: float) -> np.ndarray:
    n_pairs = len(space.sa_state)
    contrib = space.tr_prob * (space.tr_reward - step_cost + v[space.tr_next])
    return np.bincount(space.tr_pair, weights=contrib, minlength=n_pairs)


def _state_max(space: StateSpace, q: np.ndarray, floor: float) -> np.ndarray:
    """Per-state max of ``q`` over the applicable pairs (``floor`` where there are none)."""
    best = np.full(space.n_states, floor)
    np.maximum.at(best, space.sa_state, q)
    return best


def _state_argmax(space: StateSpace, q: np.ndarray) -> np.ndarray:
    """Best pair per state (−1 if none); exact ties (to 1e-6) go to the lowest operator index."""
    argbest = np.full(space.n_states, -1, dtype=np.int64)
    if len(q) == 0:
        return argbest
    order = np.lexsort((space.sa_operator, -np.round(q, 6), space.sa_state))
    states = space.sa_state[order]
    first = np.ones(len(order), dtype=bool)
    first[1:] = states[1:] != states[:-1]
    argbest[states[first]] = order[first]
    return argbest


def _evaluate(
    space: StateSpace, chosen: np.ndarray, values: np.ndarray, rewards: bool, tol: float
) -> np.ndarray:
    """Fixed-policy evaluation: goal probability (``rewards=False``) or expected reward."""
    n = space.n_states
    mask = np.zeros(len(space.sa_state), dtype=bool)
    mask[chosen[chosen >= 0]] = True
    sel = mask[space.tr_pair]
    src = space.sa_state[space.tr_pair[sel]]
    nxt, p, r = space.tr_next[sel], space.tr_prob[sel], space.tr_reward[sel]
    x = values.copy()
    for _ in range(100_000):
        new = values.copy()
        add = p * ((r if rewards else 0.0) + x[nxt])
        new += np.bincount(src, weights=add, minlength=n)
        delta = np.max(np.abs(new - x)) if n else 0.0
        x = new
        if delta < tol:
            break
    return x


def solve(
    problem: PlanningProblem,
    starts: Iterable[State] | None = None,
    *,
    give_up_penalty: float = 1e7,
    step_cost: float = 1e-3,
    tol: float = 1e-6,
    max_iterations: int = 100_000,
    max_states: int = 200_000,
    remainder: str = "fail",
    banned: frozenset[tuple[State, str]] = frozenset(),
) -> Policy:
    """Value iteration (2)–(3) over the states reachable from ``starts`` (default ``problem.init``).

    Parameters
    ----------
    problem : PlanningProblem
    starts : iterable of frozenset, optional
    give_up_penalty : float
        ``D``; must dwarf the magnitude of any plan's total reward.
    step_cost : float
        ``ε`` of eq. (2), in reward units.
    tol : float
        Stop when no state value changes by more than ``tol`` (reward units).
    max_iterations, max_states : int
        Safety caps.
    remainder : {"fail", "stay"}
        Meaning of missing outcome mass, see :mod:`kinesym.planning.space`.
    banned : set of (state, operator name)
        (State, operator) pairs treated as inapplicable.

    Returns
    -------
    Policy
    """
    space = explore(
        problem,
        [problem.init] if starts is None else starts,
        max_states=max_states,
        remainder=remainder,
        banned=frozenset(banned),
    )
    floor = -float(give_up_penalty)
    v = np.where(space.is_goal, 0.0, floor)
    iterations = 0
    while iterations < max_iterations:
        iterations += 1
        best = np.where(space.is_goal, 0.0, _state_max(space, _pair_q(space, v, step_cost), floor))
        delta = float(np.max(np.abs(best - v))) if space.n_states else 0.0
        v = best
        if delta <= tol:
            break
    argbest = _state_argmax(space, _pair_q(space, v, step_cost))
    gives_up = (v <= floor + 1e-9 * give_up_penalty) | space.is_goal
    chosen = np.where(gives_up, -1, argbest)
    action = np.full(space.n_states, -1, dtype=np.int64)
    action[chosen >= 0] = space.sa_operator[chosen[chosen >= 0]]
    success = _evaluate(space, chosen, space.is_goal.astype(float), rewards=False, tol=1e-12)
    reward = _evaluate(space, chosen, np.zeros(space.n_states), rewards=True, tol=1e-9)
    return Policy(space=space, action=action, success=success, reward=reward, iterations=iterations)


def most_likely_path(
    problem: PlanningProblem, policy: Policy, start: State, max_len: int = 500
) -> list[str]:
    """Operator names along the policy when every option takes its most probable outcome."""
    names: list[str] = []
    x = frozenset(start)
    seen = {x}
    while len(names) < max_len:
        op = policy.operator_for(problem, x)
        if op is None:
            break
        names.append(op.name)
        out = max(op.outcomes, key=lambda o: o.probability)
        nxt = successor(x, out.add, out.delete - out.add)
        if nxt in seen:
            break
        seen.add(nxt)
        x = nxt
    return names
