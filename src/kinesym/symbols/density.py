"""Effect distributions: Gaussian kernel density estimates with a level-set membership test.

Konidaris et al. (2018, §4.2) represent each effect set (and each symbol, its projection
onto a factor) by a kernel density estimate. This is scikit-learn's
``KernelDensity(kernel="gaussian")`` evaluated in closed form with numpy (a test checks
the two agree), so a fitted density is just arrays and saves without pickle:

    log p(x) = logsumexp_i( -|z - z_i|^2 / (2 h^2) ) - log m - d/2 log(2 pi h^2) - sum_j log sigma_j

with ``z = (x - c) / sigma`` per-variable standardized, ``m`` samples and bandwidth ``h``
chosen by leave-one-out likelihood cross-validation over a small grid.
The *level set* used for membership is ``log p(x) >= threshold``, with ``threshold`` the
``LEVEL_QUANTILE`` quantile of the training samples' leave-one-out log densities minus
``LEVEL_MARGIN`` nats.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import logsumexp

#: Bandwidth grid in standardized units (leave-one-out CV picks one).
BANDWIDTHS = (0.4, 0.6, 0.9, 1.3)
MAX_SAMPLES = 150
LEVEL_QUANTILE = 0.02
LEVEL_MARGIN = 3.0
#: A sample this many robust spreads from an effect's median is a stray (:func:`_without_strays`) ...
STRAY_MADS = 6.0
#: ... unless strays are more than this share of the samples (then the set is wide, not strayed).
STRAY_SHARE = 0.1


@dataclass(eq=False)
class Density:
    """A fitted Gaussian KDE over ``d`` variables.

    Attributes
    ----------
    samples : ndarray, shape (m, d)
        Kernel centres in standardized units.
    center, scale : ndarray, shape (d,)
        Standardization ``z = (x - center) / scale``.
    bandwidth : float
        Kernel width in standardized units.
    threshold : float
        Log density (raw units) bounding the level set used for membership.
    entropy : float
        Differential entropy estimate ``-mean(leave-one-out log p)`` in raw units (nats);
        small for a narrow set.
    """

    samples: np.ndarray
    center: np.ndarray
    scale: np.ndarray
    bandwidth: float
    threshold: float
    entropy: float = 0.0

    @property
    def dim(self) -> int:
        """Number of variables."""
        return int(self.samples.shape[1])

    def logpdf(self, X: np.ndarray) -> np.ndarray:
        """Log density at each row of ``X``, shape (n, d) -> (n,), in raw units."""
        Z = (np.atleast_2d(np.asarray(X, float)) - self.center) / self.scale
        return _log_kde(Z, self.samples, self.bandwidth) - float(np.log(self.scale).sum())

    def contains(self, X: np.ndarray) -> np.ndarray:
        """Level-set membership of each row of ``X``: bool array (n,)."""
        return self.logpdf(X) >= self.threshold

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Draw ``n`` points from the density, shape (n, d), raw units."""
        idx = rng.integers(0, self.samples.shape[0], size=n)
        Z = self.samples[idx] + rng.normal(0.0, self.bandwidth, size=(n, self.dim))
        return Z * self.scale + self.center

    def raw_samples(self) -> np.ndarray:
        """The kernel centres in raw units, shape (m, d)."""
        return self.samples * self.scale + self.center


def _log_kde(Z: np.ndarray, centres: np.ndarray, h: float) -> np.ndarray:
    d2 = _sq_dists(Z, centres)
    m, d = centres.shape
    return logsumexp(-d2 / (2.0 * h * h), axis=1) - math.log(m) - 0.5 * d * math.log(2.0 * math.pi * h * h)


