"""Learning the weight distribution N(mu_w, Sigma_w) from demonstrations (pure functions).

Three steps (Paraschos et al. 2013, §2.1 "learning from demonstrations"; the paper's eq. 5–6):

1. **Standardize** each DOF d by its pooled offset ``m_d`` and scale ``s_d``. Because the basis
   is a partition of unity, ``y_d = s_d * (phi^T w~_d) + m_d = phi^T (s_d w~_d + m_d 1)``: the
   map back to original units is exact and leaves no hidden offset.
2. **Per-demo weights by ridge regression**, one K×K system per demo shared by all D DOFs:
   ``W_i = (Phi_i^T Phi_i + lambda_i I)^-1 Phi_i^T Y_i`` with ``lambda_i = ridge * T_i``, solved
   by Cholesky for the (K, D) right-hand side. Memory is O(N·T·D); the (D·T)×(D·K)
   block-diagonal design matrix is never formed. Residuals give the per-DOF observation
   variance ``Sigma_y`` (unbiased: divided by ``sum_i T_i - N K``).
3. **Regularized full covariance** of the stacked weights. With N ≈ 18 demos and D·K ≈ 160
   weights the sample scatter ``S`` has rank ≤ N-1. We use the Normal–inverse-Wishart
   posterior (Murphy 2012, *Machine Learning: A Probabilistic Perspective*, §4.6.3, eq. 4.209–
   4.214) with ``kappa_0 = 0`` (flat prior on the mean), prior scale ``Psi_0 = nu_0 * T`` and
   ``nu_0`` pseudo-demonstrations, and report the posterior scale per degree of freedom

       Sigma~ = (S + nu_0 T) / (N + nu_0)

   i.e. the MAP estimate without the ``+ D·K + 1`` of the exact inverse-Wishart mode — in
   this p >> N regime that term would shrink every variance by N / (N + D·K) and wreck
   calibration. The target ``T = blockdiag(tau_d I_K)`` is isotropic per standardized DOF
   with ``tau_d`` the DOF's mean per-weight sample variance. ``T`` contributes no cross-DOF
   terms, and with small ``nu_0`` the data's object–joint covariances are scaled by only
   ``N / (N + nu_0)`` — unlike shrinkage to a diagonal with a data-driven weight
   (Ledoit–Wolf picks ~0.5+ here), which wipes out the coupling.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from kinesym.errors import DemonstrationError
from kinesym.promp.basis import RBFBasis
from kinesym.validate.limits import check_allocation


@dataclass(frozen=True)
class StandardizedWeights:
    """Per-demo weights in standardized units and the map back (steps 1–2).

    Attributes
    ----------
    weights : ndarray, shape (N, D, K)
    offset, scale : ndarray, shape (D,)
        Per-DOF standardization ``y~ = (y - offset) / scale``.
    noise_var : ndarray, shape (D,)
        ``Sigma_y`` in original units^2.
    durations : ndarray, shape (N,)
        Seconds.
    dim_names : tuple of str
    """

    weights: np.ndarray
    offset: np.ndarray
    scale: np.ndarray
    noise_var: np.ndarray
    durations: np.ndarray
    dim_names: tuple[str, ...]

    def bookkeeping(self) -> tuple[np.ndarray, np.ndarray, tuple[str, ...], int]:
        """``(noise_var, durations, dim_names, n_demos)`` for ``ProMP._set_distribution``."""
        return self.noise_var, self.durations, self.dim_names, int(self.weights.shape[0])

    def to_original(self, mean_std: np.ndarray, cov_std: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Weight mean (P,) and covariance (P, P) in original units.

        ``w_d = s_d w~_d + m_d 1`` is exact for a partition-of-unity basis (step 1).

        Raises
        ------
        DemonstrationError
            If the result overflows float64.
        """
        k = self.weights.shape[2]
        s = np.repeat(self.scale, k)
        with np.errstate(over="ignore", invalid="ignore"):
            mean = s * mean_std + np.repeat(self.offset, k)
            cov = cov_std * s[:, None] * s[None, :]
        if not (np.all(np.isfinite(cov)) and np.all(np.isfinite(mean))):
            raise DemonstrationError(
                "demonstration values are too large: their variance overflows float64 (rescale the units)"
            )
        return mean, cov


def standardized_weights(
    basis: RBFBasis,
    arrays: Sequence[np.ndarray],
    phases: Sequence[np.ndarray],
    ridge: float,
    durations: np.ndarray,
    dim_names: tuple[str, ...],
) -> StandardizedWeights:
    """Steps 1–2 for validated demos ``arrays`` (each (T_i, D)) at ``phases`` (each (T_i,))."""
    with np.errstate(over="ignore", invalid="ignore"):
        offset, scale = standardization(arrays)
        standardized = [(a - offset) / scale for a in arrays]
        weights, resid_var = demo_weights(basis, phases, standardized, ridge)
        noise_var = np.maximum(resid_var, 1e-12) * scale**2
    if not (np.all(np.isfinite(weights)) and np.all(np.isfinite(noise_var))):
        raise DemonstrationError(
            "demonstration values are too large: their variance overflows float64 (rescale the units)"
        )
    return StandardizedWeights(weights, offset, scale, noise_var, np.asarray(durations, dtype=float), dim_names)


