"""Precondition factors from abstract-state counts.

The issue asks for "feature selection giving each partition's precondition mask". We
select *factors* greedily (forward) by how well the abstract states over the chosen
factors predict that the probabilistic option runs and ends in its group. Every visited
state (every sample's start state) is grounded with the symbols; for a factor set F and
an abstract state c over F,

    q(c) = P(option available | c) * P(outcome in the group | executed in c)
         = (n_avail(c) + 1/2) / (n_visit(c) + 1) * n_group(c) / (n_exec(c) + 1)

(a slightly pessimistic estimate so that abstract states seen a few times cannot look
certain). The score of F is the mean of ``q`` over the group's own executions; the best
factor is added while it multiplies the score by at least ``GAIN_RATIO`` or divides the
shortfall ``1 - score`` by ``GAIN_RATIO**2`` (and adds at least ``MIN_GAIN``): a
conjunction such as "hand and eye on the button, light on, music
off" raises ``q`` step by step from near zero, each step by a large factor; "not carrying
the key" turns 0.94 into 1. Unlike accuracy-based
wrappers around the classifier, this keeps factors that matter for a small but vital
share of the states (e.g. "the light is on" for the Playroom's green button).
The SVM initiation classifier is then fit on the selected factors' variables
(:mod:`kinesym.symbols.learn`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MIN_GAIN = 0.002
GAIN_RATIO = 1.25
MAX_FACTORS = 6
TARGET = 0.99


@dataclass(frozen=True)
class AbstractCounts:
    """Counts per abstract state (rows of ``combos``) over the factors ``factors``."""

    factors: tuple[int, ...]
    combos: np.ndarray  # (k, len(factors)) symbol indices (-1: none)
    visits: np.ndarray  # (k,)
    available: np.ndarray
    executed: np.ndarray
    in_group: np.ndarray
    key: np.ndarray  # (N,) abstract state index of each visited state

    def availability(self) -> np.ndarray:
        """Raw P(option available | abstract state), shape (k,)."""
        return self.available / np.maximum(self.visits, 1)

    def score(self) -> float:
        """Mean pessimistic ``q`` over the group's executions."""
        q = (self.available + 0.5) / (self.visits + 1.0) * self.in_group / (self.executed + 1.0)
        total = self.in_group.sum()
        return float((q * self.in_group).sum() / total) if total else 0.0


def count(labels: np.ndarray, factors: tuple[int, ...], available: np.ndarray,
          executed: np.ndarray, in_group: np.ndarray) -> AbstractCounts:
    """Counts of visits, availability, executions and group outcomes per abstract state.

    Parameters
    ----------
    labels : ndarray, shape (N, n_factors)
        Symbol index per factor of every visited state (-1: none).
    factors : tuple of int
    available, executed, in_group : ndarray of bool, shape (N,)
        Option available at the state; executed there; and ended in the group.
    """
    n = labels.shape[0]
    code = np.zeros(n, dtype=np.int64)
    for f in factors:  # mixed-radix code of the abstract state over ``factors``
        code = code * (int(labels[:, f].max()) + 2) + (labels[:, f] + 1)
    uniq, first, key = np.unique(code, return_index=True, return_inverse=True)
    key = key.ravel()
    combos = labels[np.ix_(first, list(factors))] if factors else np.zeros((uniq.size, 0), dtype=int)
    k = uniq.size

    def tally(mask: np.ndarray | None) -> np.ndarray:
        return np.bincount(key if mask is None else key[mask], minlength=k).astype(float)

    return AbstractCounts(tuple(factors), combos, tally(None), tally(available),
                          tally(executed), tally(in_group), key)


def select_factors(labels: np.ndarray, available: np.ndarray, executed: np.ndarray,
                   in_group: np.ndarray) -> AbstractCounts:
    """Greedy forward selection of precondition factors (module docstring)."""
    chosen: tuple[int, ...] = ()
    best = count(labels, chosen, available, executed, in_group)
    best_score = best.score()
    candidates = [f for f in range(labels.shape[1]) if labels[:, f].min() != labels[:, f].max()]
    while len(chosen) < MAX_FACTORS and best_score < TARGET:
        trials = [(count(labels, tuple(sorted(chosen + (f,))), available, executed, in_group), f)
                  for f in candidates if f not in chosen]
        if not trials:
            break
        scores = [c.score() for c, _ in trials]
        j = int(np.argmax(scores))
        gained = scores[j] >= GAIN_RATIO * best_score or 1.0 - scores[j] <= (1.0 - best_score) / GAIN_RATIO ** 2
        if scores[j] < best_score + MIN_GAIN or not gained:
            break
        best, best_score = trials[j][0], scores[j]
        chosen = best.factors
    return best
