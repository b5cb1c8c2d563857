"""The learned symbolic model: factors, symbols, operators — and grounding real states.

A *factor* is a set of state variables that the same partitions change; a *symbol* is a
density over one factor's variables (an effect distribution projected onto the factor,
Konidaris et al. 2018, §3.4); an abstract state is a set of symbols, at most one per
factor. :meth:`SymbolicModel.abstract_state` grounds a real state: for each factor, the
most specific symbol (smallest log volume) whose level set holds the state's values
(:mod:`kinesym.symbols.density`), else the factor's unconstrained symbol (one whose
variables are all fixed by the episode's context, e.g. "the hand is at none of these
objects"), else nothing.

Files: ``DIR/model.npz`` — every density and classifier as plain arrays, the structure
(factors, symbols, partitions, operators, stats) as JSON metadata; kind
``"symbolic-model"``, format version :data:`VERSION`; never pickled.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kinesym.errors import DomainError, KinesymError, ModelFileError
from kinesym.io import save_npz
from kinesym.symbols.density import Density
from kinesym.symbols.learn import InitiationClassifier
from kinesym.symbols.model_schema import KIND, SCHEMA, VERSION
from kinesym.types import Operator, Outcome

MODEL_FILE = "model.npz"


@dataclass(eq=False)
class Symbol:
    """A propositional symbol: a density over the variables of one factor.

    Attributes
    ----------
    name : str
        PDDL identifier, named after the factor's variables (``light_s0``, ``player_x_s3``).
    factor : int
    variables : tuple of int
        State indices of the factor.
    constrained : tuple of int
        The state indices the density reads: the factor's variables minus those fixed by
        the episode rather than by the option (:func:`kinesym.symbols.partition.context_variables`).
        Empty means the symbol constrains nothing — it holds wherever no other symbol of
        its factor does.
    density : Density or None
        KDE over ``constrained`` (None when it is empty).
    examples : ndarray, shape (m, len(variables))
        Raw effect samples, used to draw the unconstrained variables.
    partitions : tuple of int
        Partitions whose effect projects onto this symbol.
    log_volume : float
        Size of the set it denotes over the whole factor: the density's entropy plus the
        log range of every unconstrained variable (inf when nothing is constrained).
        Grounding prefers the smallest (most specific) symbol that holds.
    """

    name: str
    factor: int
    variables: tuple[int, ...]
    constrained: tuple[int, ...]
    density: Density | None
    examples: np.ndarray
    partitions: tuple[int, ...] = ()
    log_volume: float = float("inf")

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Draw ``n`` values of the factor's variables, shape (n, len(variables))."""
        out = self.examples[rng.integers(0, self.examples.shape[0], size=n)].copy()
        if self.density is not None:
            cols = [self.variables.index(v) for v in self.constrained]
            out[:, cols] = self.density.sample(n, rng)
        return out


