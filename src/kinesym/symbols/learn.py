"""Initiation classifiers of probabilistic options, with factor-level feature selection.

Konidaris et al. (2018, §4.2): each partitioned option's initiation set is learned as a
probabilistic classifier — an RBF support vector machine with Platt-scaled probabilities —
from positive start states (executions in the partition's group) against negatives:
executions of the same option that ended in another group or changed nothing, and visited
states where the option was unavailable (hard negatives: those nearest the positives).
Feature selection: a filter keeps the variables that alone separate the classes
(:func:`relevant_variables`), minus any the caller excludes (variables fixed by the
episode). :func:`learn_model` passes the precondition factors chosen from abstract-state
counts (:mod:`kinesym.symbols.precondition`) with ``select=False``; with ``select=True``
a wrapper also runs: one backward pass drops each factor whose removal keeps the 3-fold
CV balanced accuracy within ``SELECTION_TOLERANCE`` of the all-factor score. ``C`` is
chosen by a 3-fold CV over ``C_GRID`` on at most 2 x ``SELECTION_POINTS`` samples.

The fitted model is exported to arrays and evaluated with numpy:
``f(x) = sum_i alpha_i exp(-gamma |z - sv_i|^2) + b`` on standardized ``z`` and
``p(x) = 1 / (1 + exp(A f(x) + B))`` — Platt (1999) scaling fit on out-of-fold decision
values (:func:`platt_fit`), the decision function checked equal to scikit-learn's in the
tests — so models save without pickle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.model_selection import StratifiedKFold, cross_val_score
from sklearn.neighbors import NearestNeighbors
from sklearn.svm import SVC
from sklearn.tree import DecisionTreeClassifier

from kinesym.symbols.partition import context_variables

MAX_POSITIVES = 300
HARD_NEIGHBOURS = 5
RELEVANCE_ACCURACY = 0.7
MAX_NEGATIVES = 600
SELECTION_POINTS = 200
SELECTION_TOLERANCE = 0.01
C_GRID = (1.0, 10.0, 100.0)
GAMMA_FACTORS = (1.0,)


@dataclass(eq=False)
class InitiationClassifier:
    """A fitted initiation classifier over the variables ``features``.

    Attributes
    ----------
    features : tuple of int
        State variables it reads (the union of its selected factors); empty means the
        option is available wherever it was tried (probability 1).
    factors : tuple of int
        Indices of the selected factors.
    mean, scale : ndarray, shape (k,)
    support_vectors : ndarray, shape (m, k)
        Standardized support vectors.
    dual_coef : ndarray, shape (m,)
    intercept, gamma, platt_a, platt_b : float
    cv_score : float
        Balanced accuracy of the selected feature set (3-fold CV; nan if not run).
    """

    features: tuple[int, ...]
    factors: tuple[int, ...]
    mean: np.ndarray
    scale: np.ndarray
    support_vectors: np.ndarray
    dual_coef: np.ndarray
    intercept: float
    gamma: float
    platt_a: float
    platt_b: float
    cv_score: float = float("nan")

    @classmethod
    def constant(cls, factors: tuple[int, ...] = ()) -> InitiationClassifier:
        """The classifier of an option that was never refused: probability 1 everywhere."""
        z = np.zeros(0)
        return cls((), factors, z, z, np.zeros((0, 0)), z, 1.0, 1.0, -1e3, 0.0)

    def decision(self, X: np.ndarray) -> np.ndarray:
        """SVM decision value of each row of the full-state array ``X`` (n, n_state) -> (n,)."""
        X = np.atleast_2d(np.asarray(X, float))
        if not self.features:
            return np.full(X.shape[0], self.intercept)
        return self.decision_features(X[:, list(self.features)])

    def decision_features(self, F: np.ndarray) -> np.ndarray:
        """Decision values from the selected variables only, ``F`` shape (n, k)."""
        Z = (np.atleast_2d(F) - self.mean) / self.scale
        d2 = (Z * Z).sum(1)[:, None] + (self.support_vectors ** 2).sum(1)[None, :] - 2 * Z @ self.support_vectors.T
        return np.exp(-self.gamma * np.maximum(d2, 0.0)) @ self.dual_coef + self.intercept

    def probability(self, X: np.ndarray) -> np.ndarray:
        """Platt probability that each row of ``X`` (n, n_state) is in the initiation set."""
        return _platt(self.decision(X), self.platt_a, self.platt_b) if self.features else \
            np.ones(np.atleast_2d(X).shape[0])

    def probability_features(self, F: np.ndarray) -> np.ndarray:
        """Platt probability from the selected variables only, ``F`` shape (n, k)."""
        if not self.features:
            return np.ones(np.atleast_2d(F).shape[0])
        return _platt(self.decision_features(F), self.platt_a, self.platt_b)


def _platt(f: np.ndarray, a: float, b: float) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(np.clip(a * f + b, -500, 500)))


def training_set(
    states: np.ndarray, positives: np.ndarray, executed_negatives: np.ndarray,
    unavailable: np.ndarray, rng: np.random.Generator, scale: np.ndarray,
    episodes: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Rows of ``states`` and 0/1 labels for one initiation classifier.

    Parameters
    ----------
    states : ndarray, shape (N, n)
        Start states of all samples.
    positives, executed_negatives, unavailable : ndarray of int
        Sample indices: the group's executions; other executions of the option; states
        where the option was unavailable.
    scale : ndarray, shape (n,)
        Per-variable scale for the nearest-neighbour choice of hard negatives.
    episodes : ndarray, shape (N,), optional
        Episode of each sample; variables fixed by the episode at the positives
        (:func:`context_variables`) are ignored when looking for hard negatives.

    Notes
    -----
    Positives are capped at ``MAX_POSITIVES``; negatives at ``MAX_NEGATIVES``: executed
    ones first, then the unavailable states nearest to the positives (hard negatives,
    ``HARD_NEIGHBOURS`` per positive, up to 3/4 of the room), then random ones.
    """
    pos = _cap(positives, MAX_POSITIVES, rng)
    neg_exec = _cap(executed_negatives, MAX_NEGATIVES // 2, rng)
    room = MAX_NEGATIVES - neg_exec.size
    neg_un = np.zeros(0, dtype=int)
    if unavailable.size and room > 0:
        pool = _cap(unavailable, 5000, rng)
        k = min(HARD_NEIGHBOURS, pool.size)
        keep = ~context_variables(states[pos], episodes[pos]) if episodes is not None else slice(None)
        P = states[:, keep] / scale[keep]
        _, near = NearestNeighbors(n_neighbors=k).fit(P[pool]).kneighbors(P[pos])
        hard = np.unique(pool[near.ravel()])
        hard = _cap(hard, (3 * room) // 4, rng)
        rest = np.setdiff1d(pool, hard)
        neg_un = np.concatenate([hard, _cap(rest, room - hard.size, rng)])
    neg = np.concatenate([neg_exec, neg_un]).astype(int)
    X = np.vstack([states[pos], states[neg]])
    y = np.r_[np.ones(pos.size, int), np.zeros(neg.size, int)]
    return X, y


def _cap(idx: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    idx = np.asarray(idx, dtype=int)
    return idx if idx.size <= n else np.sort(rng.choice(idx, size=n, replace=False))


def _balanced_weights(y: np.ndarray) -> np.ndarray:
    n_pos = max(int(y.sum()), 1)
    n_neg = max(int((1 - y).sum()), 1)
    return np.where(y == 1, 0.5 * len(y) / n_pos, 0.5 * len(y) / n_neg)


def _cv_score(Z: np.ndarray, y: np.ndarray, C: float, gamma: float, seed: int) -> float:
    folds = int(min(3, y.sum(), (1 - y).sum()))
    if folds < 2:
        return float("nan")
    svc = SVC(C=C, gamma=gamma, class_weight="balanced")
    cv = StratifiedKFold(folds, shuffle=True, random_state=seed)
    return float(cross_val_score(svc, Z, y, cv=cv, scoring="balanced_accuracy").mean())


def fit_initiation(
    X: np.ndarray, y: np.ndarray, factors: list[tuple[int, ...]], mean: np.ndarray,
    scale: np.ndarray, seed: int = 0, *, select: bool = True, exclude: np.ndarray | None = None,
) -> InitiationClassifier:
    """Select factors and fit the Platt-calibrated RBF SVM (module docstring).

    Parameters
    ----------
    X : ndarray, shape (n, n_state)
        Training states; ``y`` (n,) their 0/1 labels.
    factors : list of tuple of int
        The candidate factors (state indices each).
    mean, scale : ndarray, shape (n_state,)
        Standardization of the state variables.
    select : bool
        Run the backward factor selection (else keep every factor).
    exclude : ndarray of bool, shape (n_state,), optional
        Variables never to read (e.g. those fixed by the episode at the positives).
    """
    y = np.asarray(y, int)
    if y.min() == 1:
        return InitiationClassifier.constant()
    if y.sum() == 0:
        raise ValueError("an initiation classifier needs at least one positive")
    rng = np.random.default_rng(seed)
    Zall = (X - mean) / scale
    sel = _selection_subset(y, rng)
    relevant = relevant_variables(Zall[sel], y[sel], seed)
    allowed = np.ones(X.shape[1], dtype=bool) if exclude is None else ~np.asarray(exclude, bool)
    for vs in factors:  # a factor without a relevant variable is read whole
        if not relevant[list(vs)].any():
            relevant[list(vs)] = True
    relevant &= allowed
    chosen = [f for f, vs in enumerate(factors) if relevant[list(vs)].any()]
    if not chosen:
        return InitiationClassifier.constant()

    def cols(fs: list[int]) -> list[int]:
        return sorted(v for f in fs for v in factors[f] if relevant[v])

    def score(fs: list[int]) -> float:
        if not fs:
            return 0.5
        c = cols(fs)
        return _cv_score(Zall[np.ix_(sel, c)], y[sel], 10.0, 1.0 / len(c), seed)

    full = best = score(chosen) if select else float("nan")
    if select and np.isfinite(full):
        for f in list(chosen):
            trial = [g for g in chosen if g != f]
            s = score(trial)
            if np.isfinite(s) and s >= full - SELECTION_TOLERANCE:
                chosen, best = trial, s
        if not chosen:
            return InitiationClassifier.constant()
    c = cols(chosen)
    Z = Zall[:, c]
    C, gamma = 10.0, 1.0 / len(c)
    if min(y[sel].sum(), (1 - y[sel]).sum()) >= 3:
        grid = [(Ci, g / len(c)) for Ci in C_GRID for g in GAMMA_FACTORS]
        scores = [_cv_score(Z[sel], y[sel], Ci, gi, seed) for Ci, gi in grid]
        C, gamma = grid[int(np.nanargmax(scores))] if np.isfinite(scores).any() else (C, gamma)
    return _fit_calibrated(Z, y, C, gamma, tuple(c), tuple(chosen), mean[c], scale[c], seed, best)


def relevant_variables(Z: np.ndarray, y: np.ndarray, seed: int = 0) -> np.ndarray:
    """Bool (n_state,): variables that alone separate ``y`` (filter step of the selection).

    A variable is relevant when a depth-3, class-balanced decision tree on it alone
    (leaves >= 5 samples) reaches a training balanced accuracy of ``RELEVANCE_ACCURACY``.
    This drops the many variables an RBF kernel would drown in (e.g. the Playroom's
    offsets to objects an option does not involve) before the wrapper selection.
    """
    out = np.zeros(Z.shape[1], dtype=bool)
    w = _balanced_weights(y)
    for v in range(Z.shape[1]):
        if np.ptp(Z[:, v]) == 0:
            continue
        tree = DecisionTreeClassifier(max_depth=3, min_samples_leaf=5, random_state=seed)
        pred = tree.fit(Z[:, v:v + 1], y, sample_weight=w).predict(Z[:, v:v + 1])
        tpr = (pred[y == 1] == 1).mean()
        tnr = (pred[y == 0] == 0).mean()
        out[v] = 0.5 * (tpr + tnr) >= RELEVANCE_ACCURACY
    return out


def _selection_subset(y: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    pos, neg = np.flatnonzero(y == 1), np.flatnonzero(y == 0)
    return np.sort(np.concatenate([_cap(pos, SELECTION_POINTS, rng), _cap(neg, SELECTION_POINTS, rng)]))


def _fit_calibrated(
    Z: np.ndarray, y: np.ndarray, C: float, gamma: float, features: tuple[int, ...],
    factors: tuple[int, ...], mean: np.ndarray, scale: np.ndarray, seed: int, cv_score: float,
) -> InitiationClassifier:
    weights = _balanced_weights(y)
    folds = int(min(3, y.sum(), (1 - y).sum()))
    if folds >= 2:  # Platt scaling on out-of-fold decision values, then the SVM on all data
        f_oof = np.empty(len(y))
        for train, test in StratifiedKFold(folds, shuffle=True, random_state=seed).split(Z, y):
            svc = SVC(C=C, gamma=gamma).fit(Z[train], y[train], sample_weight=weights[train])
            f_oof[test] = svc.decision_function(Z[test])
        a, b = platt_fit(f_oof, y, weights)
    else:  # too few of one class for calibration: a steep fixed sigmoid on the SVM margin
        a, b = -4.0, 0.0
    svc = SVC(C=C, gamma=gamma).fit(Z, y, sample_weight=weights)
    return InitiationClassifier(
        features, factors, np.asarray(mean, float), np.asarray(scale, float),
        np.asarray(svc.support_vectors_, float), np.asarray(svc.dual_coef_[0], float),
        float(svc.intercept_[0]), float(gamma), a, b, cv_score,
    )


def platt_fit(f: np.ndarray, y: np.ndarray, w: np.ndarray | None = None, iters: int = 100) -> tuple[float, float]:
    """Platt's sigmoid ``p = 1 / (1 + exp(A f + B))`` fit to decision values ``f`` (n,).

    Weighted maximum likelihood with Platt's (1999) smoothed targets
    ``(N+ + 1) / (N+ + 2)`` and ``1 / (N- + 2)``, by Newton's method with backtracking
    (Lin, Lin & Weng 2007). Returns ``(A, B)``.
    """
    w = np.ones_like(f) if w is None else np.asarray(w, float)
    n_pos, n_neg = float(w[y == 1].sum()), float(w[y == 0].sum())
    target = np.where(y == 1, (n_pos + 1.0) / (n_pos + 2.0), 1.0 / (n_neg + 2.0))
    A, B = 0.0, float(np.log((n_neg + 1.0) / (n_pos + 1.0)))

    def loss(a: float, b: float) -> float:
        z = a * f + b
        return float((w * (np.logaddexp(0.0, z) - (1.0 - target) * z)).sum())

    current = loss(A, B)
    for _ in range(iters):
        p = 1.0 / (1.0 + np.exp(np.clip(A * f + B, -500, 500)))
        d1 = w * (target - p)  # d loss / d z
        d2 = w * p * (1.0 - p)
        gA, gB = float((f * d1).sum()), float(d1.sum())
        hAA, hAB, hBB = float((f * f * d2).sum()) + 1e-12, float((f * d2).sum()), float(d2.sum()) + 1e-12
        det = hAA * hBB - hAB * hAB
        dA, dB = -(hBB * gA - hAB * gB) / det, -(-hAB * gA + hAA * gB) / det
        step = 1.0
        while step > 1e-8:
            new = loss(A + step * dA, B + step * dB)
            if new < current:
                break
            step *= 0.5
        if step <= 1e-8 or abs(step * dA) + abs(step * dB) < 1e-9:
            break
        A, B, current = A + step * dA, B + step * dB, new
    return float(A), float(B)
