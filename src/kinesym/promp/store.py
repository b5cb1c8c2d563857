"""ProMP model files: ``kinesym.io`` ``.npz`` of kind ``"promp"``, version 1.

Arrays: ``weight_mean`` (D*K,), ``weight_cov`` (D*K, D*K), ``noise_var`` (D,), ``durations`` (N,).
Metadata: ``n_basis``, ``width``, ``ridge``, ``prior_strength``, ``dim_names``, ``n_demos``,
``conditioned_on`` (the list of conditioning steps applied, empty for a prior).
Loading checks every shape and value, so a file that is a kinesym ``promp`` by its header but
garbled inside still raises :class:`~kinesym.errors.ModelFileError`.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from kinesym.errors import KinesymError, ModelFileError
from kinesym.io import load_npz, save_npz

if TYPE_CHECKING:
    from kinesym.promp.model import ProMP

KIND = "promp"
VERSION = 1


def save_model(model: ProMP, path: str | os.PathLike[str]) -> Path:
    """Write a fitted ``model`` to ``path`` atomically; returns the path."""
    arrays = {
        "weight_mean": model.weight_mean,
        "weight_cov": model.weight_cov,
        "noise_var": model.noise_var_,
        "durations": model.durations_,
    }
    meta = {
        "n_basis": model.n_basis,
        "width": model.width,
        "ridge": model.ridge,
        "prior_strength": model.prior_strength,
        "dim_names": list(model.dim_names_),
        "n_demos": model.n_demos_,
        "conditioned_on": model.conditioned_on,
    }
    return save_npz(path, KIND, arrays, meta, version=VERSION)


def load_model(path: str | os.PathLike[str]) -> ProMP:
    """Read a model written by :func:`save_model`.

    Raises
    ------
    ModelFileError
        Missing, truncated, foreign, pickled, other version, or inconsistent contents.
    """
    from kinesym.promp.model import ProMP

    arrays, meta = load_npz(path, KIND, versions=(VERSION,))
    try:
        names = [str(n) for n in meta["dim_names"]]
        model = ProMP(
            int(meta["n_basis"]),
            width=float(meta["width"]),
            ridge=float(meta["ridge"]),
            prior_strength=float(meta["prior_strength"]),
            dim_names=names,
        )
        mean = np.array(arrays["weight_mean"], dtype=float)
        cov = np.array(arrays["weight_cov"], dtype=float)
        noise = np.array(arrays["noise_var"], dtype=float)
        durations = np.array(arrays["durations"], dtype=float)
        n_demos = int(meta["n_demos"])
        conditioned = list(meta.get("conditioned_on", []))
    except (KeyError, TypeError, ValueError, KinesymError) as exc:
        raise ModelFileError(f"{path}: promp file has missing or invalid entries ({exc})") from None
    d, k = len(names), model.n_basis
    problems = []
    if mean.shape != (d * k,):
        problems.append(f"weight_mean shape {mean.shape} != ({d * k},)")
    if cov.shape != (d * k, d * k):
        problems.append(f"weight_cov shape {cov.shape} != ({d * k}, {d * k})")
    if noise.shape != (d,) or np.any(noise <= 0):
        problems.append("noise_var must be (D,) positive")
    if durations.ndim != 1 or durations.shape[0] < 1 or np.any(durations <= 0):
        problems.append("durations must be a non-empty positive vector")
    if not problems and not all(np.all(np.isfinite(a)) for a in (mean, cov, noise, durations)):
        problems.append("non-finite values")
    if not problems and not np.allclose(cov, cov.T, rtol=1e-10, atol=1e-12 * float(np.abs(cov).max() + 1e-300)):
        problems.append("weight_cov is not symmetric")
    if problems:
        raise ModelFileError(f"{path}: corrupt promp file: {'; '.join(problems)}")
    model.weight_mean, model.weight_cov, model.noise_var_ = mean, cov, noise
    model.durations_ = durations
    model.duration_mean_ = float(durations.mean())
    model.duration_std_ = float(durations.std(ddof=1)) if durations.shape[0] > 1 else 0.0
    model.n_demos_, model.n_dims_, model.dim_names_ = n_demos, d, tuple(names)
    model.conditioned_on = conditioned
    return model
