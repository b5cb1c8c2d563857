"""Gaussian conditioning of the weight distribution on partial observations (pure functions).

Observing ``y = H w + eps`` with ``eps ~ N(0, R)``, ``R = diag(noise)``, turns the prior
``N(mu, Sigma)`` into the posterior (Paraschos et al. 2013, eq. 5–6; Bishop 2006, eq. 2.113–2.117)

    S      = H Sigma H^T + R = L L^T              (Cholesky)
    P      = L^-1 H Sigma
    mu'    = mu + P^T L^-1 (y - H mu)
    Sigma' = Sigma - P^T P                        (symmetric by construction)

Only triangular solves are used — no explicit inverse. ``H`` touches only the weight blocks
of the observed DOFs, so only its per-DOF part ``A_dof`` is passed and H is never formed.

**Information form for many phases.** Observing DOF d at n phases with ``Phi`` (n, K) gives a
likelihood that depends on the data only through ``G = Phi^T Phi`` and ``Phi^T y_d``. With
``G = V E V^T`` (eigendecomposition, null directions dropped) the r <= K compressed
observation ``y~_d = E^-1/2 V^T Phi^T y_d = (E^1/2 V^T) w_d + eps~``, ``eps~ ~ N(0, noise_d I)``,
has exactly the same likelihood in ``w`` — so the update above costs O(n K^2) to compress plus
a solve whose size no longer grows with n.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lapack

from kinesym.blas import small_blas
from kinesym.errors import ConditioningError

_LOG_2PI = math.log(2.0 * math.pi)
_potrf = lapack.dpotrf
_trtrs = lapack.dtrtrs


@small_blas
def gaussian_update(
    mean: np.ndarray,
    cov: np.ndarray,
    dims: np.ndarray,
    A_dof: np.ndarray,
    y: np.ndarray,
    noise: np.ndarray,
    *,
    with_evidence: bool = False,
) -> tuple[np.ndarray, np.ndarray] | tuple[np.ndarray, np.ndarray, float]:
    """Posterior of ``w ~ N(mean, cov)`` after observing ``A_dof w_d`` for each DOF d in ``dims``.

    The observation matrix is ``H = blockdiag_{d in dims}(A_dof)`` placed in the dim-major
    weight blocks of the observed DOFs; it is never formed. Equal to :func:`factor_update`
    followed by :func:`apply_update` (what a cached repeated conditioning runs).

    Parameters
    ----------
    mean : ndarray, shape (D*K,)
    cov : ndarray, shape (D*K, D*K)
    dims : ndarray of int, shape (q,)
        Observed DOFs.
    A_dof : ndarray, shape (r, K)
        Per-DOF observation matrix (basis rows, or their compressed form).
    y : ndarray, shape (q*r,)
        Observations, dim-major (all r rows of ``dims[0]`` first).
    noise : ndarray, shape (q*r,)
        Observation noise variances (> 0).
    with_evidence : bool
        Also return the log evidence ``log N(y | H mu, S) = -(m log 2 pi + log det S +
        |L^-1 (y - H mu)|^2) / 2`` (nats, m = q*r), from the same factorization. For
        compressed observations it is the evidence of the compressed vector, which differs
        from the raw one by a term that does not depend on ``mean``/``cov`` (so it ranks
        models of the same observation, e.g. mixture components, exactly).

    Returns
    -------
    mean_post : ndarray, shape (D*K,)
    cov_post : ndarray, shape (D*K, D*K)
    log_evidence : float
        Only with ``with_evidence``.
    """
    chol, gain_t, cov_post, log_det = factor_update(cov, dims, A_dof, noise)
    mean_post, white = apply_update(mean, dims, A_dof, chol, gain_t, y)
    if not with_evidence:
        return mean_post, cov_post
    return mean_post, cov_post, log_evidence(white, log_det)


@small_blas
def factor_update(
    cov: np.ndarray, dims: np.ndarray, A_dof: np.ndarray, noise: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """The part of the update that does not depend on the observed values (nor on the mean).

    Parameters
    ----------
    cov, dims, A_dof, noise
        As in :func:`gaussian_update`.

    Returns
    -------
    chol : ndarray, shape (m, m)
        Lower Cholesky factor L of ``S = H Sigma H^T + R``, m = q*r.
    gain_t : ndarray, shape (m, D*K)
        ``P = L^-1 H Sigma``.
    cov_post : ndarray, shape (D*K, D*K)
        ``Sigma - P^T P``.
    log_det : float
        ``log det S``.

    Raises
    ------
    ConditioningError
        If S is not positive definite (the noise is too small for this covariance).
    """
    p = cov.shape[0]
    r, k = A_dof.shape
    q = dims.shape[0]
    n_dims = p // k
    # H Sigma, shape (q*r, p): rows of the observed blocks of Sigma mapped through A_dof
    first = int(dims[0])
    if dims.tolist() == list(range(first, first + q)):  # contiguous DOFs (the object dims): a view
        rows = cov[first * k:(first + q) * k].reshape(q, k, p)
    else:
        rows = cov.reshape(n_dims, k, p)[dims]
    h_sigma = np.matmul(A_dof, rows).reshape(q * r, p)
    # S = H Sigma H^T + R, shape (q*r, q*r)
    s = np.matmul(h_sigma.reshape(q * r, n_dims, k)[:, dims, :], A_dof.T).reshape(q * r, q * r)
    s.flat[:: q * r + 1] += noise
    # LAPACK potrf/trtrs directly: the scipy.linalg wrappers cost more than these tiny solves
    chol, info = _potrf(s, lower=1, clean=1)
    if info != 0:
        raise ConditioningError(
            "the observations' covariance H Sigma H^T + noise is not positive definite; "
            "increase noise"
        )
    gain_t, info = _trtrs(chol, h_sigma, lower=1)
    if info != 0:  # pragma: no cover - potrf succeeded, so the factor is non-singular
        raise ConditioningError("triangular solve failed in conditioning")
    gain_t = np.ascontiguousarray(gain_t)  # L^-1 H Sigma
    downdate = gain_t.T @ gain_t  # numpy evaluates G^T G as a SYRK: exactly symmetric
    log_det = 2.0 * float(np.sum(np.log(np.diag(chol))))
    return chol, gain_t, np.subtract(cov, downdate, out=downdate), log_det


def apply_update(
    mean: np.ndarray, dims: np.ndarray, A_dof: np.ndarray, chol: np.ndarray, gain_t: np.ndarray, y: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The value-dependent part: ``mu' = mu + P^T L^-1 (y - H mu)`` (module docstring).

    Parameters
    ----------
    mean : ndarray, shape (D*K,)
    dims, A_dof, y
        As in :func:`gaussian_update`.
    chol, gain_t
        From :func:`factor_update` for the same ``dims``, ``A_dof`` and noise.

    Returns
    -------
    mean_post : ndarray, shape (D*K,)
    white : ndarray, shape (m,)
        The whitened innovation ``L^-1 (y - H mu)``.
    """
    r, k = A_dof.shape
    q = dims.shape[0]
    innovation = y - np.matmul(mean.reshape(-1, k)[dims], A_dof.T).reshape(q * r)
    white, _ = _trtrs(chol, innovation, lower=1)
    return mean + white @ gain_t, white


