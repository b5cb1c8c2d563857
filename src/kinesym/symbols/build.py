"""From option data to a symbolic model: factors, symbols, operators.

Konidaris, Kaelbling & Lozano-Pérez (2018), "From Skills to Symbols", JAIR 61:

* **Factors** (§3.4): state variables grouped by the set of partitions that change them.
* **Symbols** (§3.4, §4.2): each partition's effect distribution projected onto every
  factor of its mask (a KDE); projections describing the same set (see
  :func:`~kinesym.symbols.density.overlaps`) are merged into one symbol.
* **Operators** (§3.5): one per probabilistic option and precondition. The precondition's
  factors come from abstract-state counts (:mod:`kinesym.symbols.precondition`); the
  initiation classifier (:mod:`kinesym.symbols.learn`) is fit on their variables.
  Candidate preconditions are the combinations of symbols over those factors that ground
  its observed start states, kept when the classifier's mean probability on samples drawn
  from the symbols' product reaches ``precondition_threshold`` (default 0.3).

  Outcomes: each partition of the option is an outcome that adds its effect symbols and
  deletes every other symbol of the factors it changes; its probability is the share of
  the option's executions *in that abstract state* that ended in it. Our additions, each
  of which moved probability mass that execution shows is there out of "failure" (the
  Playroom's model predicted 0.72 for a plan that executed 50/50):

  - every partition of the option counts, not only those of the operator's own group:
    when the precondition cannot tell two groups' start sets apart their operators apply
    in the same abstract states, and each saw only part of what the option does there
    (an operator already made for the same option and precondition is not repeated);
  - executions there that changed nothing are one more outcome, with no effect
    (:func:`no_effect_share`), rather than failure;
  - outcomes with the same effect are one (:func:`merge_same_effects`).

  The shares sum to <= 1; the rest (skipped outliers, unavailability) is failure. When
  they sum to at least ``SUCCESS_CERTAIN`` they are renormalized to 1.
"""

from __future__ import annotations

import logging
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import replace

import joblib
import numpy as np

from kinesym.errors import DataSetError, InvalidParameterError
from kinesym.options import OptionDomain
from kinesym.symbols.data import OptionDataset, check_dataset_domain
from kinesym.symbols.density import fit_density, overlaps
from kinesym.symbols.learn import InitiationClassifier, fit_initiation, training_set
from kinesym.symbols.model import Symbol, SymbolicModel
from kinesym.symbols.partition import (
    CONTEXT_MIN_SPREAD,
    Partition,
    PartitionResult,
    cluster,
    context_variables,
    decides_context,
    partition_options,
    sample_masks,
    variable_scale,
)
from kinesym.symbols.precondition import AbstractCounts, select_factors
from kinesym.types import Operator, Outcome

log = logging.getLogger(__name__)
SUCCESS_CERTAIN = 0.95
PRECONDITION_SAMPLES = 40
#: Relative width of a symbol's narrowest kernel: a share of the variable's visited range.
SCALE_FLOOR_FRACTION = 0.03
#: Fewest episode starts in a start cluster that becomes a start symbol.
START_MIN_EPISODES = 3


def compute_factors(partitions: list[Partition], n_vars: int) -> list[tuple[int, ...]]:
    """Variables grouped by the set of partitions that change them (unchanged ones omitted)."""
    groups: dict[frozenset[int], list[int]] = {}
    for v in range(n_vars):
        changed_by = frozenset(p.index for p in partitions if v in p.mask)
        if changed_by:
            groups.setdefault(changed_by, []).append(v)
    return sorted(tuple(vs) for vs in groups.values())


def factor_label(names: list[str]) -> str:
    """A PDDL-safe name for a factor: its variable, or its variables' common ``_`` prefix."""
    if len(names) == 1:
        label = names[0]
    else:
        parts = [n.split("_") for n in names]
        common = []
        for tokens in zip(*parts, strict=False):
            if len(set(tokens)) != 1:
                break
            common.append(tokens[0])
        label = "_".join(common) or f"{names[0]}_etc"
    label = re.sub(r"[^a-z0-9_]", "_", label.lower())
    return label if label[:1].isalpha() else f"v_{label}"


def _scale_floor(data: OptionDataset) -> np.ndarray:
    states = np.vstack([data.s, data.s_next])
    lo, hi = np.quantile(states, [0.01, 0.99], axis=0)
    return np.maximum(SCALE_FLOOR_FRACTION * (hi - lo), 1e-3)


