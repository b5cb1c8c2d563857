"""The speed of a movement in progress as a random variable: a prior from the demonstrations, integrated out.

:func:`~kinesym.promp.estimate_phase` maximizes the likelihood over speed factors with a flat
prior (Maeda et al., IJRR 2017, eq. 16). To compare *models* by their evidence, a hypothesis
that only fits by an unusual speed should pay for it: here the speed factor has a log-normal
prior learned from the model's demonstration durations, and the evidence integrates the
likelihood over it (a quadrature over the candidates the phase search evaluated, each weighted by
its spacing).
"""

from __future__ import annotations

import numpy as np

from kinesym.promp import PhaseEstimate, ProMP

#: Floor of the log speed factor's prior std (0.6–1.6x uniform has a log std of 0.28).
MIN_LOG_SPEED_STD = 0.15


def speed_prior(model: ProMP) -> tuple[float, float]:
    """Log-normal prior of the speed factor from a model's demonstration durations: (mean, std) of log speed.

    The speed factor of demonstration i is ``duration_mean_ / duration_i``; its log's std is
    floored at :data:`MIN_LOG_SPEED_STD` (few demonstrations underestimate the spread).
    """
    log_speed = np.log(model.duration_mean_) - np.log(model.durations_)
    std = float(np.std(log_speed, ddof=1)) if log_speed.shape[0] > 1 else 0.0
    return float(np.mean(log_speed)), max(std, MIN_LOG_SPEED_STD)


def speed_marginal(est: PhaseEstimate, mean: float, std: float) -> tuple[float, float]:
    """Log evidence with the speed integrated out, and the posterior-mode speed.

    ``log ∫ N(y | alpha) p(alpha) d alpha`` summed over the candidates (weights: their spacing) the phase
    search evaluated (``p`` log-normal, :func:`speed_prior`); the candidates cover the searched range.
    """
    s, ll = est.candidate_speeds, est.candidate_log_likelihoods
    log_prior = -0.5 * ((np.log(s) - mean) / std) ** 2 - np.log(s * std * np.sqrt(2.0 * np.pi))
    joint = ll + log_prior
    top = float(joint.max())
    widths = np.gradient(s) if s.shape[0] > 1 else np.ones(1)
    evidence = top + float(np.log(np.sum(np.exp(joint - top) * widths)))
    return evidence, float(s[int(np.argmax(joint))])


def phase_at(model: ProMP, speed: float, elapsed_s: float) -> float:
    """Phase in [0, 1] of ``model`` ``elapsed_s`` seconds after the start at ``speed``."""
    return float(np.clip(elapsed_s * speed / model.duration_mean_, 0.0, 1.0))


__all__ = ["MIN_LOG_SPEED_STD", "phase_at", "speed_marginal", "speed_prior"]
