"""Phase and speed of one observed movement under many ProMPs at once (one batched search).

Action recognition asks every candidate model for its phase estimate at every camera frame
(Maeda et al., IJRR 2017, §5: the most likely primitive is the one whose phase-aligned
likelihood is highest). :func:`estimate_phases` is :func:`~kinesym.promp.estimate_phase` for
H models that share their basis (``n_basis``, ``width``) and observed dims. The likelihood
(eq. 14–16) and the search (coarse grid, refinement grid, parabola vertex per model) are those
of :mod:`kinesym.promp.phase_estimation` — its :class:`~kinesym.promp.phase_estimation.BatchScorer`
and :func:`~kinesym.promp.phase_estimation.search_speeds`, of which ``estimate_phase`` is the
case H = 1 — so each stage is one numpy evaluation over all H × C candidates instead of H
separate ones, and the per-call overhead of many small arrays is paid once. This module adds
the checks that H models and their observation sets fit together.

Each model may see its own values (e.g. the glove in each candidate target's frame); the time
stamps are shared. The per-model results equal :func:`estimate_phase`'s.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from kinesym.blas import small_blas
from kinesym.errors import PhaseEstimationError
from kinesym.promp.phase_estimation import (
    DEFAULT_OBS_NOISE,
    BatchScorer,
    PhaseEstimate,
    _check_observations,
    _check_speeds,
    check_elapsed,
    check_grids,
    search_speeds,
)
from kinesym.promp.validate import check_dims, check_noise

if TYPE_CHECKING:
    from kinesym.promp.model import ProMP


#: Most models one batched estimate scores.
MAX_MODELS = 10_000


@small_blas
def estimate_phases(
    promps: Sequence[ProMP],
    dims: Any,
    times_s: Any,
    values: Any,
    *,
    noise: Any = DEFAULT_OBS_NOISE,
    speeds: Sequence[float] | None = None,
    t0_s: float = 0.0,
    n_grid: int = 21,
    n_refine: int = 7,
) -> list[PhaseEstimate]:
    """:func:`~kinesym.promp.estimate_phase` under each of H models, in one batched search.

    Parameters
    ----------
    promps : sequence of ProMP, length H >= 1
        Fitted models with the same ``n_basis`` and ``width`` and the observed ``dims``.
    dims : int, str or sequence
        The q observed DOFs.
    times_s : array-like, shape (n_obs,)
        Seconds, non-decreasing, finite (shared).
    values : array-like, shape (n_obs, q) or (H, n_obs, q)
        Observations, shared or one set per model; NaN rows (the same rows in every set) are missed frames.
    noise, speeds, t0_s, n_grid, n_refine
        As for :func:`~kinesym.promp.estimate_phase`.

    Returns
    -------
    list of PhaseEstimate, length H

    Raises
    ------
    PhaseEstimationError
        No models, models with different bases, no finite observation, bad time stamps, speeds or grids.
    ConditioningError
        Bad dims, value shapes or noise.
    """
    if isinstance(promps, str | bytes) or not isinstance(promps, Sequence) or not 1 <= len(promps) <= MAX_MODELS:
        raise PhaseEstimationError(f"estimate_phases needs a list of 1..{MAX_MODELS} ProMPs, got "
                                   f"{type(promps).__name__}"[:200])
    from kinesym.promp.model import ProMP

    for m in promps:
        if not isinstance(m, ProMP):
            raise PhaseEstimationError(f"estimate_phases needs fitted ProMPs, got a {type(m).__name__}")
        m._require_fitted()
    first = promps[0]
    if any(m.n_basis != first.n_basis or m.width != first.width for m in promps):
        raise PhaseEstimationError("estimate_phases needs models with one basis (n_basis, width)")
    idx = check_dims(dims, first.dim_names_)
    for m in promps[1:]:
        if not np.array_equal(check_dims(dims, m.dim_names_), idx):
            raise PhaseEstimationError(f"the observed dims {dims!r} are not the same DOFs in every model")
    vals = np.asarray(values, dtype=float) if not isinstance(values, list) else np.stack(
        [np.asarray(v, dtype=float) for v in values])
    sets = vals if vals.ndim == 3 else vals[None].repeat(len(promps), axis=0)
    if sets.shape[0] != len(promps):
        raise PhaseEstimationError(f"values has {sets.shape[0]} observation sets for {len(promps)} models")
    checked = [_check_observations(times_s, v, idx.shape[0], t0_s) for v in sets]
    t, used = checked[0][0], checked[0][2]
    if any(not np.array_equal(u, used) for _, _, u in checked):
        raise PhaseEstimationError("every observation set must miss the same frames (NaN rows)")
    lo, hi = _check_speeds(speeds)
    check_grids(n_grid, n_refine)
    extra = check_noise(noise, idx.shape[0])
    rs = np.stack([m.noise_var_[idx] + extra for m in promps])
    nominal = np.array([m.duration_mean_ for m in promps])
    elapsed = (t[used] - t0_s)[None, :] / nominal[:, None]
    check_elapsed(elapsed, t[used], t0_s)
    score = BatchScorer(promps, idx, np.stack([y[used] for _, y, _ in checked]), rs, elapsed)
    return search_speeds(score, lo, hi, n_grid, n_refine, t, t0_s, nominal, used)


__all__ = ["BatchScorer", "estimate_phases"]