def standardization(trajectories: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Pooled per-DOF mean and standard deviation over all steps of all demos.

    Returns
    -------
    offset, scale : ndarray, shape (D,)
        A DOF that never varies gets scale 1.
    """
    stacked = np.concatenate(trajectories, axis=0)
    offset = stacked.mean(axis=0)
    scale = stacked.std(axis=0)
    tiny = 1e-12 * np.maximum(1.0, np.abs(offset))
    return offset, np.where(scale > tiny, scale, 1.0)


def demo_weights(
    basis: RBFBasis,
    phases: Sequence[np.ndarray],
    standardized: Sequence[np.ndarray],
    ridge: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Ridge weights of every demo and the per-DOF residual variance.

    Parameters
    ----------
    basis : RBFBasis
        Shared basis with K functions.
    phases : sequence of ndarray, each shape (T_i,)
    standardized : sequence of ndarray, each shape (T_i, D)
        Standardized trajectories.
    ridge : float
        Per-sample ridge coefficient (>= 0); ``lambda_i = ridge * T_i``.

    Returns
    -------
    weights : ndarray, shape (N, D, K)
        Dim-major weights of each demo, standardized units.
    residual_var : ndarray, shape (D,)
        Unbiased residual variance per DOF, standardized units.
    """
    k = basis.n_basis
    n = len(phases)
    d = standardized[0].shape[1]
    longest = max(p.shape[0] for p in phases)
    if k > longest:
        raise DemonstrationError(f"{k} basis functions are more than the {longest} samples of the longest "
                                 "demonstration: the weights would be undetermined (lower n_basis)")
    check_allocation("the ProMP weight covariance", (d * k, d * k), error=DemonstrationError)
    weights = np.empty((n, d, k))
    sq = np.zeros(d)
    n_samples = 0
    eye = np.eye(k)
    for i, (z, y) in enumerate(zip(phases, standardized, strict=True)):
        phi = basis(z)
        gram = phi.T @ phi
        lam = ridge * z.shape[0] + 1e-12 * np.trace(gram) / k
        factor = sla.cho_factor(gram + lam * eye, lower=True, check_finite=False)
        w = sla.cho_solve(factor, phi.T @ y, check_finite=False)  # (K, D)
        weights[i] = w.T
        resid = y - phi @ w
        sq += np.einsum("td,td->d", resid, resid)
        n_samples += z.shape[0]
    dof = max(n_samples - n * k, n)
    return weights, sq / dof


def weight_distribution(weights: np.ndarray, prior_strength: float) -> tuple[np.ndarray, np.ndarray]:
    """Mean and NIW-regularized covariance of stacked per-demo weights (module docstring, step 3).

    Parameters
    ----------
    weights : ndarray, shape (N, D, K)
        Standardized per-demo weights.
    prior_strength : float
        ``nu_0`` >= 0, in pseudo-demonstrations.

    Returns
    -------
    mean : ndarray, shape (D*K,)
    cov : ndarray, shape (D*K, D*K)
        Dim-major; symmetric positive definite when ``prior_strength > 0``.
    """
    n, d, k = weights.shape
    flat = weights.reshape(n, d * k)
    mean = flat.mean(axis=0)
    centred = flat - mean
    scatter = centred.T @ centred
    return mean, map_covariance(scatter, n, prior_target(weights), prior_strength)


def prior_target(weights: np.ndarray) -> np.ndarray:
    """Diagonal of the prior scale ``T = blockdiag(tau_d I_K)`` (module docstring, step 3).

    Parameters
    ----------
    weights : ndarray, shape (N, D, K)
        Standardized per-demo weights.

    Returns
    -------
    ndarray, shape (D*K,)
        ``tau_d`` (the DOF's mean per-weight sample variance, floored at 1e-6 of the largest)
        repeated K times.
    """
    n, d, k = weights.shape
    centred = weights - weights.mean(axis=0)
    per_dof = np.einsum("ndk,ndk->d", centred, centred) / (n * k)
    floor = 1e-6 * max(float(per_dof.max()), 1e-12)
    return np.repeat(np.maximum(per_dof, floor), k)


def map_covariance(scatter: np.ndarray, n_eff: float, target: np.ndarray, prior_strength: float) -> np.ndarray:
    """``(S + nu_0 T) / (n + nu_0)`` for a (weighted) scatter S of n (effective) demos.

    Parameters
    ----------
    scatter : ndarray, shape (P, P)
        Overwritten (used as the output buffer).
    n_eff : float
        Number (or total responsibility) of the demos in ``scatter``.
    target : ndarray, shape (P,)
        Diagonal of T (:func:`prior_target`).
    prior_strength : float
        ``nu_0``.

    Returns
    -------
    ndarray, shape (P, P)
        Symmetric.
    """
    cov = scatter
    cov[np.diag_indices_from(cov)] += prior_strength * target
    cov /= n_eff + prior_strength
    return 0.5 * (cov + cov.T)