def build_symbols(
    data: OptionDataset, result: PartitionResult, factors: list[tuple[int, ...]], seed: int = 0
) -> tuple[list[Symbol], dict[int, dict[int, int]]]:
    """Effect symbols and, per partition, its effect symbol on every factor of its mask.

    A projection's density covers only the factor's variables that the option sets
    reproducibly; variables fixed by the episode (:func:`context_variables`) are left
    unconstrained (our deviation, see :class:`~kinesym.symbols.model.Symbol`).
    """
    rng = np.random.default_rng(seed)
    floor = _scale_floor(data)
    ranges = floor / SCALE_FLOOR_FRACTION
    found: list[dict] = []  # factor, constrained, pooled raw samples, density, partitions
    effects: dict[int, dict[int, int]] = {}
    for p in result.partitions:
        effects[p.index] = {}
        for f, variables in enumerate(factors):
            if not set(variables) <= set(p.mask):
                continue
            X = data.s_next[np.ix_(p.samples, list(variables))]
            context = _effect_context(data, result, p, variables)
            constrained = tuple(v for v, c in zip(variables, context, strict=True) if not c)
            cols = [j for j, c in enumerate(context) if not c]
            dens = fit_density(X[:, cols], floor[list(constrained)], rng) if cols else None
            match = next((i for i, s in enumerate(found) if s["factor"] == f and s["constrained"] == constrained
                          and (dens is None or overlaps(s["density"], dens))), None)
            if match is None:
                found.append({"factor": f, "constrained": constrained, "X": X, "density": dens, "parts": [p.index]})
                match = len(found) - 1
            else:
                s = found[match]
                s["X"] = np.vstack([s["X"], X])
                s["parts"].append(p.index)
                if cols:
                    s["density"] = fit_density(s["X"][:, cols], floor[list(constrained)], rng)
            effects[p.index][f] = match
    _add_start_symbols(data, factors, found, floor, rng)
    labels = [factor_label([data.state_names[v] for v in f]) for f in factors]
    counts = {lab: labels.count(lab) for lab in labels}
    labels = [lab if counts[lab] == 1 else f"{lab}_f{f}" for f, lab in enumerate(labels)]
    per_factor: dict[int, int] = {}
    symbols = []
    for s in found:
        f = s["factor"]
        k = per_factor.get(f, 0)
        per_factor[f] = k + 1
        X = s["X"] if len(s["X"]) <= 300 else s["X"][np.sort(rng.choice(len(s["X"]), 300, replace=False))]
        free = [v for v in factors[f] if v not in s["constrained"]]
        log_volume = (s["density"].entropy + float(np.log(ranges[free]).sum())) if s["density"] else float("inf")
        symbols.append(Symbol(f"{labels[f]}_s{k}", f, factors[f], s["constrained"], s["density"], X,
                              tuple(s["parts"]), log_volume))
    return symbols, effects


def _effect_context(data: OptionDataset, result: PartitionResult, p: Partition, variables) -> np.ndarray:
    """Context columns of ``variables`` after partition ``p`` (bool, one per variable).

    A partition from too few episodes to tell (:func:`decides_context`) borrows the verdict
    of all the option's partitions with its mask: otherwise each such partition (an
    effect reached from starts seen in a few episodes' layouts) constrains every variable,
    and its symbol describes only those layouts — with few samples the model fills with
    symbols no other episode can satisfy and plans cannot connect (our addition).
    """
    samples = p.samples
    if not decides_context(data.episode[samples]):
        samples = np.concatenate([q.samples for q in result.partitions if q.option == p.option and q.mask == p.mask])
    scale = result.scale if result.scale is not None else variable_scale(data)
    spread = CONTEXT_MIN_SPREAD * scale[list(variables)]
    return context_variables(data.s_next[np.ix_(samples, list(variables))], data.episode[samples], spread)


