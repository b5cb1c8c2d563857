"""PPDDL and PDDL files of a learned symbolic model, with the start and goal grounded.

``write_planning_files(model, out_dir)`` writes

* ``domain.ppddl`` — the probabilistic operators (Konidaris, Kaelbling & Lozano-Pérez,
  JAIR 61, 2018, §4: one PPDDL action per operator, 0-ary symbol predicates plus
  ``notfailed``, which every action requires and a failure outcome deletes);
* ``domain.pddl`` + ``problem.pddl`` — the all-outcomes determinization with
  ``:action-costs`` (Fast Downward, ``pddl`` package);
* ``problem.json`` — the same :class:`~kinesym.types.PlanningProblem` for ``kinesym plan``
  and the map from PDDL predicate names back to the model's symbols.

The start is the most frequent abstract state of ``domain.reset(seed + i)``; the goal is
either given (symbol names) or grounded from states where ``domain.is_goal`` holds: the
symbols common to (nearly) all goal states, reduced greedily to the few that rule out the
most non-goal states (a conjunctive classifier of the goal set, in the spirit of the
paper's goal classifier, §4.3). The text writers live in :mod:`kinesym.planning.pddl_text`;
this module is the bridge from a model to them.
"""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from kinesym.errors import InvalidParameterError, KinesymError, PlanningError
from kinesym.io import atomic_write_text
from kinesym.planning.pddl_text import pddl_domain, pddl_names, pddl_problem, ppddl_domain
from kinesym.planning.problem_io import save_problem
from kinesym.types import Operator, Outcome, PlanningProblem

NOTFAILED = "notfailed"


def symbol_pddl_names(model: Any) -> dict[str, str]:
    """PDDL predicate name per model symbol.

    The learner names symbols after their factor's variables (``light_s1``); names that are
    PDDL identifiers already are kept (lower-cased), others are made so; ``notfailed`` is
    reserved.
    """
    safe = pddl_names([NOTFAILED, *(sym.name for sym in model.symbols)])
    return {sym.name: safe[sym.name] for sym in model.symbols if sym.name != NOTFAILED}


def model_problem(
    model: Any, init: Iterable[str], goal: Iterable[str], names: dict[str, str] | None = None
) -> PlanningProblem:
    """The planning problem of ``model`` in PDDL names, from model-symbol ``init`` and ``goal``.

    Every operator additionally requires ``notfailed``; ``init`` includes it.
    """
    names = symbol_pddl_names(model) if names is None else names
    op_names = pddl_names([op.name for op in model.operators], prefix="op")
    rename = lambda xs: frozenset(names[x] if x in names else x for x in xs)  # noqa: E731
    ops = tuple(
        Operator(
            name=op_names[op.name],
            option=op.option,
            precondition=rename(op.precondition) | {NOTFAILED},
            outcomes=tuple(
                Outcome(o.probability, rename(o.add), rename(o.delete), o.reward)
                for o in op.outcomes
            ),
            partition=op.partition,
        )
        for op in model.operators
    )
    predicates = tuple(dict.fromkeys([*names.values(), NOTFAILED]))
    return PlanningProblem(
        name=f"{getattr(model, 'domain_name', 'model')}-problem",
        predicates=predicates,
        operators=ops,
        init=rename(init) | {NOTFAILED},
        goal=rename(goal),
    )


def holding_symbols(model: Any, s: np.ndarray, every: bool = True) -> frozenset[str]:
    """Model symbols holding in the real state ``s``.

    With ``every`` (default), all symbols whose grounding contains ``s`` — a state can lie
    in the level sets of two overlapping symbols of one factor, and both are then true
    (symbols are sets of states; Konidaris et al. 2018, §3); otherwise the model's single
    best symbol per factor (``model.abstract_state``). Picking one of two overlapping
    symbols makes closed-loop execution loop: the option just run added the other one.
    """
    probs = getattr(model, "symbol_probabilities", None)
    if every and probs is not None:
        return frozenset(name for name, p in probs(s).items() if p > 0.0)
    return frozenset(model.abstract_state(s))


def abstraction(
    model: Any, names: dict[str, str], every: bool = True
) -> Callable[[np.ndarray], frozenset[str]]:
    """Real state → abstract state in PDDL names (:func:`holding_symbols` plus ``notfailed``)."""

    def abstract(s: np.ndarray) -> frozenset[str]:
        return frozenset(names[x] for x in holding_symbols(model, s, every) if x in names) | {
            NOTFAILED
        }

    return abstract


