"""Phase and speed of one observed movement under many ProMPs at once (one batched search).

Action recognition asks every candidate model for its phase estimate at every camera frame
(Maeda et al., IJRR 2017, §5: the most likely primitive is the one whose phase-aligned
likelihood is highest). :func:`estimate_phases` is :func:`~kinesym.promp.estimate_phase` for
H models that share their basis (``n_basis``, ``width``) and observed dims: the same
likelihood (eq. 14–16, with the Woodbury identity and the determinant lemma of
:mod:`kinesym.promp.phase_estimation`), the same coarse grid, refinement grid and parabola
vertex per model — but each stage is one numpy evaluation over all H × C candidates instead of
H separate ones, so the per-call overhead of many small arrays is paid once.

Each model may see its own values (e.g. the glove in each candidate target's frame); the time
stamps are shared. The per-model results equal :func:`estimate_phase`'s up to rounding.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from kinesym.blas import small_blas
from kinesym.errors import PhaseEstimationError
from kinesym.promp import trajectory as _traj
from kinesym.promp.phase_estimation import (
    DEFAULT_OBS_NOISE,
    PhaseEstimate,
    _check_observations,
    _check_speeds,
    _parabola_vertex,
    check_elapsed,
    check_grids,
)
from kinesym.promp.validate import check_dims, check_noise

if TYPE_CHECKING:
    from kinesym.promp.model import ProMP

_LOG_2PI = float(np.log(2.0 * np.pi))


class BatchScorer:
    """Log-likelihoods of fixed observations under H models over H × C candidate speeds.

    Parameters
    ----------
    promps : sequence of ProMP, length H
        Fitted models with one basis.
    idx : ndarray, shape (q,)
        Observed dims (the same in every model).
    ys : ndarray, shape (H, n, q)
        Used observations per model.
    rs : ndarray, shape (H, q)
        Noise variances per model (Sigma_y + perception noise).
    elapsed : ndarray, shape (H, n)
        Seconds since the start over each model's nominal duration (phase per unit speed).
    """

    def __init__(self, promps: Sequence[ProMP], idx: np.ndarray, ys: np.ndarray, rs: np.ndarray,
                 elapsed: np.ndarray) -> None:
        k = promps[0].n_basis
        cols = (idx[:, None] * k + np.arange(k)[None, :]).reshape(-1)  # (q K,)
        self.basis = promps[0]._basis
        self.mean = np.stack([m.weight_mean[cols].reshape(idx.shape[0], k) for m in promps])  # (H, q, K)
        roots = []
        for m in promps:
            block = m.weight_cov[cols[:, None], cols[None, :]]
            try:
                root = np.linalg.cholesky(block)
            except np.linalg.LinAlgError:  # a conditioned model can be singular: eigen root, zero-padded
                root = _traj.psd_root(block)
                root = np.hstack([root, np.zeros((root.shape[0], cols.shape[0] - root.shape[1]))])
            roots.append(root)
        root = np.stack(roots)  # (H, q K, s)
        self.root_t = np.ascontiguousarray(root.transpose(0, 2, 1))
        self.white = root / np.repeat(rs, k, axis=1)[:, :, None]
        self.y, self.r, self.elapsed = ys, rs, elapsed
        n, q = ys.shape[1], ys.shape[2]
        self.const = n * q * _LOG_2PI + n * np.sum(np.log(rs), axis=1)  # (H,)

    def __call__(self, speeds: np.ndarray) -> np.ndarray:
        """Log-likelihood (nats) per model and candidate, shape (H, C), for ``speeds`` of shape (H, C)."""
        h, c = speeds.shape
        _, n, q = self.y.shape
        k = self.mean.shape[2]
        z = np.minimum(speeds[:, :, None] * self.elapsed[:, None, :], 1.0)  # (H, C, n)
        phi = self.basis(z.reshape(-1)).reshape(h, c, n, k)
        resid = self.y[:, None] - phi @ self.mean.transpose(0, 2, 1)[:, None]  # (H, C, n, q)
        phi_t = phi.swapaxes(-1, -2)
        gram = phi_t @ phi  # (H, C, K, K)
        proj = phi_t @ resid  # (H, C, K, q)
        s = self.white.shape[2]
        g_white = (gram[:, :, None] @ self.white.reshape(h, 1, q, k, s)).reshape(h, c, q * k, s)
        aug = np.empty((h, c, s + 1, s + 1))
        aug[:, :, :s, :s] = self.root_t[:, None] @ g_white
        aug[:, :, np.arange(s), np.arange(s)] += 1.0
        b = (proj.swapaxes(-1, -2).reshape(h, c, 1, q * k) @ self.white[:, None])[:, :, 0]  # (H, C, s)
        aug[:, :, :s, s] = b
        aug[:, :, s, :s] = b
        energy = np.sum(resid * resid / self.r[:, None, None, :], axis=(2, 3))  # (H, C)
        aug[:, :, s, s] = energy + 1e-10 * (1.0 + energy)  # jitter as in phase_estimation._Scorer
        try:
            chol = np.linalg.cholesky(aug)
        except np.linalg.LinAlgError:
            raise PhaseEstimationError("the phase likelihood is numerically singular for these observations "
                                       "(try a larger noise)") from None
        diag = np.diagonal(chol, axis1=2, axis2=3)
        logdet = 2.0 * np.sum(np.log(diag[:, :, :s]), axis=2)
        return -0.5 * (self.const[:, None] + logdet + diag[:, :, s] ** 2)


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

    h = len(promps)
    coarse = np.tile(np.linspace(lo, hi, int(n_grid)), (h, 1))
    coarse_ll = score(coarse)
    step = coarse[0, 1] - coarse[0, 0]
    best = coarse[np.arange(h), np.argmax(coarse_ll, axis=1)]
    fine = np.linspace(np.maximum(lo, best - step), np.minimum(hi, best + step), int(n_refine), axis=1)
    fine_ll = score(fine)
    vertex = np.array([[_parabola_vertex(fine[i], fine_ll[i], lo, hi)] for i in range(h)])
    vertex_ll = score(vertex)
    out = []
    for i, m in enumerate(promps):
        speed, speed_ll = float(vertex[i, 0]), float(vertex_ll[i, 0])
        j = int(np.argmax(fine_ll[i]))
        if fine_ll[i, j] > speed_ll:  # the parabola is a guess; never return a worse candidate
            speed, speed_ll = float(fine[i, j]), float(fine_ll[i, j])
        all_speeds = np.concatenate([coarse[i], fine[i], [speed]])
        all_ll = np.concatenate([coarse_ll[i], fine_ll[i], [speed_ll]])
        order = np.argsort(all_speeds, kind="stable")
        duration = m.duration_mean_ / speed
        phases = np.clip((t - t0_s) / duration, 0.0, 1.0)
        out.append(PhaseEstimate(speed=speed, duration_s=float(duration), phase_now=float(phases[-1]),
                                 phases=phases, log_likelihood=speed_ll, used=used,
                                 candidate_speeds=all_speeds[order], candidate_log_likelihoods=all_ll[order],
                                 t0_s=float(t0_s)))
    return out


__all__ = ["BatchScorer", "estimate_phases"]
