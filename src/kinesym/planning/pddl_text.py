"""PPDDL and PDDL text of a propositional :class:`~kinesym.types.PlanningProblem`.

* PPDDL (Younes & Littman, "PPDDL1.0", CMU-CS-04-167, 2004): 0-ary predicates, one action
  per operator whose effect is ``(probabilistic p1 e1 p2 e2 ...)``, rewards as
  ``(increase|decrease (reward) x)``. Probabilities are written as exact decimals by
  :func:`round_probabilities`, so each is in (0, 1] and their sum never exceeds 1. If the
  problem has the ``notfailed`` predicate, an operator's remaining mass is written as an
  explicit ``(not (notfailed))`` outcome (as Konidaris et al. 2018 do; the planners read
  missing mass as failure too, see :mod:`kinesym.planning.space`).
* PDDL: the all-outcomes determinization (:mod:`kinesym.planning.determinize`) with
  ``:action-costs`` (``(increase (total-cost) c)``, ``(:metric minimize (total-cost))``),
  the STRIPS subset Fast Downward and the ``pddl`` package both read.

Predicate and action names must already be PDDL identifiers (see :func:`pddl_names`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence

from kinesym.errors import InvalidParameterError
from kinesym.planning.determinize import DeterministicAction, determinize, validate_problem
from kinesym.types import PlanningProblem

_IDENT = re.compile(r"^[a-z][a-z0-9_-]*$")

#: The predicate every learned operator requires; its outcome remainder deletes it.
FAILURE = "notfailed"


def pddl_names(names: Iterable[str], prefix: str = "s") -> dict[str, str]:
    """Map arbitrary names to unique PDDL identifiers (lower case, ``[a-z][a-z0-9_-]*``).

    Names that are identifiers already keep their (lower-cased) spelling; clashes get
    ``_2``, ``_3``... suffixes; a name not starting with a letter gets ``prefix``.
    """
    out: dict[str, str] = {}
    used: set[str] = set()
    for name in names:
        if name in out:
            continue
        base = re.sub(r"[^a-z0-9_-]+", "_", str(name).lower()).strip("_-") or prefix
        if not base[0].isalpha():
            base = f"{prefix}_{base}"
        cand, k = base, 2
        while cand in used:
            cand, k = f"{base}_{k}", k + 1
        used.add(cand)
        out[name] = cand
    return out


def round_probabilities(probabilities: Sequence[float], digits: int = 4) -> list[int]:
    """Round outcome probabilities to ``digits`` decimals, never summing past 1.

    Largest-remainder rounding of ``p_k · 10^digits`` to integers ``q_k`` with
    ``Σ q_k = min(10^digits, round(Σ p_k · 10^digits))`` (after rescaling inputs that sum
    past 1) and every ``q_k >= 1``, so each written probability ``q_k / 10^digits`` is in
    (0, 1] and the written sum is <= 1 exactly, in decimal.

    Parameters
    ----------
    probabilities : sequence of float
        Each in (0, 1]; at most ``10^digits`` of them.
    digits : int
        Decimal places, 1..9.

    Returns
    -------
    list of int
        Numerators over ``10^digits``.
    """
    if not 1 <= digits <= 9:
        raise InvalidParameterError(f"digits must be in 1..9, got {digits}")
    ps = [float(p) for p in probabilities]
    unit = 10**digits
    if any(not (math.isfinite(p) and 0.0 < p <= 1.0 + 1e-9) for p in ps):
        raise InvalidParameterError(f"outcome probabilities must be in (0, 1], got {ps}")
    if len(ps) > unit:
        raise InvalidParameterError(f"{len(ps)} outcomes cannot each get >= 1/{unit}")
    if not ps:
        return []
    total = sum(ps)
    if total > 1.0:
        ps = [p / total for p in ps]
        total = 1.0
    target = min(unit, max(len(ps), int(round(total * unit))))
    scaled = [p * unit for p in ps]
    q = [max(1, int(math.floor(x))) for x in scaled]
    order = sorted(range(len(ps)), key=lambda k: (-(scaled[k] - math.floor(scaled[k])), k))
    i = 0
    while sum(q) < target:
        q[order[i % len(q)]] += 1
        i += 1
    while sum(q) > target:  # only possible through the >= 1 floor: take from the largest
        k = max(range(len(q)), key=lambda j: q[j])
        q[k] -= 1
    return q


def _fmt_prob(q: int, digits: int) -> str:
    unit = 10**digits
    return "1" if q == unit else f"0.{q:0{digits}d}".rstrip("0")


def _fmt_num(x: float) -> str:
    return f"{abs(x):.6g}"


def _reward(r: float) -> list[str]:
    if not r:
        return []
    return [f"({'increase' if r > 0 else 'decrease'} (reward) {_fmt_num(r)})"]


def _conj(pos: Iterable[str], neg: Iterable[str] = (), extra: Iterable[str] = ()) -> str:
    parts = [f"({s})" for s in sorted(pos)] + [f"(not ({s}))" for s in sorted(neg)] + list(extra)
    return "(and " + " ".join(parts) + ")" if parts else "(and)"


def _check_names(problem: PlanningProblem) -> None:
    bad = [
        n
        for n in (*problem.predicates, *(op.name for op in problem.operators))
        if not _IDENT.match(n)
    ]
    if bad:
        raise InvalidParameterError(f"not PDDL identifiers (map them with pddl_names): {bad[:5]}")


def ppddl_domain(problem: PlanningProblem, domain_name: str, digits: int = 4) -> str:
    """``domain.ppddl`` text: probabilistic operators with rewards."""
    validate_problem(problem)
    _check_names(problem)
    lines = [
        f"(define (domain {domain_name})",
        "  (:requirements :strips :probabilistic-effects :rewards)",
        "  (:predicates " + " ".join(f"({p})" for p in problem.predicates) + ")",
    ]
    for op in problem.operators:
        outs = [o for o in op.outcomes if o.probability > 0]
        qs = round_probabilities([o.probability for o in outs], digits)
        lines += [
            f"  (:action {op.name}",
            "    :parameters ()",
            f"    :precondition {_conj(op.precondition)}",
        ]
        lines.append("    :effect (probabilistic")
        for q, o in zip(qs, outs, strict=True):
            lines.append(
                f"      {_fmt_prob(q, digits)} {_conj(o.add, o.delete - o.add, _reward(o.reward))}"
            )
        fail = 10**digits - sum(qs)
        if fail > 0 and FAILURE in problem.predicates:
            worst = min((o.reward for o in outs), default=0.0)
            lines.append(f"      {_fmt_prob(fail, digits)} {_conj((), [FAILURE], _reward(worst))}")
        lines[-1] += "))"
    lines.append(")")
    return "\n".join(lines) + "\n"


def pddl_domain(
    problem: PlanningProblem, domain_name: str, actions: Sequence[DeterministicAction] | None = None
) -> str:
    """``domain.pddl`` text: the all-outcomes determinization with integer action costs."""
    _check_names(problem)
    acts = determinize(problem) if actions is None else actions
    lines = [
        f"(define (domain {domain_name})",
        "  (:requirements :strips :action-costs)",
        "  (:predicates " + " ".join(f"({p})" for p in problem.predicates) + ")",
        "  (:functions (total-cost) - number)",
    ]
    for a in acts:
        cost = [f"(increase (total-cost) {int(a.cost)})"]
        lines += [
            f"  (:action {a.name}",
            "    :parameters ()",
            f"    :precondition {_conj(a.precondition)}",
            f"    :effect {_conj(a.add, a.delete, cost)})",
        ]
    lines.append(")")
    return "\n".join(lines) + "\n"


def pddl_problem(
    problem: PlanningProblem, domain_name: str, problem_name: str | None = None
) -> str:
    """``problem.pddl`` text: initial symbols, goal conjunction, minimize total cost."""
    validate_problem(problem)
    _check_names(problem)
    init = " ".join([f"({s})" for s in sorted(problem.init)] + ["(= (total-cost) 0)"])
    return (
        f"(define (problem {problem_name or problem.name})\n"
        f"  (:domain {domain_name})\n"
        f"  (:init {init})\n"
        f"  (:goal {_conj(problem.goal)})\n"
        "  (:metric minimize (total-cost))\n"
        ")\n"
    )
