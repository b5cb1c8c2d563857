"""Grasp planning speed: plan_grasp on a 1000-point contour (order 20, M = 200) vs pyefd's fit.

The reference is ``pyefd.elliptic_fourier_descriptors`` alone (coefficients only) on the same
contour — the least any EFD-based planner must spend. ``plan_grasp`` includes validation,
that fit, the analytic model evaluation, the self-intersection check and scoring all
M(M−1)/2 pairs. Prints one JSON line; the targets are plan_grasp <= 5 ms (one step of a
33 ms Kinect frame) and <= 4x pyefd's fit. Timings on a shared machine are noisy: the median
and the best of ``--repeats`` runs are both reported, and the ratio is also measured in
interleaved rounds of CPU time (plan, then pyefd, in each round; the median of the per-round
ratios), so that both see the same load.
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np
import pyefd

from kinesym.grasp import fit_efd, plan_grasp

TARGET_MS = 5.0
TARGET_RATIO = 4.0


def contour_1000(seed: int = 0) -> np.ndarray:
    """A 1000-point blob with pixel-like noise (an 80×40 rounded shape plus a lobe)."""
    rng = np.random.default_rng(seed)
    t = 2 * np.pi * np.arange(1000) / 1000
    r = 1 + 0.1 * np.cos(3 * t)
    pts = np.c_[40 * r * np.cos(t), 20 * r * np.sin(t)] + 100
    return pts + rng.normal(0, 0.3, pts.shape)


def timings(fn, repeats: int) -> tuple[float, float]:
    """(median, best) wall time of ``fn()`` in milliseconds."""
    fn()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(out)), 1e3 * float(np.min(out))


def interleaved_ratio(plan, ref, rounds: int = 25, calls: int = 20) -> float:
    """Median over rounds of (CPU time of ``plan``) / (CPU time of ``ref``), ``calls`` each per round."""
    ratios = []
    for _ in range(rounds):
        spent = []
        for fn in (plan, ref):
            t0 = time.process_time()
            for _ in range(calls):
                fn()
            spent.append(time.process_time() - t0)
        ratios.append(spent[0] / spent[1])
    return float(np.median(ratios))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    contour = contour_1000(args.seed)
    plan_med, plan_best = timings(lambda: plan_grasp(contour, order=20, n_samples=200), args.repeats)
    ref_med, ref_best = timings(lambda: pyefd.elliptic_fourier_descriptors(contour, order=20), args.repeats)
    fit_med, _ = timings(lambda: fit_efd(contour, order=20), args.repeats)
    ratio_cpu = interleaved_ratio(lambda: plan_grasp(contour, order=20, n_samples=200),
                                  lambda: pyefd.elliptic_fourier_descriptors(contour, order=20))
    pair = plan_grasp(contour, order=20, n_samples=200)
    print(json.dumps({
        "benchmark": "grasp", "n_points": 1000, "order": 20, "n_samples": 200,
        "plan_grasp_ms_median": round(plan_med, 3), "plan_grasp_ms_best": round(plan_best, 3),
        "fit_efd_ms_median": round(fit_med, 3),
        "peer": "pyefd.elliptic_fourier_descriptors",
        "pyefd_fit_ms_median": round(ref_med, 3), "pyefd_fit_ms_best": round(ref_best, 3),
        "ratio_plan_to_pyefd_fit_median": round(plan_med / ref_med, 2),
        "ratio_plan_to_pyefd_fit_interleaved_cpu": round(ratio_cpu, 2),
        "target_ms": TARGET_MS, "meets_target": plan_med <= TARGET_MS,
        "target_ratio": TARGET_RATIO, "meets_ratio_target": ratio_cpu <= TARGET_RATIO,
        "grasp_width": round(pair.width, 3), "force_closure": pair.force_closure,
        "repeats": args.repeats, "python": platform.python_version(), "numpy": np.__version__,
    }))


if __name__ == "__main__":
    main()
