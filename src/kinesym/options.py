"""The option-domain protocol: a gymnasium-like simulator whose actions are options.

This module is the bottom layer of symbol learning: :mod:`kinesym.symbols` and
:mod:`kinesym.planning` see a domain only through :class:`OptionDomain`, so they name no
domain and need no simulator. The toy domains (:mod:`kinesym.domains`) and the
collaborative tabletop (:mod:`kinesym.collab`) implement it; a registry above them (the
CLI's, :mod:`kinesym.pipeline.domains`) turns a name into a domain with
:func:`make_registered`.

An *option* is a temporally extended controller: it runs many primitive steps, may be
unavailable in a state (outside its initiation set) and may end somewhere unexpected.
Symbol learning (:mod:`kinesym.symbols`) only ever sees ``(s, o, r, s')`` samples and the
initiation labels ``available(s)``; it never reads a domain's rules.

Conventions (gymnasium's, adapted to options):

* ``reset(seed) -> s`` starts an episode; every random draw of the episode comes from
  ``seed`` (a Python ``random.Random`` seeded from :class:`numpy.random.SeedSequence`,
  cheap enough for microsecond primitive steps).
* ``step(option) -> (s', reward, done, info)`` runs one option to termination; ``option``
  is a name or an index. Stepping an unavailable option raises :class:`DomainError`;
  call :meth:`available` first.
* States are float64 vectors of length ``len(state_names)``; :meth:`available` and
  :meth:`is_goal` are pure functions of a state vector.
"""

from __future__ import annotations

import random
from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any

import numpy as np

from kinesym.errors import DomainError, InvalidParameterError
from kinesym.validate.params import check_keywords

StepResult = tuple[np.ndarray, float, bool, dict[str, Any]]


def episode_rng(seed: int | np.random.SeedSequence | None) -> random.Random:
    """A fast scalar RNG for one episode, derived deterministically from ``seed``.

    Parameters
    ----------
    seed : int, SeedSequence or None
        ``None`` draws fresh OS entropy (non-reproducible).
    """
    if not (seed is None or isinstance(seed, np.random.SeedSequence)):
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or int(seed) < 0:
            raise DomainError(f"seed must be a non-negative integer or None, got {seed!r}")
        seed = int(seed)
    seq = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return random.Random(int(seq.generate_state(2, dtype=np.uint64)[0]))


