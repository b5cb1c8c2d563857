"""Benchmark: ProMP conditioning on a busy machine, kinesym vs movement_primitives in one run.

Two CPU-bound processes (pure-Python loops, one per core of a 2-core machine) run for the
whole measurement. BLAS keeps its default thread count (no ``OPENBLAS_NUM_THREADS``): the
point is that kinesym stays fast *by default*, because it limits BLAS to one thread for
its small matrices (:mod:`kinesym.blas`). Measured, interleaved in rounds so both libraries
see the same load:

- ``kinesym``: ``ProMP.condition`` on the 9 object dims at phase 0 (16 DOF, K = 10);
- ``kinesym_unlimited``: the same with the thread limit switched off (what it cost before);
- ``movement_primitives``: ``ProMP.condition_position`` on the same observation (1e6
  variance on the joint dims, as it conditions on all dims at once).

Times are medians over rounds of the per-call mean. Prints ONE JSON line with the ratio
``condition_speedup = movement_primitives / kinesym`` (target >= 3).

    .venv/bin/python benchmarks/load_bench.py [--rounds 15] [--calls 40] [--load 2]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import time
from collections.abc import Callable

import numpy as np
from movement_primitives.promp import ProMP as PeerProMP

from kinesym import blas
from kinesym.promp import ProMP
from kinesym.promp.synthetic import reach_demos

K = 10
NOISE = 1e-6
N_OBJ = 9


def burn(stop: mp.synchronize.Event) -> None:
    """A CPU-bound loop until ``stop`` is set (the load)."""
    x = 0
    while not stop.is_set():
        for i in range(100_000):
            x ^= i


def per_call(fn: Callable[[], object], calls: int) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - start) / calls


def peer_condition(model: PeerProMP, state: np.ndarray) -> PeerProMP:
    y = np.zeros(model.n_dims)
    y[:N_OBJ] = state
    cov = np.diag(np.r_[np.full(N_OBJ, NOISE), np.full(model.n_dims - N_OBJ, 1e6)])
    return model.condition_position(y, cov, t=0.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=15)
    parser.add_argument("--calls", type=int, default=40)
    parser.add_argument("--load", type=int, default=2, help="CPU-bound processes (default 2)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    demos = reach_demos(18, steps=(80, 130), seed=args.seed)
    ours = ProMP(K).fit(demos)
    arrays = [d.as_array() for d in demos]
    peer = PeerProMP(arrays[0].shape[1], K)
    peer.imitate([np.linspace(0.0, 1.0, a.shape[0]) for a in arrays], arrays)
    state = demos[0].object_state if demos[0].object_state.ndim == 1 else demos[0].object_state[0]

    def ours_call() -> object:
        return ours.condition(range(N_OBJ), state, 0.0, noise=NOISE)

    def unlimited_call() -> object:
        saved, blas._libs = blas._libs, []  # no libraries to limit: BLAS default threads
        try:
            return ours_call()
        finally:
            blas._libs = saved

    cases = {"kinesym": ours_call, "kinesym_unlimited": unlimited_call,
             "movement_primitives": lambda: peer_condition(peer, state)}
    for fn in cases.values():  # warm up (imports, caches)
        per_call(fn, 5)

    stop = mp.Event()
    workers = [mp.Process(target=burn, args=(stop,), daemon=True) for _ in range(args.load)]
    for w in workers:
        w.start()
    time.sleep(0.5)  # let the load settle
    times: dict[str, list[float]] = {name: [] for name in cases}
    try:
        for _ in range(args.rounds):
            for name, fn in cases.items():
                times[name].append(per_call(fn, args.calls))
    finally:
        stop.set()
        for w in workers:
            w.join(timeout=5)
    med = {name: float(np.median(v)) for name, v in times.items()}
    print(json.dumps({
        "benchmark": "load",
        "load_processes": args.load,
        "cpu_count": os.cpu_count(),
        "blas_threads_default": [lib.num_threads for lib in blas._blas_libraries()],
        "rounds": args.rounds,
        "calls_per_round": args.calls,
        "condition_1_phase_ms": {name: 1e3 * v for name, v in med.items()},
        "ratios": {
            "condition_speedup": med["movement_primitives"] / med["kinesym"],
            "thread_limit_speedup": med["kinesym_unlimited"] / med["kinesym"],
        },
        "target": {"condition_speedup_min": 3.0},
    }))


if __name__ == "__main__":
    main()
