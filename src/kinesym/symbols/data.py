"""Option data: (s, o, r, s') samples with initiation labels, their collection and files.

Collection runs episodes of randomly chosen *available* options (weighted by the
domain's :meth:`exploration_weights`, uniform unless the domain documents otherwise).
For every visited start state it also records the initiation labels of *all* options,
the negatives the precondition classifiers need. Episode ``i`` draws all its randomness
from ``SeedSequence(seed, spawn_key=(i,))`` and episodes are concatenated in index
order, so the data set depends only on ``seed`` — never on ``jobs`` or the backend.

Collection takes a domain *object* (:class:`~kinesym.options.OptionDomain`); workers rebuild
it as ``type(domain)(**domain.config())``. Which names denote which domains is the business
of a registry above this layer (:mod:`kinesym.domains`, :mod:`kinesym.pipeline.domains`).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kinesym.errors import DataSetError, InvalidParameterError
from kinesym.io import save_npz
from kinesym.options import OptionDomain, episode_rng
from kinesym.symbols.workers import BACKENDS, WorkerPool, check_backend  # noqa: F401  (BACKENDS re-exported)
from kinesym.types import Transition
from kinesym.validate import (
    LIMITS,
    Array,
    Int,
    ListOf,
    MapOf,
    Opt,
    Schema,
    Str,
    Struct,
    check_allocation,
)
from kinesym.validate.schema import Context

log = logging.getLogger(__name__)
KIND = "option-data"
VERSION = 1


@dataclass(frozen=True, eq=False)
class OptionDataset:
    """N option executions in a domain with n state variables and k options.

    Attributes
    ----------
    domain : str
        Registry name of the domain.
    state_names : tuple of str, length n
    options : tuple of str, length k
    s, s_next : ndarray, shape (N, n)
        States before and after each execution.
    option : ndarray, shape (N,), int
        Index of the executed option.
    reward : ndarray, shape (N,)
    done : ndarray, shape (N,), bool
    available : ndarray, shape (N, k), bool
        Initiation labels of every option at ``s``.
    episode : ndarray, shape (N,), int
    meta : dict
        Seed, domain configuration, collection settings.
    """

    domain: str
    state_names: tuple[str, ...]
    options: tuple[str, ...]
    s: np.ndarray
    option: np.ndarray
    reward: np.ndarray
    s_next: np.ndarray
    done: np.ndarray
    available: np.ndarray
    episode: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n, k = len(self.state_names), len(self.options)
        try:
            s, s_next = np.asarray(self.s, float), np.asarray(self.s_next, float)
            reward = np.asarray(self.reward, float)
        except (TypeError, ValueError):
            raise DataSetError("s, s_next and reward must be numeric arrays") from None
        N = s.shape[0] if s.ndim == 2 else -1
        if s.ndim != 2 or s.shape[1] != n or s_next.shape != s.shape:
            raise DataSetError(f"s {s.shape} and s_next {s_next.shape} must both be (N, {n})")
        arrays = {"option": (N,), "reward": (N,), "done": (N,), "available": (N, k), "episode": (N,)}
        for name, shape in arrays.items():
            if np.shape(getattr(self, name)) != shape:
                raise DataSetError(f"{name} has shape {np.shape(getattr(self, name))}, expected {shape}")
        option = np.asarray(self.option)
        if not np.issubdtype(option.dtype, np.integer) and not (N == 0 and option.size == 0):
            raise DataSetError(f"option indices must be integers, got dtype {option.dtype}")
        if N and (option.min() < 0 or option.max() >= k):
            raise DataSetError(f"option indices must be integers in 0..{k - 1}")
        for flag in ("done", "available"):
            arr = np.asarray(getattr(self, flag))
            if arr.dtype != bool and not (np.issubdtype(arr.dtype, np.number) and np.isin(arr, (0, 1)).all()):
                raise DataSetError(f"{flag} must be boolean (or 0/1), got dtype {arr.dtype}")
        for name, arr in (("s", s), ("s_next", s_next), ("reward", reward)):
            if not np.all(np.isfinite(arr)):
                row = int(np.flatnonzero(~np.isfinite(arr.reshape(N, -1)).all(axis=1))[0])
                raise DataSetError(f"{name} holds NaN or inf (first at sample {row})")
        episode = np.asarray(self.episode)
        if episode.dtype.kind not in "iu" and not (episode.dtype.kind == "f" and np.isfinite(episode).all()
                                                   and (episode == np.round(episode)).all()):
            raise DataSetError(f"episode ids must be finite integers, got dtype {episode.dtype}")

        def fail(name: str, reason: str) -> None:
            raise DataSetError(f"{name}: {reason}")

        check_consistency(option.astype(np.int64), np.asarray(self.available, bool),
                          episode.astype(np.int64), fail)
        object.__setattr__(self, "s", s)
        object.__setattr__(self, "s_next", s_next)
        object.__setattr__(self, "reward", reward)
        object.__setattr__(self, "option", option.astype(np.int64))
        object.__setattr__(self, "done", np.asarray(self.done, bool))
        object.__setattr__(self, "available", np.asarray(self.available, bool))
        object.__setattr__(self, "episode", np.asarray(self.episode, np.int64))
        object.__setattr__(self, "state_names", tuple(self.state_names))
        object.__setattr__(self, "options", tuple(self.options))

    def __len__(self) -> int:
        return int(self.s.shape[0])

    def transition(self, i: int) -> Transition:
        """Sample ``i`` as a :class:`~kinesym.types.Transition`."""
        return Transition(self.s[i], self.options[int(self.option[i])], float(self.reward[i]),
                          self.s_next[i], bool(self.done[i]))

    def subset(self, n: int) -> OptionDataset:
        """The first ``n`` samples."""
        sl = slice(0, int(n))
        return OptionDataset(self.domain, self.state_names, self.options, self.s[sl], self.option[sl],
                             self.reward[sl], self.s_next[sl], self.done[sl], self.available[sl],
                             self.episode[sl], {**self.meta, "n_samples": int(min(n, len(self)))})

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the data set as a versioned ``.npz`` with JSON metadata (atomic)."""
        arrays = {"s": self.s, "option": self.option, "reward": self.reward, "s_next": self.s_next,
                  "done": self.done, "available": self.available, "episode": self.episode}
        meta = {"domain": self.domain, "state_names": list(self.state_names),
                "options": list(self.options), **self.meta}
        save_npz(path, KIND, arrays, meta, version=VERSION)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> OptionDataset:
        """Read a data set written by :meth:`save`, checked against :data:`SCHEMA`.

        Raises
        ------
        ModelFileError
            Missing, truncated, foreign or other-version file.
        DataSetError
            Well-formed file whose contents break the schema (types, shapes, NaN, an
            option index out of range, decreasing episode ids, an executed option marked
            unavailable), naming the file and the field.
        """
        arrays, meta, _ = SCHEMA.load(path)
        extra = {k: v for k, v in meta.items() if k not in ("domain", "state_names", "options")}
        return cls(meta["domain"], tuple(meta["state_names"]), tuple(meta["options"]), arrays["s"],
                   arrays["option"], arrays["reward"], arrays["s_next"], arrays["done"],
                   arrays["available"], arrays["episode"], extra)