def log_evidence(white: np.ndarray, log_det: float) -> float:
    """``log N(y | H mu, S) = -(m log 2 pi + log det S + |L^-1 (y - H mu)|^2) / 2``, nats."""
    return -0.5 * (white.shape[0] * _LOG_2PI + log_det + float(white @ white))


def compress_observations(phi: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Information-form compression of observations at many phases (module docstring).

    Parameters
    ----------
    phi : ndarray, shape (n, K)
        Basis at the observed phases.
    values : ndarray, shape (n, q)
        Observed values of q DOFs at those phases.

    Returns
    -------
    A : ndarray, shape (r, K)
        Compressed per-DOF observation matrix ``E^1/2 V^T``, r <= min(n, K).
    y : ndarray, shape (r, q)
        Compressed observations; noise on them keeps the original per-DOF variance.
    """
    A, C = compression(phi)
    return A, C @ values


@small_blas
def compression(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The value-independent part of :func:`compress_observations`.

    Returns
    -------
    A : ndarray, shape (r, K)
        ``E^1/2 V^T``.
    C : ndarray, shape (r, n)
        ``E^-1/2 V^T Phi^T``: the compressed observations are ``C @ values``.
    """
    gram = phi.T @ phi
    e, v = np.linalg.eigh(gram)
    keep = e > 1e-12 * max(float(e[-1]), 1e-300)
    e, v = e[keep], v[:, keep]
    root = np.sqrt(e)
    return root[:, None] * v.T, (v.T @ phi.T) / root[:, None]


def stack_observations(y_dof: np.ndarray, noise_dof: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Dim-major observation vector and noise for :func:`gaussian_update`.

    Parameters
    ----------
    y_dof : ndarray, shape (r, q)
        Observed (or compressed) values, one column per observed DOF.
    noise_dof : ndarray, shape (q,)
        Noise variance per observed DOF.

    Returns
    -------
    y : ndarray, shape (q*r,)
    noise : ndarray, shape (q*r,)
    """
    r, q = y_dof.shape
    return y_dof.T.reshape(q * r), np.repeat(noise_dof, r)
