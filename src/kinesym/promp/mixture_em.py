"""EM for a Gaussian mixture over ProMP weight vectors, each component regularized like a ProMP.

The mixture of (Interaction) ProMPs (Ewerton et al., ICRA 2015, §III; Maeda et al., Auton.
Robots 41(3), 2017, §4) models the stacked per-demo weights as ``p(w) = sum_k pi_k N(w | mu_k,
Sigma_k)``, learned by EM (Bishop 2006, §9.2.2). The M-step gives each component the single
ProMP's Normal–inverse-Wishart MAP covariance (:mod:`kinesym.promp.fit`, step 3) with the
responsibilities as demo weights:

    N_k = sum_i r_ik,   mu_k = sum_i r_ik w_i / N_k,   pi_k = N_k / N
    Sigma_k = (S_k + nu_0 T_k + b_k Sigma) / (N_k + nu_0 + b_k),   b_k = beta (N - N_k)
    S_k = sum_i r_ik (w_i - mu_k)(w_i - mu_k)^T,   T_k = (N_k T_k^local + nu_0 T) / (N_k + nu_0)

where ``T_k^local`` is the ProMP target (per-DOF mean per-weight variance, same floor) of the
component's own weighted demos, ``T`` that of all demos, and ``Sigma`` the single ProMP's
covariance of all demos. With one component ``b_1 = 0``, ``T_1 = T`` and this is exactly the
single ProMP. Why a local target: a component covers part of the workspace, where the object
varies less than over all of it; shrinking toward the global spread would drown its local
object–joint slope. Why pooling (``beta`` = ``pooling`` pseudo-demos per demo the component
does not own, a hierarchical prior): a component of ~12 demos estimates its 160 x 160
covariance poorly; borrowing the all-demo covariance measured, on 36 synthetic table reaches
(leave-one-out joint RMSE / ±2σ coverage, M = 2, 3, 4): beta = 0 -> 0.040/0.96, 0.042/0.92,
0.048/0.87; beta = 0.1 -> 0.039/0.96, 0.038/0.95, 0.040/0.96; beta = 0.3 -> 0.040/0.95,
0.039/0.95, 0.038/0.96 (single ProMP 0.048/0.93); with "auto", beta = 0.1 -> 0.041/0.95 and
beta = 0.2 (the default) -> 0.039/0.96.

**The p >> N subspace.** With N ~ 36 demos and P = D K ~ 160 weights, whiten by the global
target, ``x = T^-1/2 (w - w_bar)``, and let ``U`` (P x r, r <= N - 1) span the centred
training data; ``c = U^T x`` are the demos' coordinates. EM maximizes the likelihood of the
coordinates ``c`` — the only directions the demos inform — under the components' marginals
``N_r(m_k, A_k)``, ``A_k = U^T T^-1/2 Sigma_k T^-1/2 U``, so every step is r-dimensional. Off
the span all training demos have zero residual, and a full-space density there would only
reward the component with the smallest prior variance (measured: with it EM collapsed to one
component on 36 synthetic reaches, P - r = 132). The full ``Sigma_k`` (for conditioning and
for scoring held-out demos, which do leave the span) is rebuilt from ``S_k`` and ``T_k``.
All factorizations are Cholesky; no matrix is inverted explicitly; responsibilities are
normalized in log space (log-sum-exp). EM stops when the training log-likelihood changes by
less than ``tol * N`` nats.

**Initialization.** ``n_init`` seeded k-means++ seedings (Arthur & Vassilvitskii 2007) on c,
each refined by 10 Lloyd steps into hard responsibilities, then EM; the run with the highest
training log-likelihood wins.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

_LOG_2PI = float(np.log(2.0 * np.pi))


def log_sum_exp(a: np.ndarray | list, axis: int | None = None) -> np.ndarray:
    """``log sum exp(a)`` along ``axis``, shifted by the maximum (no overflow, -inf safe)."""
    a = np.asarray(a, dtype=float)
    top = np.max(a, axis=axis, keepdims=True)
    top = np.where(np.isfinite(top), top, 0.0)
    out = np.log(np.sum(np.exp(a - top), axis=axis, keepdims=True)) + top
    return out.reshape(()) if axis is None else np.squeeze(out, axis=axis)


@dataclass(frozen=True)
class Subspace:
    """Whitened span of training weights (module docstring).

    Attributes
    ----------
    center : ndarray, shape (P,)
        Mean training weight vector.
    sqrt_target : ndarray, shape (P,)
        ``T^1/2`` (diagonal, global target).
    basis : ndarray, shape (P, r)
        Orthonormal columns spanning the whitened, centred training weights.
    n_basis : int
        Weights per DOF (K), for per-DOF targets.
    """

    center: np.ndarray
    sqrt_target: np.ndarray
    basis: np.ndarray
    n_basis: int

    @property
    def rank(self) -> int:
        return int(self.basis.shape[1])

    def coordinates(self, w: np.ndarray) -> np.ndarray:
        """Span coordinates ``c = U^T T^-1/2 (w - center)`` of weights (n, P), shape (n, r)."""
        return ((w - self.center) / self.sqrt_target) @ self.basis


def make_subspace(w: np.ndarray, target: np.ndarray, n_basis: int) -> Subspace:
    """Subspace of training weights ``w`` (N, P) whitened by ``target`` = diag T (P,)."""
    center = w.mean(axis=0)
    root = np.sqrt(target)
    _, sv, vt = np.linalg.svd((w - center) / root, full_matrices=False)
    keep = sv > 1e-10 * max(float(sv[0]) if sv.size else 0.0, 1e-300)
    return Subspace(center, root, np.ascontiguousarray(vt[keep].T), int(n_basis))


@dataclass(frozen=True)
class MixtureFit:
    """A fitted mixture, in subspace coordinates plus what rebuilds the full covariances.

    Attributes
    ----------
    gating : ndarray, shape (M,)
        Mixing weights ``pi_k`` (sum 1).
    means : ndarray, shape (M, r)
        ``m_k``.
    covs : ndarray, shape (M, r, r)
        Subspace covariances ``A_k``.
    scatters : ndarray, shape (M, r, r)
        Weighted scatter ``S_k`` in subspace coordinates.
    targets : ndarray, shape (M, P)
        ``T_k`` in whitened units (``T_k / T``).
    counts : ndarray, shape (M,)
        ``N_k``.
    prior_strength : float
    pooling : float
        ``beta`` of the pooled prior (module docstring).
    global_scatter : ndarray, shape (r, r)
        Scatter of all training coordinates.
    log_likelihood : float
        Of the training coordinates (nats).
    n_iter : int
    converged : bool
    """

    gating: np.ndarray
    means: np.ndarray
    covs: np.ndarray
    scatters: np.ndarray
    targets: np.ndarray
    counts: np.ndarray
    prior_strength: float
    pooling: float
    global_scatter: np.ndarray
    log_likelihood: float = 0.0
    n_iter: int = 0
    converged: bool = False

    def full(self, sub: Subspace) -> tuple[np.ndarray, np.ndarray]:
        """Component means (M, P) and covariances (M, P, P) in (standardized) weight units."""
        root, u = sub.sqrt_target, sub.basis
        means = sub.center + root * (self.means @ u.T)
        covs = np.empty((self.gating.shape[0], u.shape[0], u.shape[0]))
        n = float(self.counts.sum())
        for k in range(self.gating.shape[0]):
            whitened = u @ self.scatters[k] @ u.T
            whitened[np.diag_indices_from(whitened)] += self.prior_strength * self.targets[k]
            beta = self.pooling * (n - self.counts[k])
            glob = u @ self.global_scatter @ u.T
            glob[np.diag_indices_from(glob)] += self.prior_strength
            whitened += beta * glob / (n + self.prior_strength)
            whitened /= self.counts[k] + self.prior_strength + beta
            cov = root[:, None] * whitened * root[None, :]
            covs[k] = 0.5 * (cov + cov.T)
        return means, covs


def _m_step(c: np.ndarray, resp: np.ndarray, sub: Subspace, prior_strength: float, pooling: float,
            shared: np.ndarray | None = None) -> MixtureFit:
    n, r = c.shape
    shared = c.T @ c if shared is None else shared  # the scatter a component borrows from
    m = resp.shape[1]
    u, k = sub.basis, sub.n_basis
    n_k = resp.sum(axis=0)
    safe = np.maximum(n_k, 1e-300)
    means = (resp.T @ c) / safe[:, None]
    # the global target's floor, in whitened units (kinesym.promp.fit.prior_target)
    target = sub.sqrt_target**2
    floor = 1e-6 * float(target.max()) / target
    scatters, covs, targets = np.empty((m, r, r)), np.empty((m, r, r)), np.empty((m, u.shape[0]))
    for j in range(m):
        centred = c - means[j]
        scatter = (centred * resp[:, j:j + 1]).T @ centred
        scatters[j] = 0.5 * (scatter + scatter.T)
        per_weight = np.sum((u @ scatters[j]) * u, axis=1) / safe[j]  # diag(U S U^T) / N_k
        local = np.repeat(per_weight.reshape(-1, k).mean(axis=1), k)
        local = np.maximum(local, floor)
        targets[j] = (n_k[j] * local + prior_strength) / (n_k[j] + prior_strength)
        a = scatters[j] + prior_strength * ((u * targets[j][:, None]).T @ u)  # S + nu_0 U^T T_k U
        beta = pooling * (n - n_k[j])  # + beta A_global (module docstring)
        a = a + beta * (shared + prior_strength * np.eye(r)) / (n + prior_strength)
        covs[j] = 0.5 * (a + a.T) / (n_k[j] + prior_strength + beta)
    return MixtureFit(n_k / n, means, covs, scatters, targets, n_k, prior_strength, pooling, shared)


def span_log_densities(fit: MixtureFit, c: np.ndarray) -> np.ndarray:
    """``log pi_k + log N_r(c_i | m_k, A_k)``, shape (n, M)."""
    out = np.empty((c.shape[0], fit.gating.shape[0]))
    r = c.shape[1]
    for k in range(fit.gating.shape[0]):
        chol = np.linalg.cholesky(fit.covs[k])
        z = sla.solve_triangular(chol, (c - fit.means[k]).T, lower=True, check_finite=False)
        out[:, k] = np.log(max(fit.gating[k], 1e-300)) - 0.5 * (
            r * _LOG_2PI + 2.0 * np.sum(np.log(np.diag(chol))) + np.sum(z * z, axis=0)
        )
    return out


def mixture_log_density(fit: MixtureFit, sub: Subspace, w: np.ndarray, cols: np.ndarray | None = None) -> np.ndarray:
    """``log p(w_i)`` (nats) under the full-space mixture, shape (n,).

    With ``cols`` (indices into P) the marginal density of those weights ``w[:, cols]``.
    """
    means, covs = fit.full(sub)
    if cols is not None:
        means, covs, w = means[:, cols], covs[:, cols[:, None], cols[None, :]], w[:, cols]
    terms = np.empty((w.shape[0], fit.gating.shape[0]))
    p = w.shape[1]
    for k in range(fit.gating.shape[0]):
        chol = np.linalg.cholesky(covs[k])
        z = sla.solve_triangular(chol, (w - means[k]).T, lower=True, check_finite=False)
        terms[:, k] = np.log(max(fit.gating[k], 1e-300)) - 0.5 * (
            p * _LOG_2PI + 2.0 * np.sum(np.log(np.diag(chol))) + np.sum(z * z, axis=0)
        )
    return log_sum_exp(terms, axis=1)


def kmeans_pp_labels(c: np.ndarray, n_components: int, rng: np.random.Generator, n_lloyd: int = 10) -> np.ndarray:
    """Hard labels (n,) from k-means++ seeding plus ``n_lloyd`` Lloyd steps on coordinates c (n, r)."""
    n = c.shape[0]
    centers = [c[int(rng.integers(n))]]
    dist = np.sum((c - centers[0]) ** 2, axis=1)
    for _ in range(1, n_components):
        total = float(dist.sum())
        pick = int(rng.choice(n, p=dist / total)) if total > 0 else int(rng.integers(n))
        centers.append(c[pick])
        dist = np.minimum(dist, np.sum((c - c[pick]) ** 2, axis=1))
    cen = np.array(centers)
    labels = np.full(n, -1)
    for _ in range(n_lloyd):
        previous, labels = labels, np.argmin(np.sum((c[:, None, :] - cen[None]) ** 2, axis=2), axis=1)
        if np.array_equal(labels, previous):  # converged: further steps change nothing
            break
        for k in range(n_components):
            if np.any(labels == k):
                cen[k] = c[labels == k].mean(axis=0)
    return labels


def from_responsibilities(c: np.ndarray, resp: np.ndarray, sub: Subspace, prior_strength: float,
                          pooling: float = 0.2) -> MixtureFit:
    """One M-step (module docstring) from given responsibilities ``resp`` (N, M), scored on c (N, r).

    The components of a partition found elsewhere (:mod:`.mixture_cluster`), regularized as
    EM's, except that the pooled prior borrows the *within-component* scatter
    ``S_W = sum_k S_k`` (the classes' pooled covariance, as in linear discriminant analysis;
    Hastie et al. 2009, eq. 4.10) instead of the all-demo scatter: where the components are
    posture families the all-demo covariance holds the switch itself (the swivel's jump
    correlated with the object's y), and borrowing it would tilt every family's swivel with y.
    With one component the two are the same. ``log_likelihood`` is that of the training
    coordinates.
    """
    n_k = np.maximum(resp.sum(axis=0), 1e-300)
    means = (resp.T @ c) / n_k[:, None]
    within = sum(((c - mu) * r[:, None]).T @ (c - mu) for mu, r in zip(means, resp.T, strict=True))
    fit = _m_step(c, resp, sub, prior_strength, pooling, shared=0.5 * (within + within.T))
    loglik = float(log_sum_exp(span_log_densities(fit, c), axis=1).sum())
    return MixtureFit(fit.gating, fit.means, fit.covs, fit.scatters, fit.targets, fit.counts,
                      prior_strength, pooling, fit.global_scatter, loglik, 1, True)


def fit_mixture(
    c: np.ndarray,
    sub: Subspace,
    n_components: int,
    prior_strength: float,
    *,
    pooling: float = 0.2,
    rng: np.random.Generator,
    n_init: int = 5,
    max_iter: int = 300,
    tol: float = 1e-6,
) -> MixtureFit:
    """EM on subspace coordinates c (N, r) from ``n_init`` k-means++ starts; the best run."""
    n = c.shape[0]
    best: MixtureFit | None = None
    for _ in range(1 if n_components == 1 else n_init):
        labels = kmeans_pp_labels(c, n_components, rng) if n_components > 1 else np.zeros(n, dtype=int)
        resp = np.zeros((n, n_components))
        resp[np.arange(n), labels] = 1.0
        previous, converged = -np.inf, False
        for iteration in range(1, max_iter + 1):  # noqa: B007 (reported below)
            fit = _m_step(c, resp, sub, prior_strength, pooling)
            log_joint = span_log_densities(fit, c)
            log_norm = log_sum_exp(log_joint, axis=1)
            resp = np.exp(log_joint - log_norm[:, None])
            loglik = float(log_norm.sum())
            if abs(loglik - previous) < tol * n:
                converged = True
                break
            previous = loglik
        fit = MixtureFit(fit.gating, fit.means, fit.covs, fit.scatters, fit.targets, fit.counts,
                         prior_strength, pooling, fit.global_scatter, loglik, iteration, converged)
        if best is None or fit.log_likelihood > best.log_likelihood:
            best = fit
    assert best is not None
    return best


def bic(fit: MixtureFit, n: int) -> float:
    """Bayesian information criterion ``-2 log L + n_params log N`` of the span coordinates."""
    m, r = fit.means.shape
    n_params = m * (r + r * (r + 1) // 2) + (m - 1)
    return -2.0 * fit.log_likelihood + n_params * float(np.log(n))