def check_consistency(option: np.ndarray, available: np.ndarray, episode: np.ndarray,
                      fail: Callable[[str, str], None]) -> None:
    """Cross-array invariants of option data, reported through ``fail(field, reason)``.

    Episode ids are non-decreasing (episodes are stored in order), and the option executed
    at a sample is one the same sample's initiation labels mark available.
    """
    if episode.size and (np.diff(episode) < 0).any():
        i = int(np.argmax(np.diff(episode) < 0)) + 1
        fail("episode", f"episode ids must be non-decreasing; sample {i} goes back from "
                        f"{episode[i - 1]} to {episode[i]}")
    if option.size:
        executed = available[np.arange(option.shape[0]), option]
        if not executed.all():
            i = int(np.argmin(executed))
            fail("available", f"sample {i} executed option {int(option[i])} where the same sample "
                              "marks it unavailable")


def _check_schema_consistency(arrays: dict[str, np.ndarray], meta: dict[str, Any], ctx: Context) -> None:
    check_consistency(arrays["option"].astype(np.int64), arrays["available"].astype(bool),
                      arrays["episode"], ctx.fail)


#: What an ``option-data`` file holds; ``OptionDataset.load`` goes through it.
SCHEMA = Schema(
    kind=KIND,
    versions=(VERSION,),
    error=DataSetError,
    meta=Struct({
        "domain": Str(nonempty=True),
        "state_names": ListOf(Str(nonempty=True), min_len=1, unique=True, bind="n"),
        "options": ListOf(Str(nonempty=True), min_len=1, unique=True, bind="k"),
        "seed": Opt(Int(ge=0)),
        "n_samples": Opt(Int(ge=0)),
        "n_episodes": Opt(Int(ge=0)),
        "episode_length": Opt(Int(ge=1)),
        "config": Opt(MapOf()),
    }),
    arrays={
        "s": Array("real", shape=("N", "n")),
        "option": Array("integer", shape=("N",), index_of="k"),
        "reward": Array("real", shape=("N",)),
        "s_next": Array("real", shape=("N", "n")),
        "done": Array("flag", shape=("N",)),
        "available": Array("flag", shape=("N", "k")),
        "episode": Array("integer", shape=("N",), ge=0),
    },
    checks=(_check_schema_consistency,),
)


