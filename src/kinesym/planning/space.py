"""The reachable abstract state space of a probabilistic propositional task, as arrays.

An abstract state is the frozenset of symbols that hold. Applying operator ``o`` in ``x``
(when ``precondition(o) ⊆ x``) yields ``(x − delete_k) ∪ add_k`` with probability ``p_k``.
The remainder ``1 − Σ p_k`` is, by default, *failure* (``remainder="fail"``): a learned
operator's missing mass mixes "nothing happened" with "the option could not run here"
(precondition uncertainty, which Konidaris et al. 2018 write as a ``(not (notfailed))``
outcome), so counting on retries would overrate unreliable operators. Closed-loop
execution still retries when nothing changed, since it re-plans from the observed state.
``remainder="stay"`` instead leaves ``x`` unchanged (plain PPDDL semantics of an
incomplete ``probabilistic`` effect). Goal states (``goal ⊆ x``) are absorbing.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from kinesym.errors import InvalidParameterError, PlanningError
from kinesym.types import PlanningProblem

State = frozenset[str]

#: The absorbing dead-end state that failures (remainder mass) lead to.
FAILED: State = frozenset({"__failed__"})
REMAINDERS = ("fail", "stay")


def successor(state: State, add: frozenset[str], delete: frozenset[str]) -> State:
    """``(state − delete) ∪ add``: STRIPS progression (add wins over delete)."""
    return (state - delete) | add


@dataclass(frozen=True, eq=False)
class StateSpace:
    """Flattened transition structure of the states reachable from some start states.

    Attributes
    ----------
    states : list of frozenset
        ``states[i]`` is abstract state ``i``; the start states come first.
    index : dict
        Inverse of ``states``.
    is_goal : ndarray, shape (n_states,), bool
    sa_state, sa_operator : ndarray, shape (n_pairs,), int
        State and operator index of each applicable (state, operator) pair.
    tr_pair, tr_next : ndarray, shape (n_transitions,), int
        Source pair and successor state of each transition (remainder self-loops included).
    tr_prob, tr_reward : ndarray, shape (n_transitions,), float
        Probability and reward of each transition.
    """

    states: list[State]
    index: dict[State, int]
    is_goal: np.ndarray
    sa_state: np.ndarray
    sa_operator: np.ndarray
    tr_pair: np.ndarray
    tr_next: np.ndarray
    tr_prob: np.ndarray
    tr_reward: np.ndarray

    @property
    def n_states(self) -> int:
        """Number of reachable abstract states."""
        return len(self.states)


def explore(
    problem: PlanningProblem,
    starts: Iterable[State],
    max_states: int = 200_000,
    remainder: str = "fail",
    banned: frozenset[tuple[State, str]] = frozenset(),
) -> StateSpace:
    """Breadth-first enumeration of the abstract states reachable from ``starts``.

    Parameters
    ----------
    problem : PlanningProblem
    starts : iterable of frozenset of str
        Start states (at least one).
    max_states : int
        Safety cap on the reachable set.
    remainder : {"fail", "stay"}
        Meaning of an operator's missing outcome mass (module docstring).
    banned : set of (state, operator name)
        Pairs to treat as inapplicable (e.g. the option turned out unavailable there).

    Raises
    ------
    PlanningError
        If there is no start state or more than ``max_states`` states are reachable.
    InvalidParameterError
        For an unknown ``remainder``.
    """
    if remainder not in REMAINDERS:
        raise InvalidParameterError(f"remainder must be one of {REMAINDERS}, got {remainder!r}")
    goal = problem.goal
    states: list[State] = []
    index: dict[State, int] = {}
    queue: deque[int] = deque()

    def intern(x: State) -> int:
        j = index.get(x)
        if j is None:
            if len(states) >= max_states:
                raise PlanningError(
                    f"more than {max_states} abstract states reachable; model too large"
                )
            j = index[x] = len(states)
            states.append(x)
            queue.append(j)
        return j

    for x in starts:
        intern(frozenset(x))
    if not states:
        raise PlanningError("no start state to plan from")
    operators = problem.operators
    sa_state, sa_op, tr_pair, tr_next, tr_prob, tr_rew = [], [], [], [], [], []
    while queue:
        i = queue.popleft()
        x = states[i]
        if goal <= x or x == FAILED:
            continue
        for o, op in enumerate(operators):
            if not op.precondition <= x or (x, op.name) in banned:
                continue
            pair = len(sa_state)
            sa_state.append(i)
            sa_op.append(o)
            rest = 1.0
            for out in op.outcomes:
                if out.probability <= 0.0:
                    continue
                rest -= out.probability
                tr_pair.append(pair)
                tr_next.append(intern(successor(x, out.add, out.delete - out.add)))
                tr_prob.append(out.probability)
                tr_rew.append(out.reward)
            if rest > 1e-9:
                tr_pair.append(pair)
                tr_next.append(i if remainder == "stay" else intern(FAILED))
                tr_prob.append(rest)
                tr_rew.append(min((o.reward for o in op.outcomes), default=0.0))
    is_goal = np.array([goal <= x for x in states], dtype=bool)
    as_int = lambda v: np.asarray(v, dtype=np.int64)  # noqa: E731
    return StateSpace(
        states=states,
        index=index,
        is_goal=is_goal,
        sa_state=as_int(sa_state),
        sa_operator=as_int(sa_op),
        tr_pair=as_int(tr_pair),
        tr_next=as_int(tr_next),
        tr_prob=np.asarray(tr_prob, dtype=float),
        tr_reward=np.asarray(tr_rew, dtype=float),
    )
