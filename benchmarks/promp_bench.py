"""Benchmark: kinesym.promp vs movement_primitives 0.9.1 (DFKI), side by side in one process.

Synthetic reach-to-grasp data (``kinesym.promp.synthetic.reach_demos``): 18 demos, ragged
80–130 steps, 16 DOF (9 constant object dims + 7 joints that are a nonlinear function of the
object), K = 10 basis functions for both libraries. Measured:

- fit time (ours ``ProMP.fit``; theirs ``ProMP.imitate``, EM),
- conditioning on the 9 object dims at 1 and at 100 phases (theirs: ``condition_position``
  with a 1e6 variance on the joint dims, since it can only condition on all dims; 100 phases
  = 100 sequential calls, as its ``via_points`` does),
- repeated conditioning as a skill does it: the same dims, phase and noise, a new object
  state each call (ours hits the factor cache of :mod:`kinesym.promp.update_cache`; the
  first call, which fills it, is reported too), quiet and with two CPU-bound processes
  running beside it (interleaved rounds, medians; both libraries see the same load),
- peak traced memory (tracemalloc) of fitting demos of T = 300 steps,
- leave-one-out joint RMSE and ±2σ coverage of the held-out joints, object observed at
  phase 0 with noise variance 1e-6 (same observation for both), plus our other modes.

BLAS is pinned to one thread for both libraries (the machine is shared; multi-threaded BLAS on
these small matrices is slower under contention). Prints ONE JSON line.

    .venv/bin/python benchmarks/promp_bench.py [--folds 18] [--seed 0] [--quick] [--load 2]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import multiprocessing as mp  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402
from collections.abc import Callable  # noqa: E402

import numpy as np  # noqa: E402
from load_bench import burn  # noqa: E402
from movement_primitives.promp import ProMP as PeerProMP  # noqa: E402

from kinesym.promp import ProMP  # noqa: E402
from kinesym.promp.synthetic import reach_demos  # noqa: E402

K = 10
NOISE = 1e-6
N_OBJ = 9


def best_time(fn: Callable[[], object], repeats: int, number: int = 1) -> float:
    """Best-of-``repeats`` seconds per call (the least-disturbed run on a noisy machine)."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - start) / number)
    return float(best)


def timed_for(fn: Callable[[], object], seconds: float) -> tuple[float, float]:
    """(wall, CPU) seconds per call of ``fn`` called until ``seconds`` of wall time have passed.

    Equal wall-time budgets make a fast and a slow call suffer the same share of preemption
    on a loaded machine (a fixed call count would leave a fast batch inside one time slice).
    """
    n, start, cpu = 0, time.perf_counter(), time.process_time()
    while True:
        for _ in range(10):
            fn()
        n += 10
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return elapsed / n, (time.process_time() - cpu) / n


def repeated_condition(ours: ProMP, peer: PeerProMP, states: list[np.ndarray], *, rounds: int,
                       seconds: float, load: int) -> dict[str, dict[str, float]]:
    """Per-call wall and CPU seconds (medians over interleaved rounds), a new state each call.

    ``load`` CPU-bound processes run during the measurement (0: quiet). Ours: ``cached`` (the
    same dims/phase/noise as the call before) and ``first`` (the cache emptied before each call).
    """
    cycle = iter(np.resize(np.arange(len(states)), 10**7))

    def cached() -> object:
        return ours.condition(range(N_OBJ), states[next(cycle)], 0.0, noise=NOISE)

    def first() -> object:
        ours.__dict__.pop("_update_cache", None)
        return cached()

    cases = {"kinesym_cached": cached, "kinesym_first": first,
             "movement_primitives": lambda: peer_condition(peer, states[next(cycle)], np.zeros(1))}
    stop = mp.Event()
    workers = [mp.Process(target=burn, args=(stop,), daemon=True) for _ in range(load)]
    for w in workers:
        w.start()
    if workers:
        time.sleep(0.5)  # let the load settle
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in cases}
    try:
        for _ in range(rounds):
            for name, fn in cases.items():
                times[name].append(timed_for(fn, seconds))
    finally:
        stop.set()
        for w in workers:
            w.join(timeout=5)
    return {name: {"wall": float(np.median([w for w, _ in v])), "cpu": float(np.median([c for _, c in v]))}
            for name, v in times.items()}


def peak_mb(fn: Callable[[], object]) -> float:
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def peer_fit(arrays: list[np.ndarray]) -> PeerProMP:
    model = PeerProMP(arrays[0].shape[1], K)
    # fresh time arrays: imitate() normalizes them in place
    model.imitate([np.linspace(0.0, 1.0, a.shape[0]) for a in arrays], arrays)
    return model


