"""Mixture model files: ``kinesym.io`` ``.npz`` of kind ``"promp-mixture"``, version 1.

Arrays: ``gating`` (M,), ``weight_means`` (M, D*K), ``weight_covs`` (M, D*K, D*K) (each
symmetric PSD), ``noise_var`` (D,), ``durations`` (N,). The header a ProMP file has too
(:data:`kinesym.promp.store.FIT_META_FIELDS`, the same bounds on ``noise_var`` and
``durations``): ``n_basis``, ``width``, ``ridge``, ``prior_strength``, ``dim_names``,
``n_demos``, ``conditioned_on``; then ``n_components`` (M) and the fit settings
``requested_components`` (an int or ``"auto"``), ``context_dims``, ``pooling``, ``selection``
(the scores of ``"auto"``), ``partition`` and ``gate`` (the context gate of a family
mixture, :mod:`kinesym.promp.mixture_gate`, as lists; absent in older files). Loading goes through
:data:`SCHEMA` (:mod:`kinesym.validate`); every defect raises
:class:`~kinesym.errors.ModelFileError` naming the field. :func:`load_motion_model` reads
either a ``promp`` or a ``promp-mixture`` file.
"""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from kinesym.errors import KinesymError, ModelFileError
from kinesym.io import file_kind, save_npz
from kinesym.promp.mixture_gate import ContextGate
from kinesym.promp.store import FIT_ARRAYS, FIT_META_FIELDS, durations_match_demos, fit_meta
from kinesym.validate import Anything, Array, Int, ListOf, MapOf, Opt, Real, Schema, Str, Struct
from kinesym.validate.fields import check_symmetric_psd
from kinesym.validate.schema import Context

if TYPE_CHECKING:
    from kinesym.promp.mixture import ProMPMixture
    from kinesym.promp.model import ProMP

KIND = "promp-mixture"
PARTITION_CHOICES = ("auto", "weights", "trajectories")  # ProMPMixture's partition
VERSION = 1


def save_mixture(model: ProMPMixture, path: str | os.PathLike[str]) -> Path:
    """Write a fitted mixture to ``path`` atomically; returns the path."""
    arrays = {
        "gating": model.gating_,
        "weight_means": np.array([c.weight_mean for c in model.components_]),
        "weight_covs": np.array([c.weight_cov for c in model.components_]),
        "noise_var": model.noise_var_,
        "durations": model.durations_,
    }
    meta = {
        **fit_meta(model),
        "n_components": model.n_components_,
        "requested_components": model.n_components,
        "context_dims": model.context_dims,
        "pooling": model.pooling,
        "selection": getattr(model, "selection_", None),
        "partition": model.partition,
        "gate": None if getattr(model, "gate_", None) is None else model.gate_.to_dict(),
    }
    return save_npz(path, KIND, arrays, meta, version=VERSION)


def _consistent(arrays: dict, meta: dict, ctx: Context) -> None:
    durations_match_demos(arrays, meta, ctx)
    if meta["n_components"] != ctx.symbols["M"]:
        ctx.fail("n_components", f"is {meta['n_components']} but gating has {ctx.symbols['M']} entries")
    if abs(float(arrays["gating"].sum()) - 1.0) > 1e-6:
        ctx.fail("gating", f"must sum to 1, sums to {float(arrays['gating'].sum()):.6g}")
    for k, cov in enumerate(arrays["weight_covs"]):
        check_symmetric_psd(cov, ctx, f"weight_covs[{k}]")
    gate = meta.get("gate")
    if gate is not None:
        _check_gate(gate, ctx)


