"""``problem.json``: a :class:`~kinesym.types.PlanningProblem` plus metadata, versioned JSON."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from kinesym.errors import KinesymError, ModelFileError
from kinesym.io import save_json
from kinesym.planning.determinize import validate_problem
from kinesym.types import Operator, Outcome, PlanningProblem
from kinesym.validate import Int, JsonSchema, ListOf, MapOf, Opt, Real, Str, Struct
from kinesym.validate.schema import Context

KIND = "planning-problem"
VERSION = 1
#: Outcome probabilities of one operator may exceed 1 by this much (rounding).
PROBABILITY_SLACK = 1e-6


def check_outcomes(op: dict[str, Any], ctx: Context, name: str) -> None:
    """Outcome probabilities of one operator sum to at most 1 (plus rounding slack)."""
    total = sum(o["probability"] for o in op["outcomes"])
    if total > 1.0 + PROBABILITY_SLACK:
        ctx.fail(f"{name}.outcomes", f"probabilities sum to {total:.9g} > 1")


def operator_spec(symbols: str, options: str | None = None) -> Struct:
    """Spec of one operator whose symbols come from the bound set ``symbols``."""
    outcome = Struct({
        "probability": Real(ge=0, le=1),
        "add": ListOf(Str(member_of=symbols), unique=True),
        "delete": ListOf(Str(member_of=symbols), unique=True),
        "reward": Real(),
    })
    return Struct({
        "name": Str(nonempty=True, pattern=r"[^\s()]+"),
        "option": Str(member_of=options) if options else Str(nonempty=True),
        "precondition": ListOf(Str(member_of=symbols), unique=True),
        "partition": Opt(Int(ge=-1)),
        "outcomes": ListOf(outcome, min_len=1),
    }, check_fn=check_outcomes)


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
                partition=int(-1 if op.get("partition") is None else op["partition"]),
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


#: What ``problem.json`` holds: predicates (unique), init and goal among them, operators whose
#: symbols are predicates, outcome probabilities in [0, 1] summing to at most 1, finite rewards,
#: and metadata naming the domain and the model symbol of each predicate.
SCHEMA = JsonSchema(
    kind=KIND,
    versions=(VERSION,),
    doc=Struct({
        "problem": Struct({
            "name": Str(nonempty=True),
            "predicates": ListOf(Str(nonempty=True, pattern=r"[^\s()]+"), min_len=1, unique=True,
                                 bind_set="predicates"),
            "init": ListOf(Str(member_of="predicates"), unique=True),
            "goal": ListOf(Str(member_of="predicates"), min_len=1, unique=True),
            "operators": ListOf(operator_spec("predicates")),
        }),
        "meta": Opt(Struct({
            "domain": Opt(Str(nonempty=True)),
            "symbols": Opt(MapOf(Str(nonempty=True), key=Str(member_of="predicates"))),
            "goal_source": Opt(Str()),
            "seed": Opt(Int(ge=0)),
        })),
    }),
)


def load_problem(path: str | os.PathLike[str]) -> tuple[PlanningProblem, dict[str, Any]]:
    """Read a file written by :func:`save_problem`, checked against :data:`SCHEMA`.

    Raises
    ------
    ModelFileError
        Missing, foreign, other-version or malformed file (naming the field).
    """
    doc, _ = SCHEMA.load(path)
    try:
        problem = problem_from_dict(doc["problem"], where=str(path))
    except KinesymError as exc:
        if isinstance(exc, ModelFileError):
            raise
        raise ModelFileError(f"{path}: {exc}") from None
    return problem, dict(doc.get("meta") or {})