def peer_condition(model: PeerProMP, state: np.ndarray, phases: np.ndarray) -> PeerProMP:
    y = np.zeros(model.n_dims)
    y[:N_OBJ] = state
    cov = np.diag(np.r_[np.full(N_OBJ, NOISE), np.full(model.n_dims - N_OBJ, 1e6)])
    for z in phases:
        model = model.condition_position(y, cov, t=float(z))
    return model


def scores(errors: list[np.ndarray], stds: list[np.ndarray]) -> dict[str, float]:
    e, s = np.concatenate(errors), np.concatenate(stds)
    nll = 0.5 * (e / s) ** 2 + np.log(s) + 0.5 * np.log(2 * np.pi)
    return {"joint_rmse_rad": float(np.sqrt(np.mean(e**2))), "coverage_2sigma": float(np.mean(np.abs(e) <= 2 * s)),
            "nll_nats": float(np.mean(nll))}


def _our_posteriors(train: list, held) -> dict[str, ProMP]:
    model = ProMP(K).fit(train)
    return {
        "phase0": model.condition(range(N_OBJ), held.object_state, 0.0, noise=NOISE),
        "phases100": model.condition(range(N_OBJ), held.object_state, np.linspace(0, 1, 100), noise=NOISE),
        "context": model.condition_context(held.object_state, noise=NOISE),
    }


