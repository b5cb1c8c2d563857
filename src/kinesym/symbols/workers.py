"""Persistent collection workers: each holds one domain (one simulator world) for the whole run.

A :class:`WorkerPool` runs *episodes by index*: ``episode_fn(domain, seed, index, length)`` is
a pure function of ``(seed, index)`` and the domain's configuration, so which worker runs an
episode, and after which other episodes, does not change its data. Every episode runs with
one BLAS thread (:func:`kinesym.blas.single_threaded_blas`) wherever it runs, so its arithmetic
is the same here and in the worker processes. The
domain itself must not carry anything from one episode into the next (the collaborative scene
restarts its partner's update phase at every reset for this). The pool hands out one
episode at a time to whichever worker is free (no fixed split, so one long episode does not
leave the other worker idle) and returns the results in index order. A collection
(:meth:`WorkerPool.run_prefix`) has no rounds: the workers never wait for each other, and the
episodes kept are the first ones by index that give the samples asked for.

Backends:

* ``"sequential"`` (or one worker): in this process, on the caller's domain object;
* ``"loky"`` / ``"threading"``: loky's reusable worker processes (threads of a pool); each builds the domain
  once, as ``type(domain)(**domain.config())``, keyed by :func:`domain_token`, and reuses it
  (and its world) for every later episode of the run — and of later runs with the same
  domain, while loky keeps the process alive;
* ``"ray"``: one Ray actor per worker holds the domain for the pool's lifetime. With
  ``address`` (``"auto"`` or ``"HOST:PORT"``) the pool connects to an existing cluster
  (``ray start --head`` …) instead of starting a local Ray; actors spread over its nodes.
"""

from __future__ import annotations

import hashlib
import json
import os
import threading
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from kinesym.blas import single_threaded_blas
from kinesym.errors import DependencyError, InvalidParameterError, KinesymError

BACKENDS = ("loky", "threading", "sequential", "ray")

#: ``episode_fn(domain, seed, index, length) -> arrays of the episode``.
EpisodeFn = Callable[[Any, int, int, int], dict[str, np.ndarray]]
#: ``on_episode(index, worker)``: called (in the caller's process) as each episode comes back;
#: ``worker`` names where it ran (``"local"``, ``"pid:<n>"``, ``"node:<ray node id>"``).
OnEpisode = Callable[[int, str], None]

_CACHE = threading.local()


class ClusterError(KinesymError):
    """The Ray cluster named by ``address`` could not be reached."""


def domain_token(domain: Any) -> str:
    """A digest of the domain's class, name and :meth:`config`: equal tokens, interchangeable domains."""
    cls = type(domain)
    text = json.dumps([cls.__module__, cls.__qualname__, domain.name, domain.config()], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _cached_domain(token: str, cls: type, config: dict[str, Any]) -> Any:
    """The domain this worker holds for ``token`` (one at a time), built on first use."""
    held = getattr(_CACHE, "held", None)
    if held is None or held[0] != token:
        if held is not None and hasattr(held[1], "close"):
            held[1].close()
        _CACHE.held = (token, cls(**config))
    return _CACHE.held[1]


def _run_cached(episode_fn: EpisodeFn, token: str, cls: type, config: dict[str, Any], seed: int, index: int,
                length: int) -> tuple[dict[str, np.ndarray], str]:
    """One episode in a worker process (thread), on the worker's persistent domain."""
    return _one_episode(episode_fn, _cached_domain(token, cls, config), seed, index, length), f"pid:{os.getpid()}"


def _one_episode(episode_fn: EpisodeFn, domain: Any, seed: int, index: int, length: int) -> dict[str, np.ndarray]:
    with single_threaded_blas():
        return episode_fn(domain, seed, index, length)


class _RayWorker:
    """A Ray actor holding one domain for the pool's lifetime."""

    def __init__(self, cls: type, config: dict[str, Any], episode_fn: EpisodeFn) -> None:
        import ray

        self.domain, self.episode_fn = cls(**config), episode_fn
        self.node = ray.get_runtime_context().get_node_id()

    def run(self, seed: int, index: int, length: int) -> tuple[dict[str, np.ndarray], str]:
        return _one_episode(self.episode_fn, self.domain, seed, index, length), f"node:{self.node}"

    def close(self) -> None:
        if hasattr(self.domain, "close"):
            self.domain.close()


def check_backend(backend: str, address: str | None) -> None:
    """InvalidParameterError for an unknown backend or an ``address`` without the Ray backend."""
    if backend not in BACKENDS:
        raise InvalidParameterError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if address is not None:
        if backend != "ray":
            raise InvalidParameterError(f"address {address!r} needs backend 'ray', got {backend!r}")
        if not isinstance(address, str) or not (address == "auto" or _host_port(address)):
            raise InvalidParameterError(f"address must be 'auto' or HOST:PORT, got {address!r}")


def _check_reachable(address: str, timeout_s: float = 5.0) -> None:
    """ClusterError unless something accepts TCP connections at ``HOST:PORT``."""
    import socket

    host, _, port = address.rpartition(":")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout_s):
            pass
    except OSError as exc:
        raise ClusterError(f"no Ray cluster at {address}: {exc.strerror or exc}") from None


