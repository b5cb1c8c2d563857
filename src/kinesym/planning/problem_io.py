"""``problem.json``: a :class:`~kinesym.types.PlanningProblem` plus metadata, versioned JSON."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from kinesym.errors import ModelFileError
from kinesym.io import load_json, save_json
from kinesym.planning.determinize import validate_problem
from kinesym.types import Operator, Outcome, PlanningProblem

KIND = "planning-problem"
VERSION = 1


def problem_to_dict(problem: PlanningProblem) -> dict[str, Any]:
    """JSON-ready form of ``problem`` (sets as sorted lists)."""
    return {
        "name": problem.name,
        "predicates": list(problem.predicates),
        "init": sorted(problem.init),
        "goal": sorted(problem.goal),
        "operators": [
            {
                "name": op.name,
                "option": op.option,
                "partition": op.partition,
                "precondition": sorted(op.precondition),
                "outcomes": [
                    {
                        "probability": o.probability,
                        "add": sorted(o.add),
                        "delete": sorted(o.delete),
                        "reward": o.reward,
                    }
                    for o in op.outcomes
                ],
            }
            for op in problem.operators
        ],
    }


def problem_from_dict(doc: dict[str, Any], where: str = "problem") -> PlanningProblem:
    """Inverse of :func:`problem_to_dict`; validates the result.

    Raises
    ------
    ModelFileError
        If keys are missing or of the wrong type.
    """
    try:
        ops = tuple(
            Operator(
                name=str(op["name"]),
                option=str(op["option"]),
                precondition=frozenset(op["precondition"]),
                outcomes=tuple(
                    Outcome(
                        float(o["probability"]),
                        frozenset(o["add"]),
                        frozenset(o["delete"]),
                        float(o["reward"]),
                    )
                    for o in op["outcomes"]
                ),
                partition=int(op.get("partition", -1)),
            )
            for op in doc["operators"]
        )
        problem = PlanningProblem(
            name=str(doc["name"]),
            predicates=tuple(doc["predicates"]),
            operators=ops,
            init=frozenset(doc["init"]),
            goal=frozenset(doc["goal"]),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelFileError(
            f"{where}: malformed planning problem ({type(exc).__name__}: {exc})"
        ) from None
    validate_problem(problem)
    return problem


def save_problem(
    path: str | os.PathLike[str], problem: PlanningProblem, meta: dict[str, Any] | None = None
) -> Path:
    """Write ``problem`` and ``meta`` (JSON-ready) to ``path`` atomically."""
    return save_json(
        path, KIND, {"problem": problem_to_dict(problem), "meta": dict(meta or {})}, version=VERSION
    )


def load_problem(path: str | os.PathLike[str]) -> tuple[PlanningProblem, dict[str, Any]]:
    """Read a file written by :func:`save_problem`.

    Raises
    ------
    ModelFileError
        Missing, foreign, other-version or malformed file.
    """
    doc = load_json(path, KIND, versions=(VERSION,))
    if "problem" not in doc:
        raise ModelFileError(f"{path}: no 'problem' entry")
    return problem_from_dict(doc["problem"], where=str(path)), dict(doc.get("meta") or {})