def abstract_states(model: Any, states: np.ndarray) -> list[frozenset[str]]:
    """Abstract state (model names) of each row of ``states`` (n, n_state), batched if the model can."""
    X = np.asarray(states, float)
    if len(X) == 0:
        return []
    label = getattr(model, "label", None)
    if label is None:
        return [frozenset(model.abstract_state(x)) for x in X]
    idx = label(X)
    return [frozenset(model.symbols[i].name for i in row if i >= 0) for row in idx]


def ground_init(
    model: Any, domain: Any, seed: int = 0, n_starts: int = 20
) -> tuple[frozenset[str], dict]:
    """Most frequent abstract state (model names) over ``domain.reset(seed + i)``, i < n_starts.

    Returns
    -------
    init : frozenset of str
    info : dict
        ``n_starts``, ``frequency`` (fraction of starts in the chosen state), ``n_distinct``
        and ``starts``: every distinct start state (model names) with its count.
    """
    if n_starts < 1:
        raise InvalidParameterError(f"n_starts must be >= 1, got {n_starts}")
    counts = Counter(holding_symbols(model, domain.reset(seed + i)) for i in range(n_starts))
    init, hits = max(counts.items(), key=lambda kv: (kv[1], sorted(kv[0])))
    ranked = sorted(counts.items(), key=lambda kv: (-kv[1], sorted(kv[0])))
    return init, {
        "n_starts": n_starts,
        "frequency": hits / n_starts,
        "n_distinct": len(counts),
        "starts": [[sorted(x), c] for x, c in ranked],
    }


