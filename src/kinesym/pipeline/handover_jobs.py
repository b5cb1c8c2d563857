"""The directions of ``kinesym handover`` in worker processes, one direction each.

Each direction (teaching and every trial) runs in a world of its own
(:func:`~kinesym.pipeline.handover_run.run_direction`), so where it runs does not change its
results: ``jobs=1`` runs them one after the other in this process, ``jobs >= 2`` in separate
processes (``spawn``: a fresh interpreter, no simulator state inherited) at the same time.
A worker reports progress and its :class:`~kinesym.pipeline.handover_run.DirectionRun`
through a queue; an exception in a worker is raised here.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue as queue_mod
from pathlib import Path
from typing import TYPE_CHECKING

from kinesym.errors import InvalidParameterError, SimulationError

if TYPE_CHECKING:
    from kinesym.pipeline.handover_run import DirectionRun, HandoverConfig, Progress


def _worker(cfg: HandoverConfig, direction: str, out: Path, record: bool, use_cache: bool,
            messages: mp.Queue) -> None:
    from kinesym.pipeline.handover_run import run_direction

    try:
        run = run_direction(cfg, direction, out, record=record, use_cache=use_cache,
                            progress=lambda stage, done, total: messages.put(("progress", stage, done, total)))
        messages.put(("done", direction, run))
    except BaseException as exc:  # noqa: BLE001 - every failure goes back to the parent
        messages.put(("error", direction, exc))


def run_directions(cfg: HandoverConfig, out: Path, progress: Progress | None = None, *,
                   jobs: int = 1, use_cache: bool = True) -> list[DirectionRun]:
    """:func:`run_direction` for each of ``cfg.directions`` (in that order), on up to ``jobs`` processes."""
    from kinesym.pipeline.handover_run import run_direction

    if isinstance(jobs, bool) or not isinstance(jobs, int) or not (jobs >= 1 or jobs == -1):
        raise InvalidParameterError(f"jobs must be >= 1 or -1 (every core), got {jobs!r}")
    n = min(len(cfg.directions), (os.cpu_count() or 1) if jobs == -1 else jobs)
    first = cfg.directions[0]
    if n <= 1:
        return [run_direction(cfg, d, out, record=d == first, progress=progress, use_cache=use_cache)
                for d in cfg.directions]
    ctx = mp.get_context("spawn")
    messages = ctx.Queue()
    procs = {d: ctx.Process(target=_worker, args=(cfg, d, out, d == first, use_cache, messages), daemon=True)
             for d in cfg.directions}
    runs: dict[str, DirectionRun] = {}
    try:
        for proc in procs.values():
            proc.start()
        while len(runs) < len(procs):
            try:
                kind, *rest = messages.get(timeout=1.0)
            except queue_mod.Empty:
                dead = [d for d, proc in procs.items() if d not in runs and not proc.is_alive()]
                if dead:
                    raise SimulationError(f"the {dead[0]} handover worker died (exit code "
                                          f"{procs[dead[0]].exitcode})") from None
                continue
            if kind == "progress" and progress is not None:
                progress(*rest)
            elif kind == "done":
                runs[rest[0]] = rest[1]
            elif kind == "error":
                raise rest[1]
    finally:
        for proc in procs.values():
            if proc.is_alive():
                proc.terminate()
            proc.join(timeout=5.0)
    return [runs[d] for d in cfg.directions]


__all__ = ["run_directions"]
