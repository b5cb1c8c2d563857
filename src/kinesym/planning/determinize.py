"""All-outcomes determinization of a probabilistic propositional planning task.

Every outcome of every operator becomes its own deterministic action (Yoon, Fern & Givan,
"FF-Replan", ICAPS 2007). The action's cost encodes how unlikely the outcome is:

    cost(o) = 1 + round(S · (−ln p_o))                                        (1)

so a minimum-cost plan is (up to the scale ``S`` and the unit step cost that makes shorter
plans win ties) a *most probable* outcome sequence, since Σ −ln p = −ln Π p. Costs are
integers because Fast Downward's ``:action-costs`` are.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from kinesym.errors import InvalidParameterError, PlanningError
from kinesym.types import Operator, PlanningProblem

#: Default ``S`` of eq. (1): one unit of cost per 0.1 % of lost log-probability.
COST_SCALE = 1000


@dataclass(frozen=True)
class DeterministicAction:
    """One outcome of one operator, as a deterministic STRIPS action.

    Attributes
    ----------
    name : str
        ``"<operator>__o<k>"``; unique within a determinization.
    operator : int
        Index of the source operator in ``PlanningProblem.operators``.
    outcome : int
        Index of the outcome within that operator.
    precondition, add, delete : frozenset of str
        STRIPS sets; ``delete`` never intersects ``add``.
    probability : float
        Probability of the outcome, in (0, 1].
    cost : int
        Eq. (1), >= 1.
    """

    name: str
    operator: int
    outcome: int
    precondition: frozenset[str]
    add: frozenset[str]
    delete: frozenset[str]
    probability: float
    cost: int


def outcome_cost(probability: float, scale: int = COST_SCALE) -> int:
    """Integer action cost of an outcome of probability ``p``: eq. (1)."""
    if not 0.0 < probability <= 1.0 + 1e-9:
        raise InvalidParameterError(f"outcome probability must be in (0, 1], got {probability!r}")
    return 1 + int(round(scale * -math.log(min(probability, 1.0))))


def action_name(operator: Operator, k: int) -> str:
    """Name of the deterministic action for outcome ``k`` of ``operator``."""
    return f"{operator.name}__o{k}"


def determinize(
    problem: PlanningProblem, scale: int = COST_SCALE
) -> tuple[DeterministicAction, ...]:
    """All-outcomes determinization of ``problem`` (no-op outcomes and the remainder are dropped).

    Parameters
    ----------
    problem : PlanningProblem
    scale : int
        ``S`` of eq. (1).

    Returns
    -------
    tuple of DeterministicAction
        In operator order, then outcome order; outcomes of probability 0 and outcomes that
        change nothing are skipped.
    """
    validate_problem(problem)
    actions = []
    for i, op in enumerate(problem.operators):
        for k, out in enumerate(op.outcomes):
            if out.probability <= 0.0 or not (out.add or out.delete):
                continue  # impossible, or a no-op no classical plan needs
            actions.append(
                DeterministicAction(
                    name=action_name(op, k),
                    operator=i,
                    outcome=k,
                    precondition=op.precondition,
                    add=out.add,
                    delete=out.delete - out.add,
                    probability=float(out.probability),
                    cost=outcome_cost(out.probability, scale),
                )
            )
    return tuple(actions)


def validate_problem(problem: PlanningProblem) -> None:
    """Check names, symbol references and probabilities of ``problem``.

    Raises
    ------
    PlanningError
        On an empty goal, duplicate operator names, or symbols not among ``predicates``.
    InvalidParameterError
        On an outcome probability outside [0, 1] or outcome probabilities summing past 1.
    """
    known = set(problem.predicates)
    if not problem.goal:
        raise PlanningError(f"problem {problem.name!r}: the goal is empty")
    for what, symbols in (("init", problem.init), ("goal", problem.goal)):
        unknown = sorted(set(symbols) - known)
        if unknown:
            raise PlanningError(
                f"problem {problem.name!r}: {what} uses unknown symbols {unknown[:5]}"
            )
    names = [op.name for op in problem.operators]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise PlanningError(f"problem {problem.name!r}: duplicate operator names {dup[:5]}")
    for op in problem.operators:
        used = set(op.precondition).union(*(o.add | o.delete for o in op.outcomes))
        if used - known:
            raise PlanningError(
                f"operator {op.name!r} uses unknown symbols {sorted(used - known)[:5]}"
            )
        total = 0.0
        for k, out in enumerate(op.outcomes):
            if not 0.0 <= out.probability <= 1.0:
                raise InvalidParameterError(
                    f"operator {op.name!r} outcome {k}: probability {out.probability!r} not in [0, 1]"
                )
            total += out.probability
        if total > 1.0 + 1e-6:
            raise InvalidParameterError(
                f"operator {op.name!r}: outcome probabilities sum to {total:.6f} > 1"
            )
