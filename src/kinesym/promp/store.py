"""ProMP model files: ``kinesym.io`` ``.npz`` of kind ``"promp"``, version 1.

Arrays: ``weight_mean`` (D*K,), ``weight_cov`` (D*K, D*K), ``noise_var`` (D,), ``durations`` (N,).
Metadata: ``n_basis``, ``width``, ``ridge``, ``prior_strength``, ``dim_names``, ``n_demos``,
``conditioned_on`` (the list of conditioning steps applied, empty for a prior).
Loading goes through :data:`SCHEMA` (:mod:`kinesym.validate`), so a file that is a kinesym
``promp`` by its header but garbled inside still raises :class:`~kinesym.errors.ModelFileError`
naming the field.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from kinesym.errors import KinesymError, ModelFileError
from kinesym.io import save_npz
from kinesym.validate import LIMITS, Array, Int, ListOf, MapOf, Opt, Real, Schema, Str, Struct
from kinesym.validate.schema import Context

if TYPE_CHECKING:
    from kinesym.promp.mixture import ProMPMixture
    from kinesym.promp.model import ProMP

KIND = "promp"
VERSION = 1
#: Longest demonstration a model file may record (seconds; a day).
MAX_DURATION_S = 86_400.0


def fit_meta(model: ProMP | ProMPMixture) -> dict:
    """The header fields a ProMP and a mixture file share: basis, fit settings, DOF names, demo count."""
    return {
        "n_basis": model.n_basis,
        "width": model.width,
        "ridge": model.ridge,
        "prior_strength": model.prior_strength,
        "dim_names": list(model.dim_names_),
        "n_demos": model.n_demos_,
        "conditioned_on": model.conditioned_on,
    }


def save_model(model: ProMP, path: str | os.PathLike[str]) -> Path:
    """Write a fitted ``model`` to ``path`` atomically; returns the path."""
    arrays = {
        "weight_mean": model.weight_mean,
        "weight_cov": model.weight_cov,
        "noise_var": model.noise_var_,
        "durations": model.durations_,
    }
    meta = fit_meta(model)
    return save_npz(path, KIND, arrays, meta, version=VERSION)


#: The metadata fields :func:`fit_meta` writes, as a ProMP and a mixture file both check them
#: (``K`` basis functions, ``D`` named dims).
FIT_META_FIELDS = {
    "n_basis": Int(ge=1, le=LIMITS.max_basis, bind="K"),
    "width": Real(gt=0),
    "ridge": Real(ge=0),
    "prior_strength": Real(gt=0),
    "dim_names": ListOf(Str(nonempty=True), min_len=1, unique=True, bind="D"),
    "n_demos": Int(ge=1),
    "conditioned_on": Opt(ListOf(MapOf())),
}
#: The arrays both files share: per-dim observation noise and the ``N`` demonstrations' durations.
FIT_ARRAYS = {
    "noise_var": Array("real", shape=("D",), gt=0),
    "durations": Array("real", shape=("N",), gt=0, le=MAX_DURATION_S),
}


def durations_match_demos(arrays: dict, meta: dict, ctx: Context) -> None:
    """A :class:`~kinesym.validate.Schema` check: ``n_demos`` equals the number of durations."""
    if meta["n_demos"] != ctx.symbols["N"]:
        ctx.fail("n_demos", f"is {meta['n_demos']} but durations has {ctx.symbols['N']} entries")


#: What a ``promp`` file holds (see the module docstring); ``Schema.load`` checks all of it.
SCHEMA = Schema(
    kind=KIND,
    versions=(VERSION,),
    meta=Struct(FIT_META_FIELDS),
    arrays={
        "weight_mean": Array("real", shape=("D*K",)),
        "weight_cov": Array("real", shape=("D*K", "D*K"), symmetric_psd=True),
        **FIT_ARRAYS,
    },
    checks=(durations_match_demos,),
)


def load_model(path: str | os.PathLike[str]) -> ProMP:
    """Read a model written by :func:`save_model`.

    Raises
    ------
    ModelFileError
        Missing, truncated, foreign, pickled, other version, or contents that break
        :data:`SCHEMA` (types, shapes, ranges, a covariance that is not symmetric PSD).
    """
    from kinesym.promp.model import ProMP

    arrays, meta, _ = SCHEMA.load(path)
    try:
        model = ProMP(meta["n_basis"], width=float(meta["width"]), ridge=float(meta["ridge"]),
                      prior_strength=float(meta["prior_strength"]), dim_names=meta["dim_names"])
    except KinesymError as exc:
        raise ModelFileError(f"{path}: promp file has invalid parameters ({exc})") from None
    durations = np.array(arrays["durations"], dtype=float)
    model.weight_mean = np.array(arrays["weight_mean"], dtype=float)
    model.weight_cov = np.array(arrays["weight_cov"], dtype=float)
    model.noise_var_ = np.array(arrays["noise_var"], dtype=float)
    model.durations_ = durations
    model.duration_mean_ = float(durations.mean())
    model.duration_std_ = float(durations.std(ddof=1)) if durations.shape[0] > 1 else 0.0
    model.n_demos_, model.n_dims_ = meta["n_demos"], len(meta["dim_names"])
    model.dim_names_ = tuple(meta["dim_names"])
    model.conditioned_on = list(meta.get("conditioned_on") or [])
    return model