class OptionDomain(ABC):
    """Base class of the option simulators (Playroom, Treasure Game, the collaborative tabletop).

    Subclasses set :attr:`name`, :attr:`options` and :attr:`state_names` and implement
    :meth:`_reset`, :meth:`_run_option`, :meth:`available` and :meth:`is_goal`.

    Attributes
    ----------
    name : str
        Registry name (``"playroom"``, ``"treasure"``).
    options : tuple of str
        Option names, in index order.
    state_names : tuple of str
        One name per state variable.
    max_option_steps : int
        Primitive-step cap of one option execution.
    """

    name: str = "option-domain"
    options: tuple[str, ...] = ()
    state_names: tuple[str, ...] = ()
    #: Suggested number of options per data-collection episode.
    episode_length: int = 100

    def __init__(self) -> None:
        self._rng: random.Random = episode_rng(0)
        self._state: np.ndarray | None = None
        self._done = False
        self._option_index = {name: i for i, name in enumerate(self.options)}

    # --- public API -----------------------------------------------------------------
    @property
    def n_state(self) -> int:
        """Number of state variables."""
        return len(self.state_names)

    @property
    def n_options(self) -> int:
        """Number of options."""
        return len(self.options)

    @property
    def state(self) -> np.ndarray:
        """A copy of the current state, shape (n_state,)."""
        if self._state is None:
            raise DomainError(f"{self.name}: call reset() before using the domain")
        return self._state.copy()

    @property
    def done(self) -> bool:
        """Whether the episode has reached the goal."""
        return self._done

    def config(self) -> dict[str, Any]:
        """Keyword arguments that rebuild this domain: ``type(self)(**self.config())``.

        Pure: asking for the configuration never changes the domain or the disk.
        """
        return {}

    def reset(self, seed: int | np.random.SeedSequence | None = None) -> np.ndarray:
        """Start an episode; returns the initial state, shape (n_state,)."""
        self._rng = episode_rng(seed)
        self._state = np.asarray(self._reset(), dtype=float)
        self._done = False
        return self._state.copy()

    def option_index(self, option: str | int) -> int:
        """The index of ``option`` (a name or an index); raises DomainError if unknown."""
        if isinstance(option, (int, np.integer)) and not isinstance(option, bool):
            if 0 <= int(option) < self.n_options:
                return int(option)
            raise DomainError(f"{self.name}: option index {option} out of range 0..{self.n_options - 1}")
        if isinstance(option, str) and option in self._option_index:
            return self._option_index[option]
        raise DomainError(f"{self.name}: unknown option {option!r}; options are {', '.join(self.options)}")

    def step(self, option: str | int) -> StepResult:
        """Run ``option`` to termination from the current state.

        Returns
        -------
        s_next : ndarray, shape (n_state,)
        reward : float
            Sum of the primitive rewards.
        done : bool
            Whether ``s_next`` satisfies the goal.
        info : dict
            ``option`` (name), ``steps`` (primitive steps) and domain-specific entries.

        Raises
        ------
        DomainError
            Unknown option, no reset, episode already done, or option unavailable.
        """
        k = self.option_index(option)
        s = self.state
        if self._done:
            raise DomainError(f"{self.name}: the episode is over; call reset()")
        if not self.available(s)[k]:
            raise DomainError(f"{self.name}: option {self.options[k]!r} is not available in this state")
        reward, steps, info = self._run_option(k)
        self._state = np.asarray(self._state, dtype=float)
        self._done = bool(self.is_goal(self._state))
        info = {"option": self.options[k], "steps": steps, **info}
        return self._state.copy(), float(reward), self._done, info

    def check_state(self, s: np.ndarray) -> np.ndarray:
        """``s`` as a finite float vector of the right length, else DomainError."""
        try:
            arr = np.asarray(s, dtype=float)
        except (TypeError, ValueError):
            raise DomainError(f"{self.name}: state must be a numeric vector, got {type(s).__name__}") from None
        if arr.shape != (self.n_state,):
            raise DomainError(f"{self.name}: state must have shape ({self.n_state},), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise DomainError(f"{self.name}: state holds NaN or inf")
        return arr

    @abstractmethod
    def available(self, s: np.ndarray | None = None) -> np.ndarray:
        """Initiation labels: bool array (n_options,), True where the option can run in ``s``.

        ``s`` defaults to the current state.
        """

    def exploration_weights(self, s: np.ndarray, available: np.ndarray) -> list[float]:
        """Relative probabilities of the options for random data collection in ``s``.

        Uniform over the available options; a domain may document a different
        exploration policy (it shapes only which data are collected, not the learner).
        All-zero weights end the collection episode.
        """
        return [1.0 if a else 0.0 for a in available]

    @abstractmethod
    def is_goal(self, s: np.ndarray | None = None) -> bool:
        """Whether ``s`` (default: the current state) satisfies the task's goal."""

    # --- subclass hooks -------------------------------------------------------------
    @abstractmethod
    def _reset(self) -> np.ndarray:
        """Sample an initial state with ``self._rng`` and store the simulator's internals."""

    @abstractmethod
    def _run_option(self, k: int) -> tuple[float, int, dict[str, Any]]:
        """Execute option ``k`` (known to be available); update ``self._state``.

        Returns ``(reward, primitive_steps, info)``.
        """


def make_registered(registry: Mapping[str, type[OptionDomain]], name: str, kwargs: Mapping[str, Any]) -> OptionDomain:
    """Build the domain registered as ``name`` in ``registry`` with keyword arguments ``kwargs``.

    Raises
    ------
    DomainError
        If ``name`` is not registered.
    InvalidParameterError
        On a keyword the domain does not take, or a value of the wrong type.
    """
    if not isinstance(name, str):
        raise InvalidParameterError(f"make_domain: the domain name must be a string, got {type(name).__name__} "
                                    f"{name!r}"[:200])
    try:
        cls = registry[name]
    except KeyError:
        raise DomainError(f"unknown domain {name!r}; known domains: {', '.join(sorted(registry))}") from None
    return cls(**check_keywords(cls, kwargs, where=f"make_domain({name!r})"))
