"""Choosing the number of mixture components by cross-validated held-out likelihood.

For each candidate M = 1..``max_components`` (at most N / 4), 5-fold cross-validation fits
the mixture (:mod:`.mixture_em`) on the training folds and scores every held-out demo:

* with ``context_dims`` (how the model is used — e.g. the 9 object dims): the held-out
  demo's context dims are observed at phase 0 with the model's own noise ``Sigma_y``, the
  mixture is conditioned (each component by the same Gaussian update as :meth:`ProMP.condition`
  and gated by its evidence), and the score is the log density of the demo's other dims under
  the conditioned mixture's per-step marginals, ``sum_{t,d} log sum_k pi'_k N(y_td | m_ktd,
  v_ktd)`` at 20 phases (its fitted trajectory, standardized units);
* without: the log density ``log p(w)`` of its weights under the mixture.

The M with the highest total wins. BIC (span coordinates, ``r + r(r+1)/2`` parameters per
component) is recorded for comparison only: with ~36 demos and r ~ 35 it charges ~1200 nats
per component and always chose M = 1 in our measurements, also where held-out prediction
clearly preferred more.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from kinesym.promp import condition as _cond
from kinesym.promp import mixture_em as _em
from kinesym.promp.basis import RBFBasis
from kinesym.promp.fit import prior_target
from kinesym.promp.mixture_em import log_sum_exp
from kinesym.promp.validate import check_dims

MIN_DEMOS_PER_COMPONENT = 4  #: "auto" tries M <= N / this
CV_FOLDS = 5
_N_SCORE_PHASES = 20


def select_components(
    weights: np.ndarray,
    names: Sequence[str],
    basis: RBFBasis,
    noise_var: np.ndarray,
    *,
    context_dims: Any,
    prior_strength: float,
    pooling: float,
    max_components: int,
    n_init: int,
    max_iter: int,
    rng: np.random.Generator,
) -> tuple[int, _em.MixtureFit, _em.Subspace, dict[str, Any]]:
    """Best M, its fit on all demos (and their subspace), and a JSON-ready record of the scores.

    Parameters
    ----------
    weights : ndarray, shape (N, D, K)
        Standardized per-demo weights.
    names : sequence of str, length D
    basis : RBFBasis
    noise_var : ndarray, shape (D,)
        ``Sigma_y`` in standardized units.
    context_dims : int, str, sequence or None
    """
    n, d, k = weights.shape
    candidates = list(range(1, max(1, min(max_components, n // MIN_DEMOS_PER_COMPONENT)) + 1))
    flat = weights.reshape(n, d * k)
    ctx = None if context_dims is None else check_dims(context_dims, names)
    folds = np.array_split(rng.permutation(n), min(CV_FOLDS, n))
    heldout = {m: 0.0 for m in candidates}
    for test in folds:
        train = np.setdiff1d(np.arange(n), test)
        sub = _em.make_subspace(flat[train], prior_target(weights[train]), k)
        c = sub.coordinates(flat[train])
        for m in candidates:
            fit = _em.fit_mixture(c, sub, m, prior_strength, pooling=pooling, rng=rng, n_init=n_init,
                                  max_iter=max_iter)
            if ctx is None:
                heldout[m] += float(_em.mixture_log_density(fit, sub, flat[test]).sum())
            else:
                heldout[m] += predictive_log_likelihood(fit, sub, weights[test], ctx, basis, noise_var)
    sub = _em.make_subspace(flat, prior_target(weights), k)
    c = sub.coordinates(flat)
    full = {m: _em.fit_mixture(c, sub, m, prior_strength, pooling=pooling, rng=rng, n_init=n_init,
                               max_iter=max_iter) for m in candidates}
    bic = {m: _em.bic(fit, n) for m, fit in full.items()}
    best = max(candidates, key=lambda m: heldout[m])
    return best, full[best], sub, {
        "method": "heldout_loglik" if ctx is None else "heldout_predictive_loglik",
        "context_dims": None if ctx is None else ctx.tolist(),
        "folds": len(folds),
        "heldout_loglik_per_demo": {str(m): heldout[m] / n for m in candidates},
        "bic": {str(m): bic[m] for m in candidates},
        "bic_choice": min(candidates, key=lambda m: bic[m]),
        "chosen": best,
    }


def predictive_log_likelihood(
    fit: _em.MixtureFit,
    sub: _em.Subspace,
    weights: np.ndarray,
    ctx: np.ndarray,
    basis: RBFBasis,
    noise_var: np.ndarray,
) -> float:
    """Sum over held-out demos (weights (n, D, K)) of the conditioned per-step log density."""
    n, d, k = weights.shape
    means, covs = fit.full(sub)
    phi0 = basis(0.0)
    phi = basis(np.linspace(0.0, 1.0, _N_SCORE_PHASES))
    rest = np.setdiff1d(np.arange(d), ctx)
    log_gate0 = np.log(np.maximum(fit.gating, 1e-300))
    total = 0.0
    for i in range(n):
        y, r = _cond.stack_observations(phi0 @ weights[i, ctx].T, noise_var[ctx])
        target = phi @ weights[i, rest].T  # (T, R)
        log_gate, terms = [], []
        for j in range(fit.gating.shape[0]):
            mean, cov, evidence = _cond.gaussian_update(means[j], covs[j], ctx, phi0, y, r, with_evidence=True)
            blocks = cov.reshape(d, k, d, k)[rest, :, rest, :]  # (R, K, K)
            var = np.einsum("tk,rkl,tl->tr", phi, blocks, phi) + noise_var[rest]
            m = phi @ mean.reshape(d, k)[rest].T
            terms.append(-0.5 * (np.log(2.0 * np.pi * var) + (target - m) ** 2 / var))
            log_gate.append(log_gate0[j] + evidence)
        gate = np.array(log_gate) - log_sum_exp(log_gate)
        total += float(log_sum_exp(gate[:, None, None] + np.array(terms), axis=0).sum())
    return total
