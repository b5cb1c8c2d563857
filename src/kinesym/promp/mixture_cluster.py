"""Posture families: partitions of demonstrations from their standardized trajectories.

A redundant arm can reach the same object in several postures (the elbow swivel out on one
side of the table, in on the other). Such families are modes of the *joints given the
context*, so they are sought in the demos' trajectories of the non-context dims, not in their
weights: the ridge weights of every dim (a noise-only object height included) enter a distance
between weight vectors on an equal footing, and they drown the one joint that switches.

**Features.** The standardized trajectory of each chosen dim at ``n_phases`` phases
``z_p = p / n_phases`` (p = 1..n_phases), read off the standardized weights,
``f_idp = phi(z_p)^T w~_id`` — shape (N, len(dims) * n_phases). The pooled per-dim scale of
:func:`kinesym.promp.fit.standardization` includes the common motion, so a dim whose motion
is shared by all demos gets small between-demo spread, and one that differs per demo
(a switching swivel) large spread.

**Clustering.** A Gaussian mixture with diagonal covariances on the features, by EM
(Bishop 2006, §9.2.2, eq. 9.23–9.28 with ``Sigma_k = diag(s_k)``):

    r_ik ∝ pi_k prod_j N(f_ij | m_kj, s_kj)                  (E-step, log-sum-exp)
    N_k = sum_i r_ik,  pi_k = N_k / N,  m_k = sum_i r_ik f_i / N_k
    s_kj = sum_i r_ik (f_ij - m_kj)^2 / N_k + floor           (M-step)

A family's switching joint has a within-family spread orders of magnitude below its
between-family spread, which a diagonal model rewards directly. Starts: ``n_init`` k-means++
seedings (:func:`kinesym.promp.mixture_em.kmeans_pp_labels`) and a 1-D k-means split of
each dim's feature of widest spread (a family often shows in one joint only, which a seeding
on the full distance misses); the run with the highest log-likelihood wins. The responsibilities are
then the demo weights of one ProMP M-step per component (:func:`kinesym.promp.mixture_em.from_responsibilities`).
"""

from __future__ import annotations

import numpy as np

from kinesym.promp.basis import RBFBasis
from kinesym.promp.mixture_em import kmeans_pp_labels, log_sum_exp

N_FEATURE_PHASES = 5  #: phases per dim in the features
VARIANCE_FLOOR = 1e-3  #: added to every component variance (standardized units^2)
_LOG_2PI = float(np.log(2.0 * np.pi))


def trajectory_features(weights: np.ndarray, basis: RBFBasis, dims: np.ndarray,
                        n_phases: int = N_FEATURE_PHASES) -> np.ndarray:
    """Standardized trajectories of ``dims`` at ``n_phases`` phases in (0, 1], shape (N, q * n_phases).

    Parameters
    ----------
    weights : ndarray, shape (N, D, K)
        Standardized per-demo weights.
    basis : RBFBasis
    dims : ndarray of int, shape (q,)
    """
    phi = basis(np.arange(1, n_phases + 1) / n_phases)  # (P, K)
    return np.einsum("pk,ndk->ndp", phi, weights[:, dims, :]).reshape(weights.shape[0], -1)


def family_responsibilities(
    features: np.ndarray,
    n_components: int,
    rng: np.random.Generator,
    *,
    n_init: int = 5,
    n_phases: int = N_FEATURE_PHASES,
    max_iter: int = 200,
    tol: float = 1e-8,
) -> np.ndarray:
    """Responsibilities (N, M) of the best diagonal Gaussian mixture of ``features`` (N, F).

    Module docstring: EM from k-means++ starts and one 1-D split per dim (of its feature with
    the widest spread; ``features`` as :func:`trajectory_features` with ``n_phases``); with
    one component all ones.
    """
    n = features.shape[0]
    if n_components == 1:
        return np.ones((n, 1))
    starts = [kmeans_pp_labels(features, n_components, rng) for _ in range(n_init)]
    spread = features.var(axis=0).reshape(-1, n_phases)  # (dims, phases)
    widest = np.argmax(spread, axis=1) + n_phases * np.arange(spread.shape[0])  # each dim's widest phase
    starts += [_split_1d(features[:, j], n_components) for j in widest]
    best, best_ll = None, -np.inf
    for labels in starts:
        resp = np.zeros((n, n_components))
        resp[np.arange(n), labels] = 1.0
        resp, loglik = _em(features, resp, max_iter, tol)
        if loglik > best_ll:
            best, best_ll = resp, loglik
    assert best is not None
    return best


def _em(x: np.ndarray, resp: np.ndarray, max_iter: int, tol: float) -> tuple[np.ndarray, float]:
    n = x.shape[0]
    previous, loglik = -np.inf, -np.inf
    for _ in range(max_iter):
        n_k = resp.sum(axis=0)
        if np.any(n_k < 1.0):  # a component lost its demos: this start is degenerate
            return resp, -np.inf
        means = (resp.T @ x) / n_k[:, None]
        sq_dev = (x[:, None, :] - means[None]) ** 2  # (N, M, F), for the M- and the E-step
        var = np.einsum("ik,ikf->kf", resp, sq_dev) / n_k[:, None] + VARIANCE_FLOOR
        log_joint = np.log(n_k / n)[None, :] - 0.5 * (
            np.sum(_LOG_2PI + np.log(var), axis=1)[None, :] + np.einsum("ikf,kf->ik", sq_dev, 1.0 / var))
        log_norm = log_sum_exp(log_joint, axis=1)
        resp = np.exp(log_joint - log_norm[:, None])
        loglik = float(log_norm.sum())
        if abs(loglik - previous) < tol * n:
            break
        previous = loglik
    return resp, loglik


def _split_1d(values: np.ndarray, n_components: int, n_lloyd: int = 20) -> np.ndarray:
    """1-D k-means labels (N,) of one feature, started at its quantiles."""
    centers = np.quantile(values, (np.arange(n_components) + 0.5) / n_components)
    labels = np.full(values.shape[0], -1)
    for _ in range(n_lloyd):
        previous, labels = labels, np.argmin(np.abs(values[:, None] - centers[None, :]), axis=1)
        if np.array_equal(labels, previous):
            break
        counts = np.bincount(labels, minlength=n_components)
        sums = np.bincount(labels, weights=values, minlength=n_components)
        centers = np.where(counts > 0, sums / np.maximum(counts, 1), centers)
    return labels