def _check_gate(gate: dict, ctx: Context) -> None:
    """The context gate (kinesym.promp.mixture_gate): c distinct dims of the model, finite (M, c) coefficients."""
    m = ctx.symbols["M"]
    try:
        dims = np.asarray(gate["dims"], dtype=int)
        parts = [np.asarray(gate[key], dtype=float) for key in ("center", "spread", "coef", "intercept")]
    except (KeyError, TypeError, ValueError):
        ctx.fail("gate", "must hold dims, center, spread, coef and intercept as numbers")
    c = dims.shape[0] if dims.ndim == 1 else -1
    shapes = [(c,), (c,), (m, c), (m,)]
    if c < 1 or any(p.shape != want for p, want in zip(parts, shapes, strict=True)):
        ctx.fail("gate", f"must have {m} components over c >= 1 context dims (shapes {shapes})")
    if np.any(dims < 0) or np.any(dims >= ctx.symbols["D"]) or np.unique(dims).shape[0] != c:
        ctx.fail("gate", "dims must be distinct dims of the model")
    if not all(np.all(np.isfinite(p)) for p in parts) or np.any(parts[1] <= 0):
        ctx.fail("gate", "must be finite, with a positive spread")


#: What a ``promp-mixture`` file holds (module docstring); ``Schema.load`` checks all of it.
SCHEMA = Schema(
    kind=KIND,
    versions=(VERSION,),
    meta=Struct({
        **FIT_META_FIELDS,
        "n_components": Int(ge=1),
        "requested_components": Opt(Anything()),
        "context_dims": Opt(ListOf(Int(ge=0, index_of="D"), unique=True)),
        "pooling": Opt(Real(ge=0)),
        "selection": Opt(MapOf()),
        "partition": Opt(Str(choices=PARTITION_CHOICES)),
        "gate": Opt(MapOf()),
    }),
    arrays={
        "gating": Array("real", shape=("M",), ge=0, le=1),
        "weight_means": Array("real", shape=("M", "D*K")),
        "weight_covs": Array("real", shape=("M", "D*K", "D*K")),
        **FIT_ARRAYS,
    },
    checks=(_consistent,),
)


def load_mixture(path: str | os.PathLike[str]) -> ProMPMixture:
    """Read a mixture written by :func:`save_mixture`.

    Raises
    ------
    ModelFileError
        Missing, truncated, foreign, pickled, other version, or contents that break :data:`SCHEMA`.
    """
    from kinesym.promp.mixture import ProMPMixture

    arrays, meta, _ = SCHEMA.load(path)
    requested = meta["requested_components"]
    try:
        model = ProMPMixture(
            requested if requested is not None else meta["n_components"],
            meta["n_basis"],
            width=float(meta["width"]),
            ridge=float(meta["ridge"]),
            prior_strength=float(meta["prior_strength"]),
            dim_names=meta["dim_names"],
            context_dims=meta["context_dims"],
            pooling=float(meta["pooling"] or 0.0),
            partition=meta.get("partition") or "auto",
        )
    except KinesymError as exc:
        raise ModelFileError(f"{path}: promp-mixture file has invalid parameters ({exc})") from None
    durations = np.array(arrays["durations"], dtype=float)
    components = []
    for mean, cov in zip(arrays["weight_means"], arrays["weight_covs"], strict=True):
        comp = copy.copy(model._template)
        comp._set_distribution(np.array(mean, dtype=float), np.array(cov, dtype=float),
                               np.array(arrays["noise_var"], dtype=float), durations,
                               meta["dim_names"], meta["n_demos"])
        components.append(comp)
    model._install(components, np.array(arrays["gating"], dtype=float), list(meta["conditioned_on"] or []))
    model.selection_ = meta["selection"]
    model.gate_ = None if meta.get("gate") is None else ContextGate.from_dict(meta["gate"])
    return model


def load_motion_model(path: str | os.PathLike[str]) -> ProMP | ProMPMixture:
    """Load a ``promp`` or a ``promp-mixture`` file, whichever ``path`` holds.

    Raises
    ------
    ModelFileError
        Unreadable, or a kinesym file of another kind.
    """
    from kinesym.promp.store import load_model

    kind = file_kind(path)
    if kind == KIND:
        return load_mixture(path)
    if kind in ("promp", None):  # None: let the promp loader say what is wrong with the file
        return load_model(path)
    raise ModelFileError(f"{path}: holds a {kind!r}, expected a 'promp' or {KIND!r} motion model")