@dataclass(eq=False)
class SymbolicModel:
    """Everything learned from one option data set.

    Attributes
    ----------
    domain_name : str
    state_names : tuple of str
    options : tuple of str
    factors : list of tuple of int
    symbols : list of Symbol
    operators : tuple of Operator
    partitions : list of dict
        ``option``, ``mask``, ``n_samples``, ``group``, ``reward`` of each partition.
    classifiers : dict of int to InitiationClassifier
        Initiation classifier of each probabilistic option (group id).
    stats : dict
        ``n_samples``, ``n_partitions``, ``n_groups``, ``n_factors``, ``n_symbols``,
        ``n_operators`` and ``seconds`` per stage.
    """

    domain_name: str
    state_names: tuple[str, ...]
    options: tuple[str, ...]
    factors: list[tuple[int, ...]]
    symbols: list[Symbol]
    operators: tuple[Operator, ...]
    partitions: list[dict[str, Any]] = field(default_factory=list)
    classifiers: dict[int, InitiationClassifier] = field(default_factory=dict)
    stats: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._by_factor: list[list[int]] = [[] for _ in self.factors]
        for i, sym in enumerate(self.symbols):
            self._by_factor[sym.factor].append(i)
        self._index = {sym.name: i for i, sym in enumerate(self.symbols)}

    # --- grounding -----------------------------------------------------------------------
    def symbol(self, name: str) -> Symbol:
        """The symbol called ``name``."""
        return self.symbols[self._index[name]]

    def factor_symbols(self, factor: int) -> list[Symbol]:
        """The symbols defined over ``factor``."""
        return [self.symbols[i] for i in self._by_factor[factor]]

    def label(self, X: np.ndarray, factors: list[int] | None = None) -> np.ndarray:
        """Symbol index per factor for each row of ``X`` (n, n_state) -> int (n, len(factors)).

        Per factor: among the symbols whose level set holds the row, the most specific
        (smallest ``log_volume``); else the factor's unconstrained symbol if it has one;
        else -1. ``factors`` defaults to all.
        """
        try:
            X = np.atleast_2d(np.asarray(X, float))
        except (TypeError, ValueError):
            raise DomainError(f"states must be a numeric array, got {type(X).__name__}") from None
        if X.ndim != 2 or X.shape[1] != len(self.state_names) or not np.all(np.isfinite(X)):
            raise DomainError(f"states must be finite, shape (n, {len(self.state_names)}), got {X.shape}")
        fs = range(len(self.factors)) if factors is None else factors
        out = np.full((X.shape[0], len(fs)), -1, dtype=int)
        for j, f in enumerate(fs):
            members = sorted((i for i in self._by_factor[f] if self.symbols[i].density is not None),
                             key=lambda i: self.symbols[i].log_volume)
            free = [i for i in self._by_factor[f] if self.symbols[i].density is None]
            column = np.full(X.shape[0], free[0] if free else -1)
            open_rows = np.ones(X.shape[0], dtype=bool)
            for i in members:  # most specific first; a row takes the first symbol that holds it
                if not open_rows.any():
                    break
                sym = self.symbols[i]
                rows = np.flatnonzero(open_rows)
                held = sym.density.contains(X[np.ix_(rows, list(sym.constrained))])
                column[rows[held]] = i
                open_rows[rows[held]] = False
            out[:, j] = column
        return out

    def abstract_state(self, s: np.ndarray) -> frozenset[str]:
        """The symbols that hold in the real state ``s`` (shape (n_state,))."""
        s = self._check_state(s)
        return frozenset(self.symbols[i].name for i in self.label(s[None, :])[0] if i >= 0)

    def symbol_probabilities(self, s: np.ndarray) -> dict[str, float]:
        """Per symbol: 1 for the symbol :meth:`abstract_state` picks on its factor, else its
        share of the held symbols' densities (0 outside its level set)."""
        s = self._check_state(s)
        chosen = self.label(s[None, :])[0]
        out: dict[str, float] = {}
        for f, members in enumerate(self._by_factor):
            for i in members:
                sym = self.symbols[i]
                if sym.density is None:
                    out[sym.name] = 1.0 if chosen[f] == i else 0.0
                    continue
                margin = float(sym.density.logpdf(s[list(sym.constrained)][None, :])[0] - sym.density.threshold)
                out[sym.name] = 1.0 if chosen[f] == i else float(np.clip(np.exp(margin), 0.0, 1.0)) * (margin >= 0)
        return out

    def _check_state(self, s: np.ndarray) -> np.ndarray:
        try:
            arr = np.asarray(s, dtype=float)
        except (TypeError, ValueError):
            raise DomainError(f"state must be a numeric vector, got {type(s).__name__}") from None
        if arr.shape != (len(self.state_names),):
            raise DomainError(f"state must have shape ({len(self.state_names)},), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise DomainError("state holds NaN or inf")
        return arr

    # --- files --------------------------------------------------------------------------
    def save(self, directory: str | os.PathLike[str]) -> Path:
        """Write ``directory/model.npz`` (atomic, no pickle); returns its path."""
        arrays: dict[str, np.ndarray] = {}
        symbols = []
        for i, sym in enumerate(self.symbols):
            arrays[f"sym{i}_examples"] = sym.examples
            entry = {"name": sym.name, "factor": sym.factor, "variables": list(sym.variables),
                     "constrained": list(sym.constrained), "partitions": list(sym.partitions)}
            if sym.density is not None:
                d = sym.density
                arrays.update({f"sym{i}_samples": d.samples, f"sym{i}_center": d.center, f"sym{i}_scale": d.scale})
                entry.update({"bandwidth": d.bandwidth, "threshold": d.threshold, "entropy": d.entropy,
                              "log_volume": sym.log_volume})
            symbols.append(entry)
        classifiers = {}
        for g, c in self.classifiers.items():
            for key in ("mean", "scale", "support_vectors", "dual_coef"):
                arrays[f"cls{g}_{key}"] = getattr(c, key)
            classifiers[str(g)] = {"features": list(c.features), "factors": list(c.factors),
                                   "intercept": c.intercept, "gamma": c.gamma, "platt_a": c.platt_a,
                                   "platt_b": c.platt_b, "cv_score": _finite(c.cv_score)}
        meta = {"domain": self.domain_name, "state_names": list(self.state_names), "options": list(self.options),
                "factors": [list(f) for f in self.factors], "symbols": symbols, "classifiers": classifiers,
                "operators": [_operator_to_json(op) for op in self.operators],
                "partitions": self.partitions,
                "stats": {k: v for k, v in self.stats.items() if k != "seconds"}}  # no wall-clock in files
        path = Path(directory) / MODEL_FILE
        Path(directory).mkdir(parents=True, exist_ok=True)
        save_npz(path, KIND, arrays, meta, version=VERSION)
        return path

    @classmethod
    def load(cls, directory: str | os.PathLike[str]) -> SymbolicModel:
        """Read a model written by :meth:`save` (``directory`` or the ``model.npz`` itself).

        Raises
        ------
        ModelFileError
            Missing, truncated, foreign, pickled, other-version file, or one that breaks
            :data:`kinesym.symbols.model_schema.SCHEMA` (indices, names, probabilities, shapes).
        """
        p = Path(directory)
        path = p if p.suffix == ".npz" else p / MODEL_FILE
        arrays, meta, _ = SCHEMA.load(path)
        try:
            symbols = [
                Symbol(s["name"], int(s["factor"]), tuple(s["variables"]), tuple(s["constrained"]),
                       Density(arrays[f"sym{i}_samples"], arrays[f"sym{i}_center"], arrays[f"sym{i}_scale"],
                               float(s["bandwidth"]), float(s["threshold"]), float(s["entropy"]))
                       if s["constrained"] else None,
                       arrays[f"sym{i}_examples"], tuple(s["partitions"]),
                       float(s["log_volume"]) if s["constrained"] else float("inf"))
                for i, s in enumerate(meta["symbols"])
            ]
            classifiers = {
                int(g): InitiationClassifier(
                    tuple(c["features"]), tuple(c["factors"]), arrays[f"cls{g}_mean"], arrays[f"cls{g}_scale"],
                    arrays[f"cls{g}_support_vectors"], arrays[f"cls{g}_dual_coef"], float(c["intercept"]),
                    float(c["gamma"]), float(c["platt_a"]), float(c["platt_b"]),
                    float("nan") if c["cv_score"] is None else float(c["cv_score"]))
                for g, c in meta["classifiers"].items()
            }
            operators = tuple(_operator_from_json(op) for op in meta["operators"])
            return cls(meta["domain"], tuple(meta["state_names"]), tuple(meta["options"]),
                       [tuple(f) for f in meta["factors"]], symbols, operators, meta["partitions"],
                       classifiers, meta["stats"])
        except (KeyError, TypeError, ValueError, KinesymError) as exc:
            raise ModelFileError(f"{path}: inconsistent symbolic model ({type(exc).__name__}: {exc})") from None


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def _operator_to_json(op: Operator) -> dict[str, Any]:
    return {"name": op.name, "option": op.option, "precondition": sorted(op.precondition),
            "partition": op.partition,
            "outcomes": [{"probability": o.probability, "add": sorted(o.add), "delete": sorted(o.delete),
                          "reward": o.reward} for o in op.outcomes]}


def _operator_from_json(d: dict[str, Any]) -> Operator:
    outcomes = tuple(Outcome(float(o["probability"]), frozenset(o["add"]), frozenset(o["delete"]),
                             float(o["reward"])) for o in d["outcomes"])
    return Operator(d["name"], d["option"], frozenset(d["precondition"]), outcomes, int(d["partition"]))