def check_dataset_domain(data: OptionDataset, domain: OptionDomain) -> None:
    """Raise DataSetError unless ``data`` was collected in a domain like ``domain``.

    Same registry name, same options and same state variables, in order.
    """
    if data.domain != domain.name:
        raise DataSetError(f"data set is from domain {data.domain!r}, not {domain.name!r}")
    if data.options != domain.options or data.state_names != domain.state_names:
        raise DataSetError(f"data set's options or state variables differ from domain {domain.name!r}'s")


def _episode(domain: OptionDomain, seed: int, index: int, length: int) -> dict[str, np.ndarray]:
    """Run episode ``index`` of a collection; returns its arrays."""
    seq = np.random.SeedSequence(seed, spawn_key=(index,))
    env_seed, policy_seed = seq.spawn(2)
    rng = episode_rng(policy_seed)
    s = domain.reset(env_seed)
    rows: dict[str, list[Any]] = {k: [] for k in ("s", "option", "reward", "s_next", "done", "available")}
    choices = range(domain.n_options)
    for _ in range(length):
        avail = domain.available(s)
        if not avail.any():
            break
        weights = domain.exploration_weights(s, avail)
        if not any(w > 0 for w in weights):  # the exploration policy ends the episode (nothing new to try)
            break
        k = rng.choices(choices, weights=weights)[0]
        s_next, reward, done, _ = domain.step(k)
        for key, value in (("s", s), ("option", k), ("reward", reward), ("s_next", s_next),
                           ("done", done), ("available", avail)):
            rows[key].append(value)
        s = s_next
        if done:
            break
    n = len(rows["option"])
    out = {k: np.asarray(v) for k, v in rows.items()}
    if n == 0:
        out = {"s": np.zeros((0, domain.n_state)), "s_next": np.zeros((0, domain.n_state)),
               "option": np.zeros(0, np.int64), "reward": np.zeros(0), "done": np.zeros(0, bool),
               "available": np.zeros((0, domain.n_options), bool)}
    out["episode"] = np.full(n, index, np.int64)
    return out


