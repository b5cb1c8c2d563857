"""What ``model.npz`` (kind ``"symbolic-model"``) holds, declared for :mod:`kinesym.validate`.

Metadata: ``domain``, ``state_names`` (n, unique), ``options`` (k, unique), ``factors``
(disjoint lists of state indices), ``symbols`` (name, factor index, variables, constrained
⊆ variables, partitions, and — when constrained — the KDE's bandwidth, threshold, entropy,
log volume), ``classifiers`` (per option group: features, factors, SVM and Platt
parameters), ``operators`` (option among ``options``; precondition, add and delete among
the symbol names; outcome probabilities finite in [0, 1] summing to at most 1; finite
rewards), ``partitions`` and ``stats``. Arrays per symbol ``i``: ``sym{i}_examples``
(m, |variables|) and, when constrained, ``sym{i}_samples`` (s, |constrained|),
``sym{i}_center`` and ``sym{i}_scale`` (|constrained|,), scale > 0; per classifier group
``g``: ``cls{g}_mean``, ``cls{g}_scale`` (f,), ``cls{g}_support_vectors`` (m, f),
``cls{g}_dual_coef`` (m,).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from kinesym.planning.problem_io import operator_spec
from kinesym.validate import Anything, Array, Int, ListOf, MapOf, Opt, Real, Schema, Str, Struct
from kinesym.validate.schema import Context

KIND = "symbolic-model"
VERSION = 1

_SYMBOL = Struct({
    "name": Str(nonempty=True, pattern=r"[^\s()]+"),
    "factor": Int(index_of="n_factors"),
    "variables": ListOf(Int(index_of="n"), min_len=1, unique=True),
    "constrained": ListOf(Int(index_of="n"), unique=True),
    "partitions": ListOf(Int(ge=0), unique=True),
    "bandwidth": Opt(Real(gt=0)),
    "threshold": Opt(Real()),
    "entropy": Opt(Real()),
    "log_volume": Opt(Real()),
})

_CLASSIFIER = Struct({
    "features": ListOf(Int(index_of="n"), unique=True),
    "factors": ListOf(Int(index_of="n_factors"), unique=True),
    "intercept": Real(),
    "gamma": Real(gt=0),
    "platt_a": Real(),
    "platt_b": Real(),
    "cv_score": Opt(Real(ge=0, le=1)),
})


def _check_arrays(arrays: dict[str, np.ndarray], meta: dict[str, Any], ctx: Context) -> None:
    factors = meta["factors"]
    flat = [v for f in factors for v in f]
    if len(set(flat)) != len(flat):
        ctx.fail("factors", "a state variable belongs to two factors")
    for i, s in enumerate(meta["symbols"]):
        where = f"symbols[{i}]"
        if not set(s["constrained"]) <= set(s["variables"]):
            ctx.fail(f"{where}.constrained", "must be a subset of the symbol's variables")
        if not set(s["variables"]) <= set(factors[s["factor"]]):
            ctx.fail(f"{where}.variables", f"are not all in factor {s['factor']}")
        ctx.array(f"sym{i}_examples", Array("real", shape=(f"m{i}", len(s["variables"]))))
        if s["constrained"]:
            for key in ("bandwidth", "threshold", "entropy", "log_volume"):
                if s.get(key) is None:
                    ctx.fail(f"{where}.{key}", "is missing for a constrained symbol")
            d = len(s["constrained"])
            ctx.array(f"sym{i}_samples", Array("real", shape=(f"s{i}", d)))
            ctx.array(f"sym{i}_center", Array("real", shape=(d,)))
            ctx.array(f"sym{i}_scale", Array("real", shape=(d,), gt=0))
    for g, c in meta["classifiers"].items():
        f = len(c["features"])
        ctx.array(f"cls{g}_mean", Array("real", shape=(f,)))
        ctx.array(f"cls{g}_scale", Array("real", shape=(f,), gt=0))
        ctx.array(f"cls{g}_support_vectors", Array("real", shape=(f"sv{g}", f)))
        ctx.array(f"cls{g}_dual_coef", Array("real", shape=(f"sv{g}",)))


def _check_symbol_names(value: list[Any], ctx: Context, name: str) -> None:
    names = [s["name"] for s in value]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        ctx.fail(name, f"symbol names repeat: {dup[:5]}")
    ctx.bind_set("symbol_names", names)


class _Symbols(ListOf):
    """The symbol list: each symbol valid, names unique and bound for the operators."""

    def check(self, value: Any, ctx: Context, name: str) -> Any:
        out = super().check(value, ctx, name)
        _check_symbol_names(out, ctx, name)
        return out


SCHEMA = Schema(
    kind=KIND,
    versions=(VERSION,),
    meta=Struct({
        "domain": Str(nonempty=True),
        "state_names": ListOf(Str(nonempty=True), min_len=1, unique=True, bind="n"),
        "options": ListOf(Str(nonempty=True), min_len=1, unique=True, bind_set="options"),
        "factors": ListOf(ListOf(Int(index_of="n"), min_len=1, unique=True), bind="n_factors"),
        "symbols": _Symbols(_SYMBOL),
        "classifiers": MapOf(_CLASSIFIER, key=Str(pattern=r"-?\d+")),
        "operators": ListOf(operator_spec("symbol_names", "options")),
        "partitions": ListOf(MapOf()),
        "stats": MapOf(Anything()),
    }),
    checks=(_check_arrays,),
)
