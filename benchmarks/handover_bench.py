"""Benchmark: the handover's per-frame update on real simulated frames vs movement_primitives.

The kinesthetic teacher demonstrates ``--demos`` handovers (``give``) with the simulated human
(PyBullet, chest camera 160x120 at 15 Hz); every frame's glove localization is timed. Then
each demonstration is held out in turn and its perceived glove stream replayed frame by frame
against an Interaction ProMP fitted on the others, as the online loop does:

- ours: glove locate + :func:`kinesym.promp.estimate_phase` + conditioning at the estimated
  phases (:func:`kinesym.promp.online.condition_on_estimate`);
- peer: glove locate + ``movement_primitives`` ``ProMP.condition_position`` on the same
  observations at the *nominal* phases (it has no phase estimation; one call per observed
  frame with 1e6 variance on the robot dims, as its via-point API conditions).

Also reports the median phase error once >= 30 % of the motion is observed. BLAS is pinned to
one thread. Prints ONE JSON line.

    .venv/bin/python benchmarks/handover_bench.py [--seed 0] [--demos 8]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from movement_primitives.promp import ProMP as PeerProMP  # noqa: E402

from kinesym.pipeline.handover import GLOVE_NOISE_VAR, HUMAN_DIMS, SPEED_SEARCH, glove_perceiver  # noqa: E402
from kinesym.pipeline.handover_run import HandoverConfig, motions  # noqa: E402
from kinesym.promp import ProMP, estimate_phase  # noqa: E402
from kinesym.promp.online import condition_on_estimate  # noqa: E402
from kinesym.sim.handover_sim import HandoverScene  # noqa: E402
from kinesym.sim.handover_teacher import OnsetDetector, demonstrate  # noqa: E402


def peer_condition(model: PeerProMP, hand: np.ndarray, phases: np.ndarray, var: float) -> PeerProMP:
    cov = np.diag(np.r_[np.full(3, var), np.full(model.n_dims - 3, 1e6)])
    y = np.zeros(model.n_dims)
    for z, row in zip(phases, hand, strict=True):
        if np.isnan(row[0]):
            continue
        y[:3] = row
        model = model.condition_position(y, cov, t=float(z))
    return model


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--demos", type=int, default=8)
    args = parser.parse_args()
    cfg = HandoverConfig(seed=args.seed, n_demos=args.demos)
    scene = HandoverScene.create(cfg.robot, width=cfg.width, height=cfg.height, seed=args.seed)
    locate_ms: list[float] = []
    demos = demonstrate(scene, "give", motions(cfg, "give", cfg.n_demos, unseen=False), glove_perceiver(locate_ms))
    scene.close()
    locate_med = float(np.median(locate_ms))

    ours_ms, peer_ms, est_ms, cond_ms, errors = [], [], [], [], []
    for i, (_, _, log) in enumerate(demos):
        train = [d for j, d in enumerate(demos) if j != i]
        model = ProMP(cfg.n_basis).fit([r for _, r, _ in train], times=[t for t, _, _ in train])
        peer = PeerProMP(10, cfg.n_basis)
        peer.imitate([t / t[-1] for t, _, _ in train], [r for _, r, _ in train])
        det, times, vals = OnsetDetector(), [], []
        span = None
        for t, glove, _ in log.frames:
            if not det.update(t, glove):
                continue
            span = span or max(log.motion.arrival_s - det.onset_s, 1e-6)
            times.append(t - det.onset_s)
            vals.append(np.full(3, np.nan) if glove is None else glove)
            v, ts = np.array(vals), np.array(times)
            if np.sum(~np.isnan(v[:, 0])) < 2:
                continue
            tic = time.perf_counter()
            est = estimate_phase(model, HUMAN_DIMS, ts, v, noise=GLOVE_NOISE_VAR, speeds=SPEED_SEARCH)
            mid = time.perf_counter()
            condition_on_estimate(model, HUMAN_DIMS, v, est, noise=GLOVE_NOISE_VAR)
            end = time.perf_counter()
            est_ms.append(1e3 * (mid - tic))
            cond_ms.append(1e3 * (end - mid))
            ours_ms.append(locate_med + 1e3 * (end - tic))
            tic = time.perf_counter()
            peer_condition(peer, v, np.clip(ts / model.duration_mean_, 0.0, 1.0), GLOVE_NOISE_VAR)
            peer_ms.append(locate_med + 1e3 * (time.perf_counter() - tic))
            true = (t - det.onset_s) / span
            if 0.3 <= true < 1.0:
                errors.append(abs(est.phase_now - true))
            if t >= log.motion.arrival_s:
                break
    result = {
        "benchmark": "handover",
        "data": {"direction": "give", "n_demos": len(demos), "frames": "chest camera 160x120, 15 Hz, perceived glove",
                 "n_basis": cfg.n_basis, "seed": args.seed, "blas_threads": 1, "frames_timed": len(ours_ms)},
        "kinesym": {"per_frame_update_ms_median": float(np.median(ours_ms)),
                    "per_frame_update_ms_p90": float(np.percentile(ours_ms, 90)),
                    "locate_ms_median": locate_med, "estimate_ms_median": float(np.median(est_ms)),
                    "condition_ms_median": float(np.median(cond_ms)),
                    "median_phase_error_from_30pct": float(np.median(errors)) if errors else None},
        "movement_primitives": {"per_frame_locate_plus_condition_nominal_ms_median": float(np.median(peer_ms))},
        "ratios": {"peer_over_ours": float(np.median(peer_ms) / np.median(ours_ms))},
        "targets_met": {"per_frame_update_under_10ms": float(np.median(ours_ms)) <= 10.0},
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