def collect(
    domain: OptionDomain,
    n_samples: int,
    seed: int = 0,
    jobs: int = 1,
    *,
    episode_length: int | None = None,
    backend: str = "loky",
    address: str | None = None,
    on_progress: Callable[[int, int], None] | None = None,
    on_episode: Callable[[int, str], None] | None = None,
) -> OptionDataset:
    """Collect ``n_samples`` option executions by random exploration.

    Parameters
    ----------
    domain : OptionDomain
        The domain (only its class, name and :meth:`config` are used; workers rebuild it
        as ``type(domain)(**domain.config())``).
    n_samples : int
        Number of (s, o, r, s') samples, >= 1.
    seed : int
        The data set is a deterministic function of ``seed`` (and the domain).
    jobs : int
        Persistent workers (:class:`~kinesym.symbols.workers.WorkerPool`: each holds one
        domain, one simulator world, for the whole run); ``-1`` uses every core. Does not
        change the result: the saved file is the same bytes for any ``jobs`` and backend.
    episode_length : int, optional
        Options per episode (default: the domain's ``episode_length``).
    backend : {"loky", "threading", "sequential", "ray"}
        Where the workers run; ``"ray"`` uses Ray actors (``pip install kinesym[ray]``): on the
        Ray this process is already connected to, on the cluster at ``address``, or else on a
        local Ray started (and stopped) for the run.
    address : str, optional
        ``"auto"`` or ``"HOST:PORT"`` of a running Ray cluster (backend ``"ray"`` only).
    on_progress : callable(done, total), optional
        Called as each episode comes back (samples finished so far, at most ``total``).
    on_episode : callable(index, worker), optional
        Called as each episode comes back, with where it ran (``"local"``, ``"pid:…"``,
        ``"node:…"``).

    Raises
    ------
    DataSetError
        A batch of episodes gave no sample at all (the domain offers no option).
    ClusterError
        The Ray cluster at ``address`` cannot be reached.
    """
    if not isinstance(domain, OptionDomain):
        raise InvalidParameterError(f"domain must be an OptionDomain (build one with make_domain), "
                                    f"got {type(domain).__name__}")
    env = domain
    for name, value in (("n_samples", n_samples), ("seed", seed), ("jobs", jobs)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise InvalidParameterError(f"{name} must be an integer, got {value!r}")
    if int(seed) < 0:
        raise InvalidParameterError(f"seed must be >= 0, got {seed}")
    n_samples = int(n_samples)
    if int(n_samples) < 1:
        raise InvalidParameterError(f"n_samples must be >= 1, got {n_samples}")
    if n_samples > LIMITS.max_samples:
        raise InvalidParameterError(f"n_samples must be <= {LIMITS.max_samples}, got {n_samples}")
    # s and s_next, plus their copies while the episodes are concatenated
    check_allocation("the data set", (4, n_samples, env.n_state + env.n_options))
    if int(jobs) == 0 or int(jobs) < -1:
        raise InvalidParameterError(f"jobs must be >= 1 or -1, got {jobs}")
    length = int(env.episode_length if episode_length is None else episode_length)
    if length < 1:
        raise InvalidParameterError(f"episode_length must be >= 1, got {episode_length}")
    check_backend(backend, address)
    n_workers = (os.cpu_count() or 1) if int(jobs) == -1 else int(jobs)
    with WorkerPool(env, n_workers, backend, address=address) as pool:
        # the first episodes by index that give n_samples; which these are does not depend on the workers
        give_up = max(n_workers, -(-n_samples // length))
        parts = pool.run_prefix(_episode, int(seed), length, n_samples, give_up_after=give_up,
                                on_episode=on_episode, on_progress=on_progress)
    if not parts:
        raise DataSetError(f"the first {give_up} episodes of {env.name} gave no sample: no option is available "
                           "from its start states")
    cat = {k: np.concatenate([p[k] for p in parts])[:n_samples] for k in parts[0]}
    meta = {"seed": int(seed), "n_samples": int(n_samples), "episode_length": length,
            "config": env.config(), "n_episodes": int(cat["episode"].max() + 1)}
    log.info("collected %d samples in %d episodes of %s", n_samples, meta["n_episodes"], env.name)
    return OptionDataset(env.name, env.state_names, env.options, cat["s"], cat["option"], cat["reward"],
                         cat["s_next"], cat["done"], cat["available"], cat["episode"], meta)