def _sq_dists(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    d2 = (A * A).sum(1)[:, None] + (B * B).sum(1)[None, :] - 2.0 * A @ B.T
    return np.maximum(d2, 0.0)


def _loo_log_density(d2: np.ndarray, h: float, d: int) -> np.ndarray:
    """Leave-one-out log density of each centre given the pairwise squared distances."""
    m = d2.shape[0]
    K = -d2 / (2.0 * h * h)
    np.fill_diagonal(K, -np.inf)
    return logsumexp(K, axis=1) - math.log(m - 1) - 0.5 * d * math.log(2.0 * math.pi * h * h)


def robust_spread(X: np.ndarray) -> np.ndarray:
    """Per-column robust standard deviation of ``X`` (n, d): 1.4826 times the median absolute
    deviation (equals the standard deviation for Gaussian data; one outlier does not widen it)."""
    return 1.4826 * np.median(np.abs(X - np.median(X, axis=0)), axis=0)


def _without_strays(X: np.ndarray, scale_floor: np.ndarray) -> np.ndarray:
    """``X`` without its strays: rows farther than :data:`STRAY_MADS` robust spreads
    (:func:`robust_spread`, floored) from the median on some variable, when they are at most :data:`STRAY_SHARE` of the rows.

    An effect set with a stray (an object that fell off the table, one seen lying) would take its
    standardization from the stray's spread and its level set down to the stray's density: the set
    of "the object stands in reach" then swallows the far spots it was fetched from (our addition).
    """
    if X.shape[0] < 8:
        return X
    spread = np.maximum(robust_spread(X), scale_floor)
    stray = (np.abs(X - np.median(X, axis=0)) > STRAY_MADS * spread).any(axis=1)
    if not stray.any() or stray.mean() > STRAY_SHARE:
        return X
    return X[~stray]


def fit_density(
    X: np.ndarray, scale_floor: np.ndarray, rng: np.random.Generator, *, max_samples: int = MAX_SAMPLES
) -> Density:
    """Fit a KDE to the rows of ``X``.

    Parameters
    ----------
    X : ndarray, shape (n, d)
        Samples in raw units (n >= 1).
    scale_floor : ndarray, shape (d,)
        Smallest per-variable standardization scale (keeps constant variables finite).
    rng : Generator
        Used to subsample to at most ``max_samples`` kernel centres.
    """
    X = np.asarray(X, float)
    if X.shape[0] > max_samples:
        X = X[np.sort(rng.choice(X.shape[0], size=max_samples, replace=False))]
    X = _without_strays(X, np.asarray(scale_floor, float))
    center = X.mean(axis=0)
    scale = np.maximum(X.std(axis=0), np.asarray(scale_floor, float))
    Z = (X - center) / scale
    m, d = Z.shape
    log_scale = float(np.log(scale).sum())
    if m < 3:
        h = BANDWIDTHS[len(BANDWIDTHS) // 2]
        own = _log_kde(Z, Z, h) - log_scale
        return Density(Z, center, scale, h, float(own.min()) - LEVEL_MARGIN, -float(own.mean()))
    d2 = _sq_dists(Z, Z)
    scores = [float(_loo_log_density(d2, h, d).mean()) for h in BANDWIDTHS]
    h = BANDWIDTHS[int(np.argmax(scores))]
    loo = _loo_log_density(d2, h, d) - log_scale
    threshold = float(np.quantile(loo, LEVEL_QUANTILE)) - LEVEL_MARGIN
    return Density(Z, center, scale, h, threshold, -float(loo.mean()))


def overlaps(a: Density, b: Density, fraction: float = 0.9, other: float = 0.3) -> bool:
    """Whether two densities describe the same set.

    True when one holds at least ``fraction`` of the other's centres in its level set and
    the other at least ``other`` of the first's: equal sets, or a narrow set inside a
    slightly wider one (a position reached exactly by falling and within a few pixels by
    walking).
    """
    in_b = float(b.contains(a.raw_samples()).mean())
    in_a = float(a.contains(b.raw_samples()).mean())
    return max(in_a, in_b) >= fraction and min(in_a, in_b) >= other
