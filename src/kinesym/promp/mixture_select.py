"""Choosing the number of mixture components by cross-validated held-out likelihood.

The candidates are M = 1 (the single ProMP) and, for each M = 2..``max_components`` (at most
N / 4), one mixture per partition: ``"weights"``, EM over the standardized weights
(:mod:`.mixture_em`); ``"trajectories"``, posture families clustered on the standardized
trajectories of the non-context dims (:mod:`.mixture_cluster`) with a context gate
(:mod:`.mixture_gate`). 5-fold cross-validation fits every candidate on the training folds
(clustering included) and scores every held-out demo i:

* with ``context_dims`` (how the model is used — e.g. the 9 object dims): the held-out
  demo's context dims are observed at phase 0 with the model's own noise ``Sigma_y``, each
  component is conditioned by the same Gaussian update as :meth:`ProMP.condition`, and the
  score is the log density of the demo's other dims under the conditioned mixture's per-step
  marginals at 20 phases ``z_t`` (its fitted trajectory ``y_itd``, standardized units):

      score_i = sum_{t,d} log sum_k pi'_ik N(y_itd | m_iktd, v_iktd)

  with ``pi'_ik ∝ pi_k N(y_i,ctx | H mu_k, H Sigma_k H^T + R)`` (the evidence) for a
  weights mixture and ``pi'_ik = p(k | y_i,ctx)`` (the gate, fitted on the training folds)
  for a family mixture — each candidate scored the way it conditions;
* without: the log density ``log p(w_i)`` of its weights under the mixture.

The candidate with the highest total ``sum_i score_i`` wins. BIC (span coordinates,
``r + r(r+1)/2`` parameters per component) is recorded for comparison only: with ~36 demos
and r ~ 35 it charges ~1200 nats per component and always chose M = 1 in our measurements,
also where held-out prediction clearly preferred more.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from kinesym.promp import condition as _cond
from kinesym.promp import mixture_em as _em
from kinesym.promp.basis import RBFBasis
from kinesym.promp.fit import prior_target
from kinesym.promp.mixture_cluster import family_responsibilities, trajectory_features
from kinesym.promp.mixture_em import log_sum_exp
from kinesym.promp.mixture_gate import ContextGate, fit_gate
from kinesym.promp.validate import check_dims

MIN_DEMOS_PER_COMPONENT = 4  #: "auto" tries M <= N / this
CV_FOLDS = 5
_N_SCORE_PHASES = 20
PARTITIONS = ("weights", "trajectories")  #: how candidates with M >= 2 find their components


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
    partitions: Sequence[str] = PARTITIONS,
    cluster_rng: np.random.Generator | None = None,
    scale: np.ndarray | None = None,
) -> tuple[int, _em.MixtureFit, ContextGate | None, _em.Subspace, dict[str, Any]]:
    """Best (M, partition), its fit and gate on all demos, their subspace, and a JSON-ready record.

    Parameters
    ----------
    weights : ndarray, shape (N, D, K)
        Standardized per-demo weights.
    names : sequence of str, length D
    basis : RBFBasis
    noise_var : ndarray, shape (D,)
        ``Sigma_y`` in standardized units.
    context_dims : int, str, sequence or None
    partitions : sequence of {"weights", "trajectories"}
        How the M >= 2 candidates find their components (module docstring).
    cluster_rng : numpy Generator, optional
        Seeds of the trajectory clustering (its own stream, so the EM's draws from ``rng``
        and thus its fits do not depend on whether trajectories are tried too).
    scale : ndarray, shape (D,), optional
        The per-dim scale of the standardization (model units per standardized unit), for
        the context gate (:func:`.mixture_gate.fit_gate`); default ones.
    """
    n, d, k = weights.shape
    counts = list(range(1, max(1, min(max_components, n // MIN_DEMOS_PER_COMPONENT)) + 1))
    candidates = [(1, "weights")] + [(m, how) for how in partitions for m in counts[1:]]
    flat = weights.reshape(n, d * k)
    ctx = None if context_dims is None else check_dims(context_dims, names)
    family_dims = np.arange(d) if ctx is None else np.setdiff1d(np.arange(d), ctx)
    features = trajectory_features(weights, basis, family_dims)
    context = None if ctx is None else weights[:, ctx, :] @ basis(0.0)[0]  # (N, c): the context at phase 0
    cluster_rng = np.random.default_rng(0) if cluster_rng is None else cluster_rng
    scale = np.ones(d) if scale is None else np.asarray(scale, dtype=float)
    folds = np.array_split(rng.permutation(n), min(CV_FOLDS, n))
    heldout = dict.fromkeys(candidates, 0.0)

    def fits(rows: np.ndarray, sub: _em.Subspace) -> dict[tuple[int, str], tuple[_em.MixtureFit, ContextGate | None]]:
        c = sub.coordinates(flat[rows])
        out: dict[tuple[int, str], tuple[_em.MixtureFit, ContextGate | None]] = {}
        for m, how in candidates:  # the weights' EM first, in the order of its rng draws
            if how == "weights":
                out[m, how] = (_em.fit_mixture(c, sub, m, prior_strength, pooling=pooling, rng=rng,
                                               n_init=n_init, max_iter=max_iter), None)
        for m, how in candidates:
            if how == "trajectories":
                resp = family_responsibilities(features[rows], m, cluster_rng, n_init=n_init)
                gate = None if ctx is None else fit_gate(ctx, context[rows], resp, scale[ctx])
                out[m, how] = (_em.from_responsibilities(c, resp, sub, prior_strength, pooling), gate)
        return out

    for test in folds:
        train = np.setdiff1d(np.arange(n), test)
        sub = _em.make_subspace(flat[train], prior_target(weights[train]), k)
        for key, (fit, gate) in fits(train, sub).items():
            if ctx is None:
                heldout[key] += float(_em.mixture_log_density(fit, sub, flat[test]).sum())
            else:
                heldout[key] += predictive_log_likelihood(fit, sub, weights[test], ctx, basis, noise_var, gate)
    sub = _em.make_subspace(flat, prior_target(weights), k)
    full = fits(np.arange(n), sub)
    bic = {m: _em.bic(full[m, "weights"][0], n) for m in counts if (m, "weights") in full}
    best = max(candidates, key=lambda key: heldout[key])
    per_m = {str(m): max(v for (mm, _), v in heldout.items() if mm == m) / n for m in counts}
    return best[0], *full[best], sub, {
        "method": "heldout_loglik" if ctx is None else "heldout_predictive_loglik",
        "context_dims": None if ctx is None else ctx.tolist(),
        "folds": len(folds),
        "heldout_loglik_per_demo": per_m,
        "heldout_loglik_per_demo_by_partition": {
            how: {str(m): v / n for (m, h), v in heldout.items() if h == how or m == 1} for how in partitions},
        "bic": {str(m): v for m, v in bic.items()},
        "bic_choice": min(bic, key=lambda m: bic[m]) if bic else 1,
        "chosen": best[0],
        "partition": best[1],
    }


def predictive_log_likelihood(
    fit: _em.MixtureFit,
    sub: _em.Subspace,
    weights: np.ndarray,
    ctx: np.ndarray,
    basis: RBFBasis,
    noise_var: np.ndarray,
    gate: ContextGate | None = None,
) -> float:
    """Sum over held-out demos (weights (n, D, K)) of the conditioned per-step log density.

    The gating is the evidence of the context (module docstring) or, given, the ``gate``'s
    ``p(k | context)`` (:mod:`.mixture_gate`, on standardized context values).
    """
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
        if gate is None:
            log_post = np.array(log_gate) - log_sum_exp(log_gate)
        else:
            log_post = gate.log_probs(phi0[0] @ weights[i, ctx].T)
        total += float(log_sum_exp(log_post[:, None, None] + np.array(terms), axis=0).sum())
    return total