def _add_start_symbols(data: OptionDataset, factors, found: list[dict], floor: np.ndarray, rng) -> None:
    """Symbols for factors' *initial* values when the reset sets them tightly (our addition).

    No option produces the key lying where it starts or the bolt locked, so no effect
    symbol could say "not carrying the key". The states that start episodes are treated
    like one more effect (of ``reset``) on each factor: when its start values all lie within
    two kernel-scale floors they are one start set; otherwise they are clustered like effects
    (:func:`~kinesym.symbols.partition.cluster`, in floor units) and every cluster of at least
    ``START_MIN_EPISODES`` starts that is that tight is one (a layout that puts an object in
    one of a few spots). Duplicates of existing symbols are merged as usual.
    """
    first = np.flatnonzero(np.r_[True, data.episode[1:] != data.episode[:-1]])
    for f, variables in enumerate(factors):
        X = data.s[np.ix_(first, list(variables))]
        fl = floor[list(variables)]
        limit = 2 * fl.min()

        def tight(Y: np.ndarray, limit: float = limit) -> bool:
            return bool(Y.std(axis=0).max() <= limit)

        if tight(X):
            sets = [X]
        else:
            labels = cluster(X / fl, 2, rng)
            sets = [X[labels == k] for k in range(labels.max() + 1)]
            sets = [Y for Y in sets if len(Y) >= START_MIN_EPISODES and tight(Y)]
        for Y in sets:
            dens = fit_density(Y, fl, rng)
            match = next((s for s in found if s["factor"] == f and s["constrained"] == tuple(variables)
                          and overlaps(s["density"], dens)), None)
            if match is None:
                found.append({"factor": f, "constrained": tuple(variables), "X": Y, "density": dens, "parts": []})


def _group_training(data: OptionDataset, result: PartitionResult, masks_of: list[tuple[int, ...]]):
    """Per group: (positive, executed-negative, unavailable) sample indices."""
    assigned = np.zeros(len(data), dtype=bool)
    group_of = np.full(len(data), -1)
    for p in result.partitions:
        assigned[p.samples] = True
        group_of[p.samples] = p.group
    out = {}
    for g, parts in result.groups.items():
        o = parts[0].option
        group_masks = {p.mask for p in parts}
        executed = np.flatnonzero(data.option == o)
        pos = executed[group_of[executed] == g]
        other = executed[group_of[executed] != g]
        stray = np.array([not assigned[i] and masks_of[i] in group_masks for i in other], dtype=bool)
        out[g] = (pos, other[~stray] if other.size else other, np.flatnonzero(~data.available[:, o]))
    return out


def _fit_group(X, y, factors, mean, scale, seed, context) -> InitiationClassifier:
    if not factors:
        return InitiationClassifier.constant()
    return fit_initiation(X, y, factors, mean, scale, seed, select=False, exclude=context)


def build_operators(
    data: OptionDataset, result: PartitionResult, model: SymbolicModel, effects: dict[int, dict[int, int]],
    counts: dict[int, AbstractCounts], *, precondition_threshold: float = 0.3, seed: int = 0,
) -> tuple[Operator, ...]:
    """The abstract operators of every probabilistic option (module docstring)."""
    rng = np.random.default_rng(seed)
    unchanged = ~sample_masks(data.s, data.s_next).any(axis=1)
    option_parts: dict[int, list[Partition]] = {}
    for p in result.partitions:
        option_parts.setdefault(p.option, []).append(p)
    made: set[tuple[int, frozenset[str]]] = set()
    operators: list[Operator] = []
    factor_symbols = [{s.name for s in model.factor_symbols(f)} for f in range(len(model.factors))]
    for g, parts in sorted(result.groups.items()):
        clf, cnt = model.classifiers.get(g), counts.get(g)
        if clf is None or cnt is None:
            continue
        o = parts[0].option
        executed_o = data.option == o
        availability = cnt.availability()
        k = 0
        for c in np.flatnonzero(cnt.in_group > 0):
            combo = cnt.combos[c]
            if (combo < 0).any():
                continue
            if cnt.factors and _precondition_probability(model, clf, combo, cnt.factors, rng) < precondition_threshold:
                continue
            pre = frozenset(model.symbols[i].name for i in combo)
            if (o, pre) in made:
                continue  # another group of the option already accounts for every outcome here
            outcomes = []
            for p in option_parts[o]:
                n = int((cnt.key[p.samples] == c).sum())
                if n == 0:
                    continue
                add = frozenset(model.symbols[effects[p.index][f]].name for f in effects[p.index])
                changed = set().union(*(factor_symbols[f] for f in effects[p.index]))
                reward = float(data.reward[p.samples].mean())
                outcomes.append(Outcome(availability[c] * n / cnt.executed[c], add, frozenset(changed - add), reward))
            if not outcomes:
                continue
            stay = no_effect_share(unchanged, executed_o, cnt.key == c)
            if stay > 0.0:
                reward = float(data.reward[executed_o & unchanged & (cnt.key == c)].mean())
                outcomes.append(Outcome(availability[c] * stay, frozenset(), frozenset(), reward))
            total = sum(out.probability for out in outcomes)
            if total >= SUCCESS_CERTAIN:
                outcomes = [Outcome(out.probability / total, out.add, out.delete, out.reward) for out in outcomes]
            made.add((o, pre))
            operators.append(Operator(f"{data.options[o]}_g{g}_c{k}", data.options[o], pre,
                                      tuple(_cap_sum(merge_same_effects(outcomes))), g))
            k += 1
    return tuple(operators)


