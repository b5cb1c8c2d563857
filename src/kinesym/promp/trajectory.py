"""Trajectory distributions implied by a weight distribution (pure functions).

With ``y_d(z) = phi(z)^T w_d`` and ``w ~ N(mu, Sigma)`` (dim-major blocks of size K):

    E[y_d(z)]               = phi(z)^T mu_d                                  (paper eq. 5)
    Cov[y_d(z), y_e(z)]     = phi(z)^T Sigma_{de} phi(z)  (+ Sigma_y,d if d == e)

All functions work on the (n, K) basis matrix and the (D, K, D, K) view of Sigma — never on
a (D*n, D*K) block-diagonal matrix.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from kinesym.blas import small_blas


@small_blas
def mean(phi: np.ndarray, weight_mean: np.ndarray, n_dims: int) -> np.ndarray:
    """Mean trajectory, shape (n, D), from basis (n, K) and weights (D*K,)."""
    return phi @ weight_mean.reshape(n_dims, phi.shape[1]).T


def _blocks(weight_cov: np.ndarray, n_dims: int) -> np.ndarray:
    k = weight_cov.shape[0] // n_dims
    return weight_cov.reshape(n_dims, k, n_dims, k)


@small_blas
def variance(phi: np.ndarray, weight_cov: np.ndarray, n_dims: int) -> np.ndarray:
    """Per-DOF variance from the weights alone, shape (n, D) (clipped at 0)."""
    diag_blocks = np.einsum("dkdl->dkl", _blocks(weight_cov, n_dims))
    return np.maximum(np.einsum("nk,dkl,nl->nd", phi, diag_blocks, phi), 0.0)


@small_blas
def covariance(phi: np.ndarray, weight_cov: np.ndarray, n_dims: int) -> np.ndarray:
    """Cross-DOF covariance at each phase from the weights alone, shape (n, D, D)."""
    return np.einsum("nk,dkel,nl->nde", phi, _blocks(weight_cov, n_dims), phi)


@small_blas
def psd_root(cov: np.ndarray) -> np.ndarray:
    """A factor F with ``F F^T = cov`` for a symmetric PSD matrix, shape (p, r).

    Eigendecomposition with negative round-off eigenvalues clipped to 0 (a conditioned
    covariance can be singular, where Cholesky fails).
    """
    e, v = np.linalg.eigh(0.5 * (cov + cov.T))
    keep = e > 1e-14 * max(float(e[-1]), 1e-300)
    return v[:, keep] * np.sqrt(e[keep])


@small_blas
def log_likelihood(
    phi: np.ndarray,
    values: np.ndarray,
    dims: np.ndarray,
    weight_mean: np.ndarray,
    weight_cov: np.ndarray,
    noise_var: np.ndarray,
    n_basis: int,
) -> float:
    """``log N(y | H mu, H Sigma H^T + R)`` for observations of some DOFs at n phases.

    Uses Woodbury and the matrix determinant lemma with ``Sigma = F F^T``
    (Bishop 2006, eq. C.7 and C.14):

        M      = I + F^T H^T R^-1 H F
        logdet = sum log r + log det M
        quad   = e^T R^-1 e - b^T M^-1 b,   b = F^T H^T R^-1 e,   e = y - H mu

    ``H^T R^-1 H`` is block diagonal over the observed DOFs (``Phi^T Phi / r_d``).

    Parameters
    ----------
    phi : ndarray, shape (n, K)
    values : ndarray, shape (n, q)
    dims : ndarray of int, shape (q,)
    weight_mean : ndarray, shape (D*K,)
    weight_cov : ndarray, shape (D*K, D*K)
    noise_var : ndarray, shape (D,)
        Sigma_y diagonal.
    n_basis : int

    Returns
    -------
    float
        Log density in nats.
    """
    n, q = values.shape
    cols = (dims[:, None] * n_basis + np.arange(n_basis)[None, :])  # (q, K)
    r = noise_var[dims]  # (q,)
    resid = values - phi @ weight_mean[cols].T  # (n, q)
    root = psd_root(weight_cov)[cols]  # (q, K, rank)
    gram = phi.T @ phi
    # F^T H^T R^-1 H F = sum_d F_d^T G F_d / r_d ;  b = sum_d F_d^T Phi^T e_d / r_d
    g_root = np.einsum("kl,qlr->qkr", gram, root)
    m = np.einsum("qks,qkr,q->sr", root, g_root, 1.0 / r)
    m[np.diag_indices_from(m)] += 1.0
    b = np.einsum("qkr,kq,q->r", root, phi.T @ resid, 1.0 / r)
    chol = np.linalg.cholesky(m)
    half = sla.solve_triangular(chol, b, lower=True, check_finite=False)  # L^-1 b
    logdet = n * float(np.sum(np.log(r))) + 2.0 * float(np.sum(np.log(np.diag(chol))))
    quad = float(np.sum(resid**2 / r)) - float(half @ half)
    return -0.5 * (n * q * np.log(2.0 * np.pi) + logdet + quad)