def _host_port(address: str) -> bool:
    host, sep, port = address.rpartition(":")
    return bool(sep and host and port.isdigit() and 0 < int(port) < 65536)


class WorkerPool:
    """``n_workers`` persistent workers running episodes of one domain (module docstring).

    Parameters
    ----------
    domain : OptionDomain
        Runs the episodes itself when local; workers build their own copy, once, as
        ``type(domain)(**domain.config())``.
    n_workers : int
        Workers, >= 1.
    backend : {"loky", "threading", "sequential", "ray"}
    address : str, optional
        Ray only: ``"auto"`` or ``"HOST:PORT"`` of a running cluster.

    Use as a context manager; :meth:`run` may be called any number of times in between.
    """

    def __init__(self, domain: Any, n_workers: int, backend: str = "loky", *, address: str | None = None) -> None:
        check_backend(backend, address)
        if isinstance(n_workers, bool) or not isinstance(n_workers, int | np.integer) or n_workers < 1:
            raise InvalidParameterError(f"n_workers must be an integer >= 1, got {n_workers!r}")
        self.domain, self.n_workers, self.backend, self.address = domain, int(n_workers), backend, address
        self.local = backend == "sequential" or (self.n_workers == 1 and backend != "ray")
        self._token = domain_token(domain)
        self._recipe = (type(domain), domain.config())
        self._actors: list[Any] = []
        self._started_ray = False

    # --- lifetime ------------------------------------------------------------------------
    def __enter__(self) -> WorkerPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """End the Ray actors (and the local Ray this pool started); loky's workers stay reusable."""
        if self._actors:
            import ray

            for actor in self._actors:
                try:
                    ray.get(actor.close.remote())
                except Exception:  # noqa: BLE001 - an actor that died has nothing to close
                    pass
                ray.kill(actor)
            self._actors = []
        if self._started_ray:
            import ray

            ray.shutdown()
            self._started_ray = False

    def _ray_actors(self, episode_fn: EpisodeFn) -> list[Any]:
        if self._actors:
            return self._actors
        try:
            import ray
        except ImportError:
            raise DependencyError("backend 'ray' needs the [ray] extra: pip install 'kinesym[ray]'") from None
        if not ray.is_initialized():
            try:
                if self.address is None:
                    ray.init(num_cpus=self.n_workers, include_dashboard=False, log_to_driver=False)
                else:
                    if self.address != "auto":
                        _check_reachable(self.address)  # Ray itself retries an unreachable address for minutes
                    ray.init(address=self.address, log_to_driver=False)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise ClusterError(f"cannot connect to the Ray cluster at {self.address!r}: "
                                   f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None
            self._started_ray = True
        remote = ray.remote(num_cpus=1)(_RayWorker)
        self._actors = [remote.remote(*self._recipe, episode_fn) for _ in range(self.n_workers)]
        return self._actors

    # --- work ----------------------------------------------------------------------------
    def run(self, episode_fn: EpisodeFn, seed: int, indices: Sequence[int], length: int,
            on_episode: OnEpisode | None = None) -> list[dict[str, np.ndarray]]:
        """Episodes ``indices`` (each ``episode_fn(domain, seed, i, length)``), in the order given."""
        indices = [int(i) for i in indices]
        queue, by_index = list(indices)[::-1], {}
        with _Dispatch(self, episode_fn, int(seed), int(length)) as work:
            while queue or work.pending:
                while queue and work.pending < self.n_workers:
                    work.submit(queue.pop())
                i, arrays, worker = work.next_done()
                by_index[i] = arrays
                if on_episode is not None:
                    on_episode(i, worker)
        return [by_index[i] for i in indices]

    def run_prefix(self, episode_fn: EpisodeFn, seed: int, length: int, n_samples: int, *,
                   give_up_after: int, on_episode: OnEpisode | None = None,
                   on_progress: Callable[[int, int], None] | None = None) -> list[dict[str, np.ndarray]]:
        """Episodes ``0, 1, …, K−1`` for the smallest ``K`` whose samples (rows of ``"option"``) reach ``n_samples``.

        Which episodes are returned depends only on their indices, so the result is the same for
        any number of workers; the workers never wait for each other: each takes the next index
        as soon as it is free while the samples finished plus those expected of the running
        episodes (their mean length so far) fall short of ``n_samples``. Episodes past ``K`` that
        were started on that estimate are dropped. Returns ``[]`` if the first ``give_up_after``
        episodes gave no sample at all. ``on_progress(samples finished, n_samples)`` follows each episode.
        """
        done: dict[int, dict[str, np.ndarray]] = {}
        finished = next_index = 0

        def prefix() -> tuple[int, int]:
            total = k = 0
            while k in done and total < n_samples:
                total += len(done[k]["option"])
                k += 1
            return total, k

        with _Dispatch(self, episode_fn, int(seed), int(length)) as work:
            while True:
                total, k = prefix()
                if total >= n_samples:
                    return [done[i] for i in range(k)]
                if len(done) >= give_up_after and finished == 0:
                    return []
                mean = finished / len(done) if done and finished else length
                while work.pending < self.n_workers and (finished + work.pending * mean < n_samples
                                                         or work.pending == 0):
                    work.submit(next_index)
                    next_index += 1
                i, arrays, worker = work.next_done()
                done[i] = arrays
                finished += len(arrays["option"])
                if on_episode is not None:
                    on_episode(i, worker)
                if on_progress is not None:
                    on_progress(min(finished, n_samples), n_samples)


class _Dispatch:
    """Episodes handed to a pool's free workers one at a time: :meth:`submit`, then :meth:`next_done`.

    Local: run in :meth:`next_done`, in submission order. loky: the reusable process executor
    (its workers keep their domain, :func:`_cached_domain`). Threading: a thread pool for this
    dispatch. Ray: the pool's actors, one episode each at a time. Leaving the ``with`` block
    drops the episodes still running (cancelled where the backend can).
    """

    def __init__(self, pool: WorkerPool, episode_fn: EpisodeFn, seed: int, length: int) -> None:
        self.pool, self.fn, self.seed, self.length = pool, episode_fn, seed, length
        self._waiting: dict[Any, int] = {}  # future / object ref -> episode index
        self._local: list[int] = []
        self._free: list[Any] = []
        self._busy: dict[Any, Any] = {}  # ray ref -> actor
        self._executor: Any = None
        if pool.local:
            return
        if pool.backend == "ray":
            self._free = list(pool._ray_actors(episode_fn))
        elif pool.backend == "threading":
            from concurrent.futures import ThreadPoolExecutor

            self._executor = ThreadPoolExecutor(max_workers=pool.n_workers)
        else:
            from joblib.executor import get_memmapping_executor

            # joblib's own reusable loky executor: the one its Parallel uses too (one set of workers)
            self._executor = get_memmapping_executor(pool.n_workers, timeout=300)

    def __enter__(self) -> _Dispatch:
        return self

    def __exit__(self, *exc: object) -> None:
        for handle in self._waiting:
            if self.pool.backend == "ray" and not self.pool.local:
                import ray

                try:
                    ray.cancel(handle)
                except Exception:  # noqa: BLE001 - an actor task that has started runs to its end, unread
                    pass
            else:
                handle.cancel()
        self._waiting.clear()
        if self.pool.backend == "threading" and self._executor is not None:
            self._executor.shutdown(wait=False, cancel_futures=True)

    @property
    def pending(self) -> int:
        """Episodes submitted and not yet returned by :meth:`next_done`."""
        return len(self._local) + len(self._waiting)

    def submit(self, index: int) -> None:
        if self.pool.local:
            self._local.append(index)
        elif self.pool.backend == "ray":
            actor = self._free.pop()
            ref = actor.run.remote(self.seed, index, self.length)
            self._waiting[ref], self._busy[ref] = index, actor
        else:
            future = self._executor.submit(_run_cached, self.fn, self.pool._token, *self.pool._recipe, self.seed,
                                           index, self.length)
            self._waiting[future] = index

    def next_done(self) -> tuple[int, dict[str, np.ndarray], str]:
        """The next finished episode: (index, arrays, worker)."""
        if self.pool.local:
            i = self._local.pop(0)
            return i, _one_episode(self.fn, self.pool.domain, self.seed, i, self.length), "local"
        if self.pool.backend == "ray":
            import ray

            ready, _ = ray.wait(list(self._waiting), num_returns=1)
            ref = ready[0]
            i = self._waiting.pop(ref)
            self._free.append(self._busy.pop(ref))
            arrays, worker = ray.get(ref)
            return i, arrays, worker
        from concurrent.futures import FIRST_COMPLETED, wait

        finished, _ = wait(list(self._waiting), return_when=FIRST_COMPLETED)
        future = min(finished, key=lambda f: self._waiting[f])  # several at once: the lowest index first
        i = self._waiting.pop(future)
        arrays, worker = future.result()
        return i, arrays, worker