def random_states(
    domain: Any, n_episodes: int, max_options: int, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """States visited by random available options: (goal states, other states), shape (k, n)."""
    rng = np.random.default_rng(seed)
    names = list(domain.options)
    goals, others = [], []
    for e in range(n_episodes):
        s = domain.reset(seed + 10_000 + e)
        for _ in range(max_options):
            (goals if domain.is_goal(s) else others).append(np.asarray(s, float))
            if domain.is_goal(s):
                break
            avail = np.flatnonzero(np.asarray(domain.available(s), bool))
            if avail.size == 0:
                break
            s, _, done, _ = domain.step(names[int(rng.choice(avail))])
            if done:
                (goals if domain.is_goal(s) else others).append(np.asarray(s, float))
                break
    n = len(getattr(domain, "state_names", ()))
    shaped = [np.asarray(xs, float) if xs else np.zeros((0, n)) for xs in (goals, others)]
    return shaped[0], shaped[1]


def split_goal_states(
    domain: Any, data: Any, seed: int, max_other: int = 2000
) -> tuple[np.ndarray, np.ndarray]:
    """States of an option data set where ``domain.is_goal`` holds, and up to ``max_other`` others."""
    states = np.concatenate([np.asarray(data.s, float), np.asarray(data.s_next, float)])
    is_goal = np.array([bool(domain.is_goal(x)) for x in states], dtype=bool)
    others = states[~is_goal]
    if len(others) > max_other:
        others = others[np.random.default_rng(seed).choice(len(others), max_other, replace=False)]
    return states[is_goal], others


def _separating_variables(goal_states: np.ndarray, other_states: np.ndarray) -> list[int]:
    """Variables whose values over the goal states and over the other states do not overlap."""
    G, R = np.asarray(goal_states, float), np.asarray(other_states, float)
    if len(G) == 0 or R.ndim != 2 or len(R) == 0 or R.shape[1] != G.shape[1]:
        return []
    apart = (G.min(axis=0) > R.max(axis=0)) | (G.max(axis=0) < R.min(axis=0))
    return [int(v) for v in np.flatnonzero(apart)]


def _symbol_variables(model: Any, name: str) -> tuple[int, ...]:
    try:
        return tuple(model.symbol(name).variables)
    except (AttributeError, KeyError, KinesymError):
        return ()


def unmodelled_goal_variables(model: Any, goal_states: np.ndarray, other_states: np.ndarray) -> list[str]:
    """Names of variables that separate goal from other states but lie in no factor of ``model``.

    A variable whose values over ``goal_states`` (k, n) and ``other_states`` (m, n) do not
    overlap defines the goal (the Playroom's ``cry``); if no partition changes it, any
    grounded goal is only a necessary condition and its plans stop short of the real goal.
    """
    factors = getattr(model, "factors", None)
    names = list(getattr(model, "state_names", ()))
    G, R = np.asarray(goal_states, float), np.asarray(other_states, float)
    if factors is None or len(G) == 0 or R.ndim != 2 or len(R) == 0 or R.shape[1] != G.shape[1]:
        return []
    modelled = {v for f in factors for v in f}
    apart = (G.min(axis=0) > R.max(axis=0)) | (G.max(axis=0) < R.min(axis=0))
    return [names[v] if v < len(names) else str(v) for v in np.flatnonzero(apart) if v not in modelled]


def ground_goal(
    model: Any,
    goal_states: np.ndarray,
    other_states: np.ndarray,
    min_fraction: float = 0.9,
    achievable: Iterable[str] | None = None,
) -> frozenset[str]:
    """Goal symbols (model names) characterizing ``goal_states`` against ``other_states``.

    Candidates are symbols holding in at least ``min_fraction`` of the goal states (and,
    if ``achievable`` is given, among those: a goal no operator can make true is useless —
    and if such a symbol is what tells the goal states apart, holding in at most
    ``1 − min_fraction`` of the other abstract states, grounding fails: any goal without it
    is only a necessary condition, met before the real goal);
    greedily, the candidate that excludes the most still-unexcluded non-goal abstract states
    is added until none is left or no candidate helps (at least one symbol is kept).

    Raises
    ------
    PlanningError
        If there are no goal states, no symbol is common to them, a variable separating
        them from ``other_states`` lies in no factor (:func:`unmodelled_goal_variables`), or
        the symbol separating them is not ``achievable``.
    """
    hidden = unmodelled_goal_variables(model, goal_states, other_states)
    if hidden:
        raise PlanningError(
            f"the goal states differ from the others in {hidden}, which no learned symbol "
            f"describes (the option that sets it was seen too rarely: {len(goal_states)} goal "
            "state(s)); collect more samples or give the goal"
        )
    goal_abs = abstract_states(model, goal_states)
    if not goal_abs:
        raise PlanningError("no goal states to ground the goal from (give one with goal=...)")
    freq = Counter(x for a in goal_abs for x in a)
    ok = None if achievable is None else set(achievable)
    rest = set(abstract_states(model, other_states))
    if ok is not None:
        apart = set(_separating_variables(goal_states, other_states))
        for x in sorted(freq):
            common = freq[x] >= min_fraction * len(goal_abs)
            rare_elsewhere = sum(x in a for a in rest) <= (1.0 - min_fraction) * max(len(rest), 1)
            telling = bool(apart & set(_symbol_variables(model, x)))
            if common and rare_elsewhere and telling and x not in ok:
                raise PlanningError(
                    f"the goal states are told apart by the symbol {x}, which no learned operator "
                    f"makes true (the option that reaches it was seen too rarely: {len(goal_states)} "
                    "goal state(s)); a goal without it would stop short of the real one; collect "
                    "more samples or give the goal"
                )
    cands = sorted(
        x for x, c in freq.items() if c >= min_fraction * len(goal_abs) and (ok is None or x in ok)
    )
    if not cands:
        raise PlanningError(
            f"no symbol holds in {min_fraction:.0%} of the {len(goal_abs)} goal states"
        )
    chosen: list[str] = []
    while True:
        gain = {x: sum(x not in a for a in rest) for x in cands if x not in chosen}
        if not gain or (chosen and max(gain.values()) == 0):
            break
        best = max(sorted(gain), key=lambda x: (gain[x], freq[x]))
        chosen.append(best)
        rest = {a for a in rest if best in a}
        if not rest:
            break
    return frozenset(chosen)


#: Grounds a goal from option data: ``(model, data) -> (goal symbols, how they were grounded)``.
GoalGrounder = Callable[[Any, Any], tuple[frozenset[str], str]]


def write_planning_files(
    model: Any,
    out_dir: str | os.PathLike[str],
    domain: Any,
    seed: int = 0,
    goal: Sequence[str] | None = None,
    *,
    data: Any = None,
    ground: GoalGrounder | None = None,
    goal_states: np.ndarray | None = None,
    other_states: np.ndarray | None = None,
    n_starts: int = 20,
    n_goal_episodes: int = 200,
    max_options: int = 100,
    digits: int = 4,
) -> dict[str, Path]:
    """Write ``domain.ppddl``, ``domain.pddl``, ``problem.pddl`` and ``problem.json`` to ``out_dir``.

    Parameters
    ----------
    model : SymbolicModel
        Needs ``symbols``, ``operators``, ``abstract_state(s)``, ``domain_name``.
    out_dir : path-like
    domain : OptionDomain
        Simulator for grounding the start (``reset``) and the goal (``is_goal``, ``available``,
        ``step``); only its protocol is used, never its name.
    seed : int
        Seed of the start states and of the random goal-sampling episodes.
    goal : sequence of str, optional
        Goal symbols (model or PDDL names); otherwise grounded from goal states.
    data : OptionDataset, optional
        Option data whose states (``s`` and ``s_next``) are split by ``domain.is_goal``
        into goal and other states, when ``goal_states`` is not given.
    ground : callable(model, data) -> (symbols, source), optional
        The caller's own goal grounding from ``data`` (e.g. the collaborative tabletop's,
        conjunct by conjunct, :mod:`kinesym.collab.goals`), used when no goal or goal
        states are given.
    goal_states, other_states : ndarray, shape (k, n), optional
        Real states where the goal does / does not hold; if neither they nor goal states
        in ``data`` exist, sampled with ``n_goal_episodes`` random episodes of ``max_options``.
    n_starts : int
        Start states sampled for the initial abstract state.
    digits : int
        Decimal places of PPDDL probabilities.

    Returns
    -------
    dict of str to Path
        ``{"domain.ppddl": ..., "domain.pddl": ..., "problem.pddl": ..., "problem.json": ...}``.
    """
    if domain is None or isinstance(domain, str):
        raise InvalidParameterError("write_planning_files needs an option domain object (build one with make_domain)")
    names = symbol_pddl_names(model)
    back = {v: k for k, v in names.items()}
    init, init_info = ground_init(model, domain, seed, n_starts)
    dname = pddl_names([getattr(model, "domain_name", "model")], prefix="d")[
        getattr(model, "domain_name", "model")
    ]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {k: out / k for k in ("domain.ppddl", "domain.pddl", "problem.pddl", "problem.json")}
    # the domain files do not depend on the goal: write them even if grounding it fails
    domain_only = model_problem(model, init, [NOTFAILED], names)
    atomic_write_text(paths["domain.ppddl"], ppddl_domain(domain_only, dname, digits))
    atomic_write_text(paths["domain.pddl"], pddl_domain(domain_only, dname))
    if goal is not None:
        unknown = [g for g in goal if g not in names and g not in back]
        if unknown:
            raise PlanningError(f"goal symbols {unknown[:5]} are not symbols of the model")
        goal_syms, source = frozenset(back.get(g, g) for g in goal), "given"
    elif data is not None and goal_states is None and ground is not None:
        # e.g. a goal that is a conjunction, each conjunct grounded from the states where it holds
        try:
            goal_syms, source = ground(model, data)
        except PlanningError as exc:
            raise PlanningError(f"{exc}; domain.ppddl and domain.pddl were written to {out}") from None
    else:
        if goal_states is None and data is not None:
            goal_states, other_states = split_goal_states(domain, data, seed)
        if goal_states is None or len(goal_states) == 0:
            goal_states, sampled = random_states(domain, n_goal_episodes, max_options, seed)
            other_states = sampled if other_states is None else other_states
        other = np.zeros((0, 0)) if other_states is None else other_states
        reachable = set(init).union(*(o.add for op in model.operators for o in op.outcomes))
        try:
            goal_syms = ground_goal(model, goal_states, other, achievable=reachable)
        except PlanningError as exc:
            raise PlanningError(
                f"{exc}; domain.ppddl and domain.pddl were written to {out}"
            ) from None
        source = f"grounded from {len(goal_states)} goal states"
    problem = model_problem(model, init, goal_syms, names)
    atomic_write_text(paths["problem.pddl"], pddl_problem(problem, dname, f"{dname}-problem"))
    meta = {
        "domain": getattr(model, "domain_name", None),
        "domain_config": domain.config() if callable(getattr(domain, "config", None)) else {},
        "symbols": back,
        "init": init_info,
        "goal_source": source,
        "seed": seed,
    }
    save_problem(paths["problem.json"], problem, meta)
    return paths
