"""Partitioned options: masks, effect clustering and merging into probabilistic options.

Konidaris, Kaelbling & Lozano-Pérez (2018, §3.3 and §4.1): an option is *partitioned* so
that, within a partition, it always changes the same variables (its *mask*) and its
effect on them does not depend on where it started. Steps:

1. mask of each sample: the variables with ``|s' - s| > MASK_TOL``; samples with an empty
   mask changed nothing and are kept as *null executions* (negatives of the option);
2. group an option's samples by mask; cluster each group's effects ``s'[mask]`` with
   DBSCAN, then each effect cluster's start values ``s[mask]`` (the same effect reached
   from separate regions becomes separate partitions; start outliers join the nearest
   region, :func:`join_nearest`);
3. partitions of one option whose start-state distributions overlap (much of one's
   start states lie where a shallow decision tree cannot tell them from the other's) are
   one *probabilistic* option: they are the outcomes of one operator, weighted by counts.

Degenerate groups (fewer than ``min_samples`` samples) and effect outliers are skipped with a
logged reason, unless they are a reproducible novel effect (:func:`_keep_rare_effects`).
Distances are measured in per-variable standard deviations of the whole data set.

Episode context (our addition): a variable whose value after (or before) the option is
fixed by the episode rather than by the option — in the Playroom ``hand - red`` after
``move_hand_light`` is set by that episode's object layout — would shatter an effect into
one cluster per episode, so such variables are left out of the clustering (see
:func:`context_variables`). And, for groups spanning at least ``MIN_CONTEXT_EPISODES``
episodes, a cluster is a reproducible outcome only if it recurs in ``max(2, 10 %)`` of
them: when clusters confined to fewer hold most samples the group is one cluster; else
together they are one more cluster if they hold 10 % of the samples, or outliers.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
from sklearn.cluster import DBSCAN
from sklearn.neighbors import NearestNeighbors
from sklearn.tree import DecisionTreeClassifier

from kinesym.symbols.data import OptionDataset
from kinesym.symbols.density import robust_spread

log = logging.getLogger(__name__)
MASK_TOL = 1e-9
#: Smallest DBSCAN radius, in standard deviations of the variables.
EPS_FLOOR = 0.1
EPS_QUANTILE = 0.9
MAX_CLUSTER_POINTS = 2000
#: A tree leaf is "mixed" when neither set holds more than this weighted share of it.
OVERLAP_PURITY = 0.9
CONTEXT_RATIO = 0.25
#: Episodes (with two or more samples) needed before a variable can count as context.
MIN_CONTEXT_EPISODES = 8
#: A variable spread less than this (in standard deviations over all visited states,
#: :func:`variable_scale`) is set by the option, however it differs between episodes.
CONTEXT_MIN_SPREAD = 0.1
#: Fewest rare samples kept as a partition of a novel effect (:func:`_keep_rare_effects`).
RARE_MIN_SAMPLES = 2


@dataclass(eq=False)
class Partition:
    """One partitioned option.

    Attributes
    ----------
    index : int
        Position in the partition list.
    option : int
        Index of the option it partitions.
    mask : tuple of int
        State variables it changes.
    samples : ndarray of int
        Indices into the data set of its executions.
    group : int
        Probabilistic option (set of partitions with overlapping start states) it belongs to.
    """

    index: int
    option: int
    mask: tuple[int, ...]
    samples: np.ndarray
    group: int = -1


@dataclass(eq=False)
class PartitionResult:
    """Partitions of a data set plus what was left out and why."""

    partitions: list[Partition]
    null_samples: dict[int, np.ndarray]  # option -> samples that changed nothing
    skipped: list[str] = field(default_factory=list)
    scale: np.ndarray | None = None  # per-variable standardization used for distances

    @property
    def groups(self) -> dict[int, list[Partition]]:
        """Probabilistic options: group id -> its partitions."""
        out: dict[int, list[Partition]] = {}
        for p in self.partitions:
            out.setdefault(p.group, []).append(p)
        return out


def sample_masks(s: np.ndarray, s_next: np.ndarray, tol: float = MASK_TOL) -> np.ndarray:
    """Bool array (N, n): which variables each sample changed."""
    return np.abs(np.asarray(s_next, float) - np.asarray(s, float)) > tol


def variable_scale(data: OptionDataset) -> np.ndarray:
    """Per-variable standard deviation over all visited states, shape (n,), floored at 1e-6."""
    states = np.vstack([data.s, data.s_next])
    return np.maximum(states.std(axis=0), 1e-6)


def decides_context(episodes: np.ndarray) -> bool:
    """Whether samples from ``episodes`` (shape (n,)) can show context: ``MIN_CONTEXT_EPISODES``
    episodes with at least two samples each."""
    _, counts = np.unique(episodes, return_counts=True)
    return bool((counts >= 2).sum() >= MIN_CONTEXT_EPISODES)


def context_variables(X: np.ndarray, episodes: np.ndarray | None, min_spread: np.ndarray | float = 0.0) -> np.ndarray:
    """Bool (d,): columns of ``X`` whose values are fixed by the episode, not by the option.

    A column is context-determined when its pooled within-episode standard deviation is
    below ``CONTEXT_RATIO`` times its overall one (e.g. the Playroom's ``hand - red``
    after ``move_hand_light``: constant in an episode, set by the object layout), and its
    overall robust spread (:func:`~kinesym.symbols.density.robust_spread`, so that one outlier,
    an object that fell off the table, does not widen it) is at least ``min_spread`` (per column
    or one for all): a value the option sets more tightly than that (an object put into a fixed tray
    lands within a centimetre, a little differently per layout) is the option's effect, not
    the episode's.
    """
    d = X.shape[1]
    if episodes is None or not decides_context(episodes):
        return np.zeros(d, dtype=bool)
    _, inverse, counts = np.unique(episodes, return_inverse=True, return_counts=True)
    sums = np.zeros((counts.size, d))
    np.add.at(sums, inverse, X)
    means = sums / counts[:, None]
    within = np.sqrt(((X - means[inverse]) ** 2).sum(axis=0) / max(len(X) - counts.size, 1))
    total = X.std(axis=0)
    return (total > 1e-9) & (robust_spread(X) >= min_spread) & (within < CONTEXT_RATIO * total)


def cluster(
    X: np.ndarray, min_samples: int, rng: np.random.Generator, episodes: np.ndarray | None = None
) -> np.ndarray:
    """Cluster labels (0..c-1, or -1 for outliers) of the rows of ``X`` (standardized units).

    DBSCAN with radius the ``EPS_QUANTILE`` quantile of the ``min_samples``-th
    nearest-neighbour distance (at least ``EPS_FLOOR``); noise points join the nearest
    cluster when within two radii, else get -1; no cluster at all means one cluster. With
    ``episodes`` (shape (n,)), context-determined columns (:func:`context_variables`) are
    left out and the recurrence check of the module docstring applies.
    """
    if episodes is not None:
        X = X[:, ~context_variables(X, episodes, CONTEXT_MIN_SPREAD)]
    if X.shape[1] == 0:
        return np.zeros(X.shape[0], dtype=int)
    labels, _ = _dbscan(X, min_samples, rng)
    if episodes is None or labels.max() <= 0 or len(np.unique(episodes)) < MIN_CONTEXT_EPISODES:
        return labels
    need = max(2, int(np.ceil(0.1 * len(np.unique(episodes)))))
    recurring = [c for c in range(labels.max() + 1) if len(np.unique(episodes[labels == c])) >= need]
    in_recurring = np.isin(labels, recurring)
    if in_recurring.sum() < 0.5 * len(labels):
        return np.zeros(len(labels), dtype=int)
    relabel = np.full(labels.max() + 2, -1)
    relabel[recurring] = np.arange(len(recurring))
    out = relabel[labels]
    if (~in_recurring).sum() >= max(min_samples, 0.1 * len(labels)):
        out[~in_recurring] = len(recurring)  # the episode-specific remainder is one outcome
    return out


def join_nearest(X: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """``labels`` with every outlier (-1) given the label of its nearest labelled row of ``X``.

    Used for start states (our addition): they are clustered only to split an effect reached
    from separate regions; a start that lies apart from every region still reached that
    effect. Dropped, such samples vanish from the option's counts and their share of the
    outcome mass is read as failure (about 9 % of each Playroom move: starts spread
    uniformly leave that many DBSCAN outliers).
    """
    out = np.asarray(labels).copy()
    noise = out < 0
    if not noise.any() or noise.all():
        return out
    _, j = NearestNeighbors(n_neighbors=1).fit(X[~noise]).kneighbors(X[noise])
    out[noise] = out[~noise][j[:, 0]]
    return out


def _dbscan(X: np.ndarray, min_samples: int, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    n = X.shape[0]
    if n < max(2 * min_samples, 4):
        return np.zeros(n, dtype=int), EPS_FLOOR
    fit_idx = np.arange(n) if n <= MAX_CLUSTER_POINTS else np.sort(rng.choice(n, MAX_CLUSTER_POINTS, replace=False))
    Xf = X[fit_idx]
    k = min(min_samples, len(Xf) - 1)
    dist, _ = NearestNeighbors(n_neighbors=k + 1).fit(Xf).kneighbors(Xf)
    eps = max(EPS_FLOOR, float(np.quantile(dist[:, -1], EPS_QUANTILE)))
    labels_f = DBSCAN(eps=eps, min_samples=min_samples).fit_predict(Xf)
    if labels_f.max() < 0:
        return np.zeros(n, dtype=int), eps
    core = labels_f >= 0
    d, j = NearestNeighbors(n_neighbors=1).fit(Xf[core]).kneighbors(X)
    labels = labels_f[core][j[:, 0]]
    labels[d[:, 0] > 2 * eps] = -1
    labels[fit_idx[core]] = labels_f[core]
    return labels, eps


def partition_options(
    data: OptionDataset, *, min_samples: int = 5, seed: int = 0
) -> PartitionResult:
    """Partition every option of ``data`` (steps 1-2 of the module docstring).

    Parameters
    ----------
    data : OptionDataset
    min_samples : int
        Smallest partition kept (and DBSCAN's ``min_samples``).
    seed : int
        Seeds the subsampling for large clusters.
    """
    rng = np.random.default_rng(seed)
    scale = variable_scale(data)
    masks = sample_masks(data.s, data.s_next)
    partitions: list[Partition] = []
    null: dict[int, np.ndarray] = {}
    skipped: list[str] = []
    rare: list[tuple[int, tuple[int, ...], np.ndarray, str]] = []
    for o, name in enumerate(data.options):
        idx = np.flatnonzero(data.option == o)
        if idx.size == 0:
            skipped.append(f"option {name}: never executed")
            continue
        keys = [tuple(np.flatnonzero(m)) for m in masks[idx]]
        null[o] = idx[[len(k) == 0 for k in keys]]
        by_mask: dict[tuple[int, ...], list[int]] = {}
        for i, key in zip(idx, keys, strict=True):
            if key:
                by_mask.setdefault(key, []).append(int(i))
        for mask, members in sorted(by_mask.items()):
            members_arr = np.asarray(members)
            if members_arr.size < min_samples:
                rare.append((o, mask, members_arr, f"{members_arr.size} sample(s) < {min_samples}"))
                continue
            cols = list(mask)
            effect = cluster(data.s_next[np.ix_(members_arr, cols)] / scale[cols], min_samples, rng,
                             data.episode[members_arr])
            for c in range(effect.max() + 1):
                in_c = members_arr[effect == c]
                Zs = data.s[np.ix_(in_c, cols)] / scale[cols]
                start = join_nearest(Zs, cluster(Zs, min_samples, rng, data.episode[in_c]))
                for b in range(start.max() + 1):
                    part = in_c[start == b]
                    if part.size < min_samples:
                        skipped.append(f"option {name}, mask {list(mask)}: a cluster of {part.size} sample(s)")
                        continue
                    partitions.append(Partition(len(partitions), o, mask, part))
            n_noise = int((effect < 0).sum())
            if n_noise:
                rare.append((o, mask, members_arr[effect < 0], f"{n_noise} effect outlier(s)"))
    _keep_rare_effects(data, partitions, rare, skipped, scale)
    result = PartitionResult(partitions, null, skipped, scale)
    merge_overlapping(data, result, seed=seed)
    for reason in skipped:
        log.info("skipped %s", reason)
    return result


def _keep_rare_effects(data: OptionDataset, partitions: list[Partition],
                       rare: list[tuple[int, tuple[int, ...], np.ndarray, str]], skipped: list[str],
                       scale: np.ndarray) -> None:
    """Keep rare but reproducible *novel* effects as partitions (our addition).

    Groups below ``min_samples`` and DBSCAN's effect outliers are normally skipped. But the
    transitions that reach a goal are rare under random exploration — the Playroom's
    monkey cries, the Treasure Game's player climbs out with the gold, a handful of times
    in a few thousand samples — and without them no symbol describes the goal: it is
    grounded to necessary conditions, or its last step is missing, and plans fail. So the
    rare samples of each (option, mask) are kept as one partition when they have at least
    ``RARE_MIN_SAMPLES`` samples from two or more episodes, all within ``2 * EPS_FLOOR``
    (standardized) of their mean effect, and that effect is novel: no kept partition whose
    mask covers theirs ends within ``2 * EPS_FLOOR`` of it. Everything else is skipped.
    """
    kept = list(partitions)
    for o, mask, members, reason in rare:
        cols = list(mask)
        Z = data.s_next[np.ix_(members, cols)] / scale[cols]
        centre = Z.mean(axis=0)
        tight = members.size >= RARE_MIN_SAMPLES and np.linalg.norm(Z - centre, axis=1).max() <= 2 * EPS_FLOOR
        repeated = np.unique(data.episode[members]).size >= 2
        novel = tight and repeated and all(
            np.linalg.norm(data.s_next[np.ix_(q.samples, cols)] / scale[cols] - centre, axis=1).min() > 2 * EPS_FLOOR
            for q in kept if set(mask) <= set(q.mask))
        if not novel:
            skipped.append(f"option {data.options[o]}, mask {list(mask)}: {reason}")
            continue
        log.info("kept option %s, mask %s: %d rare sample(s) of a novel effect", data.options[o], cols, members.size)
        partitions.append(Partition(len(partitions), o, mask, members))


def _boxes_overlap(A: np.ndarray, B: np.ndarray) -> bool:
    lo_a, hi_a = np.quantile(A, [0.02, 0.98], axis=0)
    lo_b, hi_b = np.quantile(B, [0.02, 0.98], axis=0)
    return bool(np.all((lo_a <= hi_b + 1e-9) & (lo_b <= hi_a + 1e-9)))


def starts_overlap(A: np.ndarray, B: np.ndarray, seed: int = 0) -> bool:
    """Whether two sets of start states (standardized, rows) come from overlapping regions.

    A shallow, class-balanced decision tree (depth 4, leaves of >= 10 samples) is fit to
    tell A from B; the sets overlap when at least half of either one's samples fall in
    leaves where the other set has a weighted share of at least ``1 - OVERLAP_PURITY``.
    """
    if not _boxes_overlap(A, B):
        return False
    if min(len(A), len(B)) < 2:
        return False
    rng = np.random.default_rng(seed)
    A = A if len(A) <= 400 else A[rng.choice(len(A), 400, replace=False)]
    B = B if len(B) <= 400 else B[rng.choice(len(B), 400, replace=False)]
    X = np.vstack([A, B])
    y = np.r_[np.zeros(len(A), int), np.ones(len(B), int)]
    tree = DecisionTreeClassifier(max_depth=4, min_samples_leaf=10, class_weight="balanced",
                                  random_state=seed).fit(X, y)
    leaves = tree.apply(X)
    w = np.where(y == 0, 1.0 / len(A), 1.0 / len(B))
    share_b = np.bincount(leaves, weights=w * y) / np.maximum(np.bincount(leaves, weights=w), 1e-12)
    mixed = (share_b[leaves] >= 1.0 - OVERLAP_PURITY) & (share_b[leaves] <= OVERLAP_PURITY)
    return bool(mixed[y == 0].mean() >= 0.5 or mixed[y == 1].mean() >= 0.5)


def merge_overlapping(data: OptionDataset, result: PartitionResult, seed: int = 0) -> None:
    """Assign ``group`` ids: partitions of one option with overlapping starts share one (step 3)."""
    parent = list(range(len(result.partitions)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    scale = result.scale if result.scale is not None else variable_scale(data)
    by_option: dict[int, list[Partition]] = {}
    for p in result.partitions:
        by_option.setdefault(p.option, []).append(p)
    for parts in by_option.values():
        starts = [data.s[p.samples] / scale for p in parts]
        for i in range(len(parts)):
            for j in range(i + 1, len(parts)):
                if find(parts[i].index) != find(parts[j].index) and starts_overlap(starts[i], starts[j], seed):
                    parent[find(parts[j].index)] = find(parts[i].index)
    roots = sorted({find(p.index) for p in result.partitions})
    gid = {r: g for g, r in enumerate(roots)}
    for p in result.partitions:
        p.group = gid[find(p.index)]
