"""Why is a goal unreachable? Delete-relaxed reachability and the blocking preconditions.

Under the delete relaxation (symbols, once true, stay true; Bonet & Geffner, "Planning as
heuristic search", AIJ 2001) the set of symbols reachable from the start over-approximates
what any plan can make true. A goal symbol outside it is unreachable for certain; the
operators that would add it and their missing preconditions say what the model lacks.
"""

from __future__ import annotations

from kinesym.planning.space import State
from kinesym.types import PlanningProblem


def relaxed_reachable(problem: PlanningProblem, init: State | None = None) -> frozenset[str]:
    """Symbols reachable from ``init`` (default ``problem.init``) when deletes are ignored."""
    facts = set(problem.init if init is None else init)
    changed = True
    while changed:
        changed = False
        for op in problem.operators:
            if op.precondition <= facts:
                for out in op.outcomes:
                    if out.probability > 0 and not out.add <= facts:
                        facts |= out.add
                        changed = True
    return frozenset(facts)


def explain_unreachable(problem: PlanningProblem, init: State | None = None, limit: int = 3) -> str:
    """One-line explanation of why the goal cannot be reached from ``init``.

    Names relaxed-unreachable goal symbols, then for up to ``limit`` operators adding each
    the precondition symbols that are themselves unreachable. Empty string if the goal is
    relaxed-reachable (the obstacle is then a delete interaction or a dead end).
    """
    reach = relaxed_reachable(problem, init)
    missing = sorted(problem.goal - reach)
    if not missing:
        return ""
    parts = []
    for g in missing:
        adders = [op for op in problem.operators if any(g in o.add for o in op.outcomes)]
        if not adders:
            parts.append(f"no operator adds {g}")
            continue
        why = [f"{op.name} needs {sorted(op.precondition - reach)}" for op in adders[:limit]]
        more = f" (+{len(adders) - limit} more)" if len(adders) > limit else ""
        parts.append(f"{g}: " + "; ".join(why) + more)
    return "relaxed-unreachable goal symbols — " + " | ".join(parts)
