"""Plans in Fast Downward's plan-file format: one ``(action)`` per line, then ``; cost = N``."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from kinesym.errors import PlanFileError, PlanningError
from kinesym.io import atomic_write_text
from kinesym.planning.determinize import COST_SCALE, outcome_cost
from kinesym.types import Operator, PlanningProblem

#: Largest plan file read (bytes).
MAX_PLAN_BYTES = 16 << 20


def format_plan(actions: Sequence[str], cost: int | None = None) -> str:
    """Plan text: ``(name)`` lines and a ``; cost = N (general cost)`` trailer."""
    lines = [f"({name})" for name in actions]
    if cost is not None:
        lines.append(f"; cost = {int(cost)} (general cost)")
    return "\n".join(lines) + "\n"


def write_plan_file(
    path: str | os.PathLike[str], problem: PlanningProblem, actions: Sequence[str]
) -> Path:
    """Write determinized action names as a plan file, with their eq.-(1) total cost."""
    ops = {op.name.lower(): op for op in problem.operators}
    cost = 0
    for name in actions:
        op, k = _split(name, ops)
        cost += outcome_cost(op.outcomes[k].probability, COST_SCALE) if k is not None else 1
    atomic_write_text(path, format_plan(actions, cost))
    return Path(path)


def read_plan_file(path: str | os.PathLike[str], problem: PlanningProblem) -> list[Operator]:
    """Operators of a plan file; lines may name operators or determinized ``<op>__o<k>`` actions.

    Raises
    ------
    PlanFileError
        (a ``ModelFileError`` and a ``PlanningError``) if the file is missing, unreadable,
        not UTF-8 text, larger than :data:`MAX_PLAN_BYTES`, or a line is not one
        parenthesized action of ``problem`` (the message names the file and line).
    """
    p = Path(path)
    from kinesym.safe_open import read_text

    text = read_text(p, limit=MAX_PLAN_BYTES, what="plan file", error=PlanFileError)
    ops = {op.name.lower(): op for op in problem.operators}
    plan = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split(";", 1)[0].strip()
        if not line:
            continue
        if not (line.startswith("(") and line.endswith(")")) or line.count("(") != 1 or line.count(")") != 1:
            raise PlanFileError(f"{p}:{number}: expected one action in parentheses, got {line[:60]!r}")
        words = line[1:-1].split()
        if not words:
            raise PlanFileError(f"{p}:{number}: empty action")
        try:
            op, _ = _split(words[0], ops)
        except PlanningError as exc:
            raise PlanFileError(f"{p}:{number}: {exc}") from None
        plan.append(op)
    return plan


def _split(name: str, ops: dict[str, Operator]) -> tuple[Operator, int | None]:
    """Operator (and outcome index, for determinized names) of a plan step; ``ops`` keyed lower-case."""
    key = name.lower()
    if key in ops:
        return ops[key], None
    base, sep, k = key.rpartition("__o")
    if sep and k.isdigit() and base in ops and int(k) < len(ops[base].outcomes):
        return ops[base], int(k)
    raise PlanningError(f"plan names unknown action {name!r}")