def merge_same_effects(outcomes: list[Outcome]) -> list[Outcome]:
    """Outcomes with equal add and delete sets as one (probabilities summed, rewards weighted)."""
    merged: dict[tuple[frozenset[str], frozenset[str]], list[Outcome]] = {}
    for out in outcomes:
        merged.setdefault((out.add, out.delete), []).append(out)
    result = []
    for (add, delete), outs in merged.items():
        p = sum(o.probability for o in outs)
        reward = sum(o.probability * o.reward for o in outs) / p if p > 0 else outs[0].reward
        result.append(Outcome(p, add, delete, reward))
    return result


def no_effect_share(unchanged: np.ndarray, executed: np.ndarray, in_state: np.ndarray) -> float:
    """Share of an option's executions from one abstract state that changed no variable.

    Parameters
    ----------
    unchanged, executed, in_state : ndarray of bool, shape (N,)
        Per sample: the state did not change (no variable beyond the mask tolerance); the
        option was the one executed; the start lies in the abstract state.

    Returns
    -------
    float
        ``n(executed, in state, unchanged) / n(executed, in state)`` (0 if never executed there).
    """
    here = executed & in_state
    n = int(here.sum())
    return float((here & unchanged).sum() / n) if n else 0.0


def _cap_sum(outcomes: list[Outcome]) -> list[Outcome]:
    """Outcomes whose probabilities sum to at most 1 in floating point."""
    total = sum(o.probability for o in outcomes)
    if total <= 1.0:
        return outcomes
    return [Outcome(o.probability * (1.0 - 1e-12) / total, o.add, o.delete, o.reward) for o in outcomes]


def _precondition_probability(model, clf, combo, F, rng) -> float:
    X = np.zeros((PRECONDITION_SAMPLES, len(model.state_names)))
    for f, sym in zip(F, combo, strict=True):
        X[:, list(model.factors[f])] = model.symbols[sym].sample(PRECONDITION_SAMPLES, rng)
    return float(clf.probability(X).mean())


def hold_exogenous(data: OptionDataset, names: Sequence[str]) -> OptionDataset:
    """``data`` with the variables ``names`` held at their start values in ``s_next``.

    Variables that another agent changes while an option runs (the partner's hand at the
    collaborative table moves on its own) are not effects of the robot's options: held, they
    enter no option's mask (Konidaris et al. 2018, §3.2: the mask is what the option changes),
    so no partition splits on where the partner's hand happened to be. A sample that changed
    only them is a null execution of its option.
    """
    cols = [data.state_names.index(n) for n in names if n in data.state_names]
    if not cols:
        return data
    s_next = np.array(data.s_next, copy=True)
    s_next[:, cols] = data.s[:, cols]
    return replace(data, s_next=s_next)