def leave_one_out(demos: list, folds: list[int], *, with_peer: bool) -> dict[str, dict[str, float]]:
    """Hold out each demo in ``folds``, fit on the rest, predict its joints from its object."""
    names = ["phase0", "phases100", "context"] + (["peer", "peer_with_variance"] if with_peer else [])
    acc: dict[str, tuple[list, list]] = {k: ([], []) for k in names}
    for i in folds:
        train = [d for j, d in enumerate(demos) if j != i]
        held = demos[i]
        z = (held.t - held.t[0]) / held.duration
        for name, post in _our_posteriors(train, held).items():
            acc[name][0].append((held.joints - post.mean_trajectory(z)[:, N_OBJ:]).ravel())
            acc[name][1].append(post.std_trajectory(z)[:, N_OBJ:].ravel())
        if not with_peer:
            continue
        fitted = peer_fit([d.as_array() for d in train])
        peer = peer_condition(fitted, held.object_state, np.zeros(1))
        err = (held.joints - peer.mean_trajectory(z.copy())[:, N_OBJ:]).ravel()
        var = peer.var_trajectory(z.copy())[:, N_OBJ:].ravel()
        acc["peer"][0].append(err)
        acc["peer"][1].append(np.sqrt(np.maximum(var, 1e-300)))
        acc["peer_with_variance"][0].append(err)
        acc["peer_with_variance"][1].append(np.sqrt(var + fitted.variance))
    return {k: scores(*v) for k, v in acc.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--folds", type=int, default=18, help="held-out demos for the peer (ours: all 18)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (smoke test)")
    parser.add_argument("--load", type=int, default=2, help="CPU-bound processes of the loaded run (default 2)")
    args = parser.parse_args()
    reps = 2 if args.quick else 5
    demos = reach_demos(18, steps=(80, 130), seed=args.seed)
    arrays = [d.as_array() for d in demos]
    durations = [d.duration for d in demos]
    state = demos[0].object_state
    z100 = np.linspace(0.0, 1.0, 100)

    fit_ours = best_time(lambda: ProMP(K).fit(arrays, durations), reps * 4)
    fit_peer = best_time(lambda: peer_fit(arrays), 1 if args.quick else 2)
    ours, peer = ProMP(K).fit(arrays, durations), peer_fit(arrays)
    cond1_ours = best_time(lambda: ours.condition(range(N_OBJ), state, 0.0, noise=NOISE), reps, 200)
    cond1_peer = best_time(lambda: peer_condition(peer, state, np.zeros(1)), reps, 50)
    cond100_ours = best_time(lambda: ours.condition(range(N_OBJ), state, z100, noise=NOISE), reps, 50)
    cond100_peer = best_time(lambda: peer_condition(peer, state, z100), 1 if args.quick else 3)
    states = [d.object_state for d in demos]
    rounds, seconds = (3, 0.1) if args.quick else (9, 0.3)
    quiet = repeated_condition(ours, peer, states, rounds=rounds, seconds=seconds, load=0)
    loaded = repeated_condition(ours, peer, states, rounds=rounds, seconds=seconds, load=args.load)

    long_demos = reach_demos(18, steps=(300, 300), seed=args.seed + 1)
    long_arrays = [d.as_array() for d in long_demos]
    mem_ours = peak_mb(lambda: ProMP(K).fit(long_arrays, [d.duration for d in long_demos]))
    n_peer_mem = 4  # the peer keeps one (D*T)^2 matrix per demo: 18 demos at T=300 would need ~3.3 GB
    mem_peer_4 = peak_mb(lambda: peer_fit(long_arrays[:n_peer_mem]))

    peer_folds = sorted({int(i) for i in np.linspace(0, 17, max(1, min(args.folds, 18))).round()})
    loo = leave_one_out(demos, peer_folds, with_peer=True)
    ours_all = leave_one_out(demos, list(range(18)), with_peer=False)

    result = {
        "benchmark": "promp",
        "data": {"n_demos": 18, "steps": [80, 130], "n_dims": 16, "n_basis": K, "seed": args.seed,
                 "observation": "9 object dims at phase 0, noise variance 1e-6", "blas_threads": 1},
        "kinesym": {"fit_ms": 1e3 * fit_ours, "condition_1_phase_ms": 1e3 * cond1_ours,
                    "condition_100_phases_ms": 1e3 * cond100_ours, "fit_peak_mb_T300": mem_ours,
                    "condition_repeated_cached_ms": 1e3 * quiet["kinesym_cached"]["wall"],
                    "condition_repeated_cached_cpu_ms": 1e3 * quiet["kinesym_cached"]["cpu"],
                    "condition_repeated_first_call_ms": 1e3 * quiet["kinesym_first"]["wall"],
                    "condition_repeated_cached_under_load_ms": 1e3 * loaded["kinesym_cached"]["wall"],
                    "condition_repeated_cached_under_load_cpu_ms": 1e3 * loaded["kinesym_cached"]["cpu"],
                    "condition_repeated_first_call_under_load_ms": 1e3 * loaded["kinesym_first"]["wall"],
                    "loo_same_folds": {k: loo[k] for k in ("phase0", "phases100", "context")},
                    "loo_all_18": ours_all},
        "movement_primitives": {"version": _peer_version(), "fit_ms": 1e3 * fit_peer,
                                "condition_1_phase_ms": 1e3 * cond1_peer,
                                "condition_100_phases_ms": 1e3 * cond100_peer,
                                "condition_repeated_ms": 1e3 * quiet["movement_primitives"]["wall"],
                                "condition_repeated_cpu_ms": 1e3 * quiet["movement_primitives"]["cpu"],
                                "condition_repeated_under_load_ms": 1e3 * loaded["movement_primitives"]["wall"],
                                "condition_repeated_under_load_cpu_ms": 1e3 * loaded["movement_primitives"]["cpu"],
                                f"fit_peak_mb_T300_{n_peer_mem}_demos": mem_peer_4,
                                "fit_peak_mb_T300_18_demos_extrapolated": mem_peer_4 * 18 / n_peer_mem,
                                "loo_same_folds": loo["peer"], "loo_same_folds_with_its_variance": loo["peer_with_variance"]},
        "ratios": {"fit_speedup": fit_peer / fit_ours, "condition_1_phase_speedup": cond1_peer / cond1_ours,
                   "condition_100_phases_speedup": cond100_peer / cond100_ours,
                   **{f"condition_{name}_speedup{tag}{clock}": run["movement_primitives"][c] / run[f"kinesym_{case}"][c]
                      for name, case in (("repeated", "cached"), ("first_call", "first"))
                      for tag, run in (("", quiet), ("_under_load", loaded))
                      for clock, c in (("", "wall"), ("_cpu", "cpu"))},
                   "loo_rmse_ours_over_peer": loo["phase0"]["joint_rmse_rad"] / loo["peer"]["joint_rmse_rad"]},
        "peer_folds": peer_folds,
        "load_processes": args.load,
    }
    rmse_ratio = result["ratios"]["loo_rmse_ours_over_peer"]
    coverage = loo["phase0"]["coverage_2sigma"]
    result["targets_met"] = {
        "fit_10x_and_50ms": fit_peer / fit_ours >= 10 and fit_ours <= 0.050,
        "condition_3x_and_0.15ms": cond1_peer / cond1_ours >= 3 and cond1_ours <= 0.15e-3,
        "condition_100_phases_3x_and_1ms": cond100_peer / cond100_ours >= 3 and cond100_ours <= 1e-3,
        "peak_memory_50mb_T300": mem_ours <= 50,
        "condition_repeated_10x_quiet": result["ratios"]["condition_repeated_speedup"] >= 10,
        "condition_repeated_10x_under_load": result["ratios"]["condition_repeated_speedup_under_load"] >= 10,
        "loo_rmse_no_worse_than_peer": rmse_ratio <= 1.0,
        "coverage_0.85_to_0.99": 0.85 <= coverage <= 0.99,
    }
    print(json.dumps(result))


def _peer_version() -> str:
    from importlib.metadata import version

    return version("movement_primitives")


if __name__ == "__main__":
    main()
