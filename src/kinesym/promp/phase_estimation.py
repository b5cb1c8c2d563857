"""Phase and speed of a movement in progress from a partial, possibly sparse observation.

Maeda et al., "Phase estimation for fast action recognition and trajectory generation in
human–robot collaboration", IJRR 36(13–14), 2017, §3: the demonstrations are time-normalized
to phase [0, 1]; a new movement runs at an unknown *speed factor* ``alpha`` relative to the
nominal duration ``T = duration_mean_``, so an observation at ``t`` seconds after the start is
at phase ``z = alpha (t - t0) / T``. The phase is found as the time-scaling candidate that
maximizes the likelihood of the observed dims (their eq. 14–16),

    alpha* = argmax_alpha  log N(y_obs | H(alpha) mu_o, H(alpha) Sigma_oo H(alpha)^T + R)

where ``mu_o, Sigma_oo`` are the weight mean and covariance of the observed dims only (the
robot dims are marginalized out) and ``R = diag(Sigma_y + noise)``. Rows of ``H(alpha)`` are
the basis at the candidate phases, so only the observations that actually arrived enter the
likelihood: sparse and occluded streams need no interpolation. Phases past 1 are clipped to 1
(the movement has ended and holds its final pose).

**Cost.** Each candidate is evaluated with the Woodbury identity and the matrix determinant
lemma (Bishop 2006, eq. C.7 and C.14) with ``Sigma_oo = F F^T``:

    M(alpha) = I + sum_d F_d^T Phi^T Phi F_d / r_d          (q K x q K, Cholesky)
    log det S = n sum_d log r_d + log det M
    e^T S^-1 e = sum e^2 / r - |L_M^-1 b|^2,   b = sum_d F_d^T Phi^T e_d / r_d

so the cost is O(C n K^2 q + C (q K)^3) for C candidates, n observations, independent of
n beyond the Gram matrices. All candidates are evaluated in one batched numpy call
(:class:`BatchScorer`, for H models at once; one model is the case H = 1).

**Search.** A coarse grid of ``n_grid`` = 21 speeds over ``speeds = (lo, hi)`` (default
0.6–1.6 x nominal, step 0.05, linear in speed, i.e. in phase), then one refinement grid of
``n_refine`` = 7 speeds spanning the two coarse cells around the best candidate, then the
vertex of the parabola through the best refined candidate and its neighbours (clamped to the
range, kept only if its likelihood is higher). The prior over speeds is uniform on the range,
so this is the maximum-likelihood estimate. Measured on synthetic handovers
(:mod:`kinesym.promp.synthetic_handover`, 60 motions at speeds U(0.6, 1.6)): 26/11, 21/7,
16/5 and 11/5 candidates give the same median phase errors (0.010 at 30 % observed) to
1e-4; 21/7 keeps a margin against a multi-modal likelihood at ~0.6 ms per call.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from kinesym.blas import small_blas
from kinesym.errors import ConditioningError, PhaseEstimationError
from kinesym.promp import trajectory as _traj
from kinesym.promp.validate import check_dims, check_noise

if TYPE_CHECKING:
    from kinesym.promp.model import ProMP

DEFAULT_SPEEDS = (0.6, 1.6)  #: speed factors searched, relative to the nominal duration
DEFAULT_OBS_NOISE = 1e-4  #: observation noise variance added to Sigma_y (units^2; 1 cm std for metres)
_LOG_2PI = float(np.log(2.0 * np.pi))


@dataclass(frozen=True)
class PhaseEstimate:
    """Result of :func:`estimate_phase`.

    Attributes
    ----------
    speed : float
        Speed factor ``alpha`` (1 = the demonstrations' mean duration; 1.5 = 1.5x faster).
    duration_s : float
        Estimated total duration ``duration_mean_ / speed`` (s).
    phase_now : float
        Phase at the last time stamp given (observed or missed), clipped to [0, 1].
    phases : ndarray, shape (n_obs,)
        Phase of every row of the input, missed (NaN) rows included, clipped to [0, 1].
    log_likelihood : float
        Log density (nats) of the used observations at ``speed``.
    used : ndarray of bool, shape (n_obs,)
        Rows that entered the likelihood (False = missed frame).
    candidate_speeds : ndarray, shape (C,)
        Every speed evaluated (coarse and refined grids), ascending.
    candidate_log_likelihoods : ndarray, shape (C,)
        Their log-likelihoods (nats).
    t0_s : float
        Start time of the movement on the ``times_s`` clock (s), as given.
    """

    speed: float
    duration_s: float
    phase_now: float
    phases: np.ndarray
    log_likelihood: float
    used: np.ndarray
    candidate_speeds: np.ndarray
    candidate_log_likelihoods: np.ndarray
    t0_s: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (scalars only)."""
        return {"speed": self.speed, "duration_s": self.duration_s, "phase_now": self.phase_now,
                "log_likelihood": self.log_likelihood, "n_used": int(self.used.sum())}


#: Largest speed grid (candidates) one estimate evaluates.
MAX_GRID = 10_000
#: Farthest an observation may lie from the start, in nominal movement durations.
MAX_ELAPSED = 1e4


def check_grids(n_grid: Any, n_refine: Any) -> None:
    """Both speed grids are integers in ``3..MAX_GRID`` (checked before any work)."""
    for name, n in (("n_grid", n_grid), ("n_refine", n_refine)):
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 3 <= n <= MAX_GRID:
            raise PhaseEstimationError(f"{name} must be an integer in 3..{MAX_GRID}, got {n!r}"[:200])


def check_elapsed(elapsed: np.ndarray, t_used: np.ndarray, t0_s: float) -> None:
    """Observations within :data:`MAX_ELAPSED` nominal durations of the start (a wrong clock otherwise)."""
    if np.max(np.abs(elapsed)) > MAX_ELAPSED:
        raise PhaseEstimationError(f"the observations lie {np.max(np.abs(t_used - t0_s)):.3g} s from t0_s = "
                                   f"{t0_s!r}, more than {MAX_ELAPSED:g} movement durations: wrong clock?")


@small_blas  # per-frame call on small matrices: one BLAS thread (see kinesym.blas)
def estimate_phase(
    promp: ProMP,
    dims: Any,
    times_s: Any,
    values: Any,
    *,
    noise: Any = DEFAULT_OBS_NOISE,
    speeds: Sequence[float] | None = None,
    t0_s: float = 0.0,
    n_grid: int = 21,
    n_refine: int = 7,
) -> PhaseEstimate:
    """Most likely speed factor and phase of a partially observed movement (module docstring).

    Parameters
    ----------
    promp : ProMP
        A fitted (Interaction) ProMP; its ``duration_mean_`` is the nominal duration.
    dims : int, str or sequence of them
        The q observed DOFs (e.g. the human hand's xyz).
    times_s : array-like, shape (n_obs,)
        Seconds since the movement started, non-decreasing, finite.
    values : array-like, shape (n_obs, q)
        Observations; a row with any NaN is a missed frame and is skipped (inf is an error).
    noise : float or array-like, shape (q,)
        Observation noise variance (> 0) added to the model's Sigma_y, units^2.
    speeds : (float, float), optional
        Range ``(lo, hi)`` of speed factors searched, ``0 < lo < hi``; default (0.6, 1.6).
    t0_s : float
        Start time of the movement on the ``times_s`` clock (s).
    n_grid, n_refine : int
        Candidates of the coarse grid (>= 3) and of the refinement grid (>= 3).

    Returns
    -------
    PhaseEstimate

    Raises
    ------
    PhaseEstimationError
        No finite observation, bad time stamps, bad speed range or grid sizes.
    ConditioningError
        Bad dims, value shapes or noise.
    """
    from kinesym.promp.model import ProMP as _ProMP

    if not isinstance(promp, _ProMP):
        raise PhaseEstimationError(f"estimate_phase needs a fitted ProMP, got {type(promp).__name__} "
                                   "(for a mixture, estimate with each component or its most probable one)")
    promp._require_fitted()
    idx = check_dims(dims, promp.dim_names_)
    t, y, used = _check_observations(times_s, values, idx.shape[0], t0_s)
    lo, hi = _check_speeds(speeds)
    check_grids(n_grid, n_refine)
    r = promp.noise_var_[idx] + check_noise(noise, idx.shape[0])
    nominal = promp.duration_mean_
    elapsed = (t[used] - t0_s) / nominal  # phase per unit speed, shape (n,)
    check_elapsed(elapsed, t[used], t0_s)
    score = BatchScorer([promp], idx, y[used][None], r[None], elapsed[None])
    (estimate,) = search_speeds(score, lo, hi, n_grid, n_refine, t, t0_s, np.array([nominal]), used)
    if not np.isfinite(estimate.log_likelihood):
        raise PhaseEstimationError("the observations have no finite likelihood under the model at any speed")
    return estimate


def search_speeds(
    score: BatchScorer,
    lo: float,
    hi: float,
    n_grid: int,
    n_refine: int,
    t: np.ndarray,
    t0_s: float,
    nominal: np.ndarray,
    used: np.ndarray,
) -> list[PhaseEstimate]:
    """The search of the module docstring for H models at once: coarse grid, refinement, vertex.

    Parameters
    ----------
    score : BatchScorer
        Log-likelihoods of the H models' observations.
    lo, hi : float
        Speed range.
    n_grid, n_refine : int
        Candidates of the coarse and of the refinement grid.
    t : ndarray, shape (n_obs,)
        All time stamps (s), missed frames included.
    t0_s : float
    nominal : ndarray, shape (H,)
        Each model's nominal duration (s).
    used : ndarray of bool, shape (n_obs,)

    Returns
    -------
    list of PhaseEstimate, length H
    """
    h = nominal.shape[0]
    coarse = np.tile(np.linspace(lo, hi, int(n_grid)), (h, 1))
    coarse_ll = score(coarse)
    step = coarse[0, 1] - coarse[0, 0]
    best = coarse[np.arange(h), np.argmax(coarse_ll, axis=1)]
    fine = np.linspace(np.maximum(lo, best - step), np.minimum(hi, best + step), int(n_refine), axis=1)
    fine_ll = score(fine)
    vertex = np.array([[_parabola_vertex(fine[i], fine_ll[i], lo, hi)] for i in range(h)])
    vertex_ll = score(vertex)
    out = []
    for i in range(h):
        speed, speed_ll = float(vertex[i, 0]), float(vertex_ll[i, 0])
        j = int(np.argmax(fine_ll[i]))
        if fine_ll[i, j] > speed_ll:  # the parabola is a guess; never return a worse candidate
            speed, speed_ll = float(fine[i, j]), float(fine_ll[i, j])
        all_speeds = np.concatenate([coarse[i], fine[i], [speed]])
        all_ll = np.concatenate([coarse_ll[i], fine_ll[i], [speed_ll]])
        order = np.argsort(all_speeds, kind="stable")
        duration = nominal[i] / speed
        phases = np.clip((t - t0_s) / duration, 0.0, 1.0)
        out.append(PhaseEstimate(speed=speed, duration_s=float(duration), phase_now=float(phases[-1]),
                                 phases=phases, log_likelihood=speed_ll, used=used,
                                 candidate_speeds=all_speeds[order], candidate_log_likelihoods=all_ll[order],
                                 t0_s=float(t0_s)))
    return out


class BatchScorer:
    """Log-likelihoods of fixed observations under H models over H × C candidate speeds.

    The likelihood of the module docstring (Woodbury identity and determinant lemma), one
    numpy evaluation for all H × C candidates; :func:`estimate_phase` is the case H = 1.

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
        for m in promps:  # F with F F^T = Sigma_oo, (q K, s); a fitted model's block is positive definite
            block = m.weight_cov[cols[:, None], cols[None, :]]
            try:
                root = np.linalg.cholesky(block)
            except np.linalg.LinAlgError:  # a conditioned model can be singular: eigen root, zero-padded
                root = _traj.psd_root(block)
                root = np.hstack([root, np.zeros((root.shape[0], cols.shape[0] - root.shape[1]))])
            roots.append(root)
        root = np.stack(roots)  # (H, q K, s)
        self.root_t = np.ascontiguousarray(root.transpose(0, 2, 1))
        self.white = root / np.repeat(rs, k, axis=1)[:, :, None]  # F_d / r_d stacked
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
        proj = phi_t @ resid  # Phi^T e_d, (H, C, K, q)
        s = self.white.shape[2]
        # sum_d F_d^T G F_d / r_d as one product per model and candidate
        g_white = (gram[:, :, None] @ self.white.reshape(h, 1, q, k, s)).reshape(h, c, q * k, s)
        # bordered matrix [[M, b], [b^T, e^T R^-1 e]]: its Cholesky factor's last row is
        # [(L^-1 b)^T, sqrt(e^T R^-1 e - |L^-1 b|^2)] = [., sqrt(e^T S^-1 e)] (one factorization)
        aug = np.empty((h, c, s + 1, s + 1))
        aug[:, :, :s, :s] = self.root_t[:, None] @ g_white
        aug[:, :, np.arange(s), np.arange(s)] += 1.0
        b = (proj.swapaxes(-1, -2).reshape(h, c, 1, q * k) @ self.white[:, None])[:, :, 0]  # (H, C, s)
        aug[:, :, :s, s] = b
        aug[:, :, s, :s] = b
        energy = np.sum(resid * resid / self.r[:, None, None, :], axis=(2, 3))  # (H, C)
        # e^T S^-1 e >= 0 is the difference of two nearly equal numbers when the observations sit on
        # the mean; a relative jitter of 1e-10 keeps the bordered matrix positive definite.
        aug[:, :, s, s] = energy + 1e-10 * (1.0 + energy)
        try:
            chol = np.linalg.cholesky(aug)
        except np.linalg.LinAlgError:
            raise PhaseEstimationError("the phase likelihood is numerically singular for these observations "
                                       "(try a larger noise)") from None
        diag = np.diagonal(chol, axis1=2, axis2=3)
        logdet = 2.0 * np.sum(np.log(diag[:, :, :s]), axis=2)
        return -0.5 * (self.const[:, None] + logdet + diag[:, :, s] ** 2)


def _parabola_vertex(x: np.ndarray, f: np.ndarray, lo: float, hi: float) -> float:
    """Vertex of the parabola through the best sample and its neighbours, clamped to [lo, hi]."""
    j = int(np.argmax(f))
    if j == 0 or j == x.shape[0] - 1:
        return float(x[j])
    h = x[j + 1] - x[j]
    curvature = f[j - 1] - 2.0 * f[j] + f[j + 1]
    if not curvature < 0:
        return float(x[j])
    offset = 0.5 * h * (f[j - 1] - f[j + 1]) / curvature
    return float(np.clip(x[j] + np.clip(offset, -h, h), lo, hi))


def _check_speeds(speeds: Sequence[float] | None) -> tuple[float, float]:
    if speeds is None:
        return DEFAULT_SPEEDS
    try:
        pair = np.asarray(speeds, dtype=float)
    except (TypeError, ValueError):
        raise PhaseEstimationError(f"speeds must be a (lo, hi) pair of numbers, got {speeds!r}") from None
    if pair.shape != (2,) or not np.all(np.isfinite(pair)) or not 0 < pair[0] < pair[1]:
        raise PhaseEstimationError(f"speeds must be a finite (lo, hi) pair with 0 < lo < hi, got {speeds!r}")
    return float(pair[0]), float(pair[1])


def _check_observations(times_s: Any, values: Any, q: int, t0_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times (n,), values (n, q) and the mask of usable rows (n,)."""
    try:
        t = np.asarray(times_s, dtype=float)
        y = np.asarray(values, dtype=float)
        t0 = float(t0_s)
    except (TypeError, ValueError):
        raise PhaseEstimationError("times_s, values and t0_s must be numeric") from None
    if not np.isfinite(t0):
        raise PhaseEstimationError(f"t0_s must be finite, got {t0_s!r}")
    if t.ndim != 1 or t.shape[0] < 1:
        raise PhaseEstimationError(f"times_s must be a non-empty 1-D array, got shape {t.shape}")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise PhaseEstimationError("times_s must be finite and non-decreasing (seconds since the start)")
    if q == 1 and y.shape == t.shape:
        y = y.reshape(-1, 1)
    if y.shape != (t.shape[0], q):
        raise ConditioningError(f"values must have shape ({t.shape[0]}, {q}), got {y.shape}")
    if np.any(np.isinf(y)):
        raise ConditioningError("values contain inf (use NaN rows for missed frames)")
    used = ~np.any(np.isnan(y), axis=1)
    if not used.any():
        raise PhaseEstimationError("no observation: every row of values is a missed frame (NaN)")
    return t, y, used