def learn_model(
    data: OptionDataset,
    *,
    seed: int = 0,
    jobs: int = 1,
    min_samples: int = 5,
    precondition_threshold: float = 0.3,
    on_stage: Callable[[str], None] | None = None,
    domain: OptionDomain | None = None,
) -> SymbolicModel:
    """Learn the symbolic model of ``data`` (partition -> classifiers -> symbols -> operators).

    Parameters
    ----------
    data : OptionDataset
    seed : int
        Seeds every random choice; the model depends only on ``data`` and ``seed``.
    jobs : int
        joblib processes for the initiation classifiers (does not change the result).
    min_samples : int
        Smallest partition kept (smaller ones are skipped with a logged reason).
    precondition_threshold : float
        Minimum mean classifier probability of a precondition, in (0, 1).
    on_stage : callable(str), optional
        Called with each stage's name as it starts.
    domain : OptionDomain, optional
        When given, ``data`` must come from a domain like it (same name, options and state
        variables; :func:`~kinesym.symbols.data.check_dataset_domain`).
    """
    if not isinstance(data, OptionDataset):
        raise DataSetError(f"data must be an OptionDataset, got {type(data).__name__}")
    for name, value in (("seed", seed), ("jobs", jobs), ("min_samples", min_samples)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise InvalidParameterError(f"{name} must be an integer, got {value!r}")
    if seed < 0:
        raise InvalidParameterError(f"seed must be >= 0, got {seed}")
    if jobs == 0 or jobs < -1:
        raise InvalidParameterError(f"jobs must be >= 1 or -1, got {jobs}")
    if domain is not None:
        check_dataset_domain(data, domain)
        data = hold_exogenous(data, getattr(domain, "exogenous_variables", ()))
    if len(data) < 2:
        raise DataSetError(f"need at least 2 samples to learn a model, got {len(data)}")
    if not 0.0 < precondition_threshold < 1.0:
        raise InvalidParameterError(f"precondition_threshold must be in (0, 1), got {precondition_threshold}")
    if min_samples < 2:
        raise InvalidParameterError(f"min_samples must be >= 2, got {min_samples}")
    seconds: dict[str, float] = {}

    def stage(name: str) -> float:
        if on_stage is not None:
            on_stage(name)
        return time.perf_counter()

    t = stage("partition")
    result = partition_options(data, min_samples=min_samples, seed=seed)
    factors = compute_factors(result.partitions, len(data.state_names))
    seconds["partition"] = time.perf_counter() - t

    t = stage("symbols")
    symbols, effects = build_symbols(data, result, factors, seed)
    parts_info = [{"option": data.options[p.option], "mask": list(map(int, p.mask)), "n_samples": int(p.samples.size),
                   "group": int(p.group), "reward": float(data.reward[p.samples].mean())} for p in result.partitions]
    model = SymbolicModel(data.domain, data.state_names, data.options, factors, symbols, (), parts_info)
    labels = model.label(data.s)
    seconds["symbols"] = time.perf_counter() - t

    t = stage("initiation")
    counts = _precondition_counts(data, result, labels)
    model.classifiers = _fit_classifiers(data, result, factors, counts, seed, jobs)
    seconds["initiation"] = time.perf_counter() - t

    t = stage("operators")
    model.operators = build_operators(data, result, model, effects, counts,
                                      precondition_threshold=precondition_threshold, seed=seed)
    seconds["operators"] = time.perf_counter() - t
    seconds["total"] = sum(seconds.values())
    model.stats = {
        "n_samples": len(data), "n_partitions": len(result.partitions), "n_groups": len(result.groups),
        "n_factors": len(factors), "n_symbols": len(symbols), "n_operators": len(model.operators),
        "n_skipped": len(result.skipped), "skipped": result.skipped[:50], "seconds": seconds, "seed": int(seed),
    }
    log.info("learned %s", {k: v for k, v in model.stats.items() if k.startswith("n_")})
    return model


def _precondition_counts(data: OptionDataset, result: PartitionResult, labels: np.ndarray) -> dict[int, AbstractCounts]:
    out = {}
    for g, parts in result.groups.items():
        o = parts[0].option
        in_group = np.zeros(len(data), dtype=bool)
        for p in parts:
            in_group[p.samples] = True
        out[g] = select_factors(labels, data.available[:, o], data.option == o, in_group)
    return out


def _fit_classifiers(data, result, factors, counts, seed, jobs) -> dict[int, InitiationClassifier]:
    masks = sample_masks(data.s, data.s_next)
    masks_of = [tuple(np.flatnonzero(m)) for m in masks]
    states = data.s
    mean = states.mean(axis=0)
    scale = np.maximum(states.std(axis=0), 1e-6)
    args = []
    for g, (pos, neg_exec, unavailable) in sorted(_group_training(data, result, masks_of).items()):
        F = counts[g].factors
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(g,)))
        X, y = training_set(states, pos, neg_exec, unavailable, rng, scale, data.episode)
        context = context_variables(states[pos], data.episode[pos])
        args.append((g, F, X, y, int(rng.integers(2**31)), context))
    parallel = joblib.Parallel(n_jobs=jobs) if jobs != 1 else joblib.Parallel(n_jobs=1)
    fitted = parallel(joblib.delayed(_fit_group)(X, y, [factors[f] for f in F], mean, scale, s, ctx)
                      for _, F, X, y, s, ctx in args)
    out = {}
    for (g, F, *_), clf in zip(args, fitted, strict=True):
        clf.factors = tuple(F)  # the selected factors, by global index
        out[g] = clf
    return out
