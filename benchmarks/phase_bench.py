"""Benchmark: phase estimation + conditioning per camera frame vs movement_primitives conditioning.

Synthetic handovers (``kinesym.promp.synthetic_handover``): an Interaction ProMP (K = 10) over
the human hand (3-D) and 7 robot joints, fitted on 18 demonstrations (speeds 0.85–1.2x);
unseen test motions at speeds U(0.6, 1.6), 30 Hz, 4 mm sensor noise. Measured in one run:

- per-frame update time, median over every frame of the test motions: ours = phase
  estimation + conditioning the whole ProMP on the hand at the estimated phases; peer =
  ``movement_primitives`` ``ProMP.condition_position`` on the hand at the *nominal* phases
  (no phase estimation; one call per observed frame, 1e6 variance on the robot dims, as its
  via-point API does), and ours at the nominal phases for reference;
- the estimate alone for 100 observations (60 Hz, slow motion);
- median phase error ``|phase_now - true phase|`` vs observed fraction, with all frames, with
  half of them missing at random, and for the nominal-speed assumption;
- robot-joint RMSE of the conditioned plan over the whole motion, with and without phase
  estimation, at 30 % and 50 % observed.

BLAS is pinned to one thread (small matrices on a shared 2-core machine). Prints ONE JSON line.

    .venv/bin/python benchmarks/phase_bench.py [--seed 0] [--motions 40] [--quick]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from movement_primitives.promp import ProMP as PeerProMP  # noqa: E402

from kinesym.promp import ProMP, estimate_phase  # noqa: E402
from kinesym.promp.online import condition_on_estimate, trajectory_at_times, update  # noqa: E402
from kinesym.promp.synthetic_handover import (  # noqa: E402
    DIM_NAMES,
    HAND_DIMS,
    handover_demos,
    handover_motion,
)

K = 10
NOISE = 1e-4  # observation noise variance of the hand (m^2)
HAND = list(HAND_DIMS)
ROBOT = list(range(3, 10))
FRACTIONS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0)


def peer_condition(model: PeerProMP, hand: np.ndarray, phases: np.ndarray, var: float) -> PeerProMP:
    cov = np.diag(np.r_[np.full(3, var), np.full(model.n_dims - 3, 1e6)])
    y = np.zeros(model.n_dims)
    for z, row in zip(phases, hand, strict=True):
        y[:3] = row
        model = model.condition_position(y, cov, t=float(z))
    return model


def timed(fn) -> tuple[float, object]:
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--motions", type=int, default=40, help="unseen test motions")
    parser.add_argument("--quick", action="store_true", help="fewer motions and timed frames (smoke test)")
    args = parser.parse_args()
    n_motions = 8 if args.quick else args.motions
    demos = handover_demos(18, seed=args.seed)
    model = ProMP(K, dim_names=DIM_NAMES).fit([d.states for d in demos], times=[d.t for d in demos])
    peer = PeerProMP(10, K)
    peer.imitate([d.t / d.t[-1] for d in demos], [d.states for d in demos])
    nominal = model.duration_mean_
    rng = np.random.default_rng(args.seed + 1000)
    motions = [handover_motion(rng, float(rng.uniform(0.6, 1.6)), nominal_s=nominal, noise_std=4e-3)
               for _ in range(n_motions)]

    # --- accuracy vs observed fraction
    err = {key: {f: [] for f in FRACTIONS} for key in ("all_frames", "half_missing", "nominal_speed")}
    rmse = {key: {f: [] for f in (0.3, 0.5)} for key in ("phase_estimation", "nominal_speed")}
    for i, m in enumerate(motions):
        for f in FRACTIONS:
            n = max(2, int(round(f * m.t.shape[0])))
            t, hand = m.t[:n], m.states[:n, :3]
            truth = t[-1] / m.duration_s
            est = estimate_phase(model, HAND, t, hand, noise=NOISE)
            err["all_frames"][f].append(abs(est.phase_now - truth))
            sparse = hand.copy()
            lost = np.random.default_rng(i).permutation(n)[: n // 2]
            sparse[lost[lost != n - 1] if n > 2 else lost[:0]] = np.nan
            err["half_missing"][f].append(abs(estimate_phase(model, HAND, t, sparse, noise=NOISE).phase_now - truth))
            err["nominal_speed"][f].append(abs(min(t[-1] / nominal, 1.0) - truth))
            if f in (0.3, 0.5):
                post = condition_on_estimate(model, HAND, hand, est, noise=NOISE)
                plan = trajectory_at_times(post, est, m.t, ROBOT)
                rmse["phase_estimation"][f].append(np.sqrt(np.mean((plan - m.states[:, 3:]) ** 2)))
                z_nom = np.clip(t / nominal, 0, 1)
                nom = model.condition(HAND, hand, phases=z_nom, noise=model.noise_var_[HAND] + NOISE)
                plan = nom.mean_trajectory(np.clip(m.t / nominal, 0, 1))[:, 3:]
                rmse["nominal_speed"][f].append(np.sqrt(np.mean((plan - m.states[:, 3:]) ** 2)))

    # --- per-frame timing over every frame of the first motions
    ours_ms, peer_ms, ours_nominal_ms, n_obs = [], [], [], []
    for m in motions[: 3 if args.quick else 10]:
        for n in range(2, m.t.shape[0] + 1):
            t, hand = m.t[:n], m.states[:n, :3]
            dt, _ = timed(lambda t=t, hand=hand: update(model, HAND, t, hand, noise=NOISE))
            ours_ms.append(1e3 * dt)
            z_nom = np.clip(t / nominal, 0, 1)
            dt, _ = timed(lambda z=z_nom, hand=hand: model.condition(HAND, hand, phases=z, noise=NOISE))
            ours_nominal_ms.append(1e3 * dt)
            dt, _ = timed(lambda z=z_nom, hand=hand: peer_condition(peer, hand, z, NOISE))
            peer_ms.append(1e3 * dt)
            n_obs.append(n)
    slow = handover_motion(np.random.default_rng(args.seed), 0.6, nominal_s=nominal, rate_hz=60.0)
    t100, hand100 = slow.t[:100], slow.states[:100, :3]
    est100 = [timed(lambda: estimate_phase(model, HAND, t100, hand100, noise=NOISE))[0] for _ in range(30)]
    upd100 = [timed(lambda: update(model, HAND, t100, hand100, noise=NOISE))[0] for _ in range(30)]

    med = {key: {str(f): float(np.median(v)) for f, v in d.items()} for key, d in err.items()}
    p90 = {key: {str(f): float(np.percentile(v, 90)) for f, v in d.items()} for key, d in err.items()}
    result = {
        "benchmark": "phase",
        "data": {"n_demos": 18, "demo_speeds": [0.85, 1.2], "test_motions": n_motions, "test_speeds": [0.6, 1.6],
                 "rate_hz": 30, "sensor_noise_m": 4e-3, "n_basis": K, "noise_var": NOISE, "seed": args.seed,
                 "blas_threads": 1},
        "kinesym": {
            "per_frame_update_ms_median": float(np.median(ours_ms)),
            "per_frame_update_ms_p90": float(np.percentile(ours_ms, 90)),
            "condition_nominal_phases_ms_median": float(np.median(ours_nominal_ms)),
            "estimate_100_obs_ms_median": 1e3 * float(np.median(est100)),
            "update_100_obs_ms_median": 1e3 * float(np.median(upd100)),
            "frames_timed": len(ours_ms), "obs_per_frame_median": float(np.median(n_obs)),
            "median_phase_error": med, "p90_phase_error": p90,
            "robot_rmse_rad": {key: {str(f): float(np.mean(v)) for f, v in d.items()} for key, d in rmse.items()},
        },
        "movement_primitives": {"version": _peer_version(), "per_frame_condition_nominal_ms_median": float(np.median(peer_ms))},
        "ratios": {"peer_condition_over_our_estimate_plus_condition": float(np.median(peer_ms) / np.median(ours_ms)),
                   "phase_error_nominal_over_estimated_at_0.3": med["nominal_speed"]["0.3"] / med["all_frames"]["0.3"]},
    }
    result["targets_met"] = {
        "median_phase_error_0.05_from_30pct": all(med["all_frames"][str(f)] <= 0.05 for f in FRACTIONS if f >= 0.3),
        "median_phase_error_0.05_from_30pct_half_missing":
            all(med["half_missing"][str(f)] <= 0.05 for f in FRACTIONS if f >= 0.3),
        "estimate_100_obs_about_1ms": result["kinesym"]["estimate_100_obs_ms_median"] <= 1.5,
        "per_frame_update_under_10ms": result["kinesym"]["per_frame_update_ms_median"] <= 10.0,
    }
    print(json.dumps(result))


def _peer_version() -> str:
    from importlib.metadata import version

    return version("movement_primitives")


if __name__ == "__main__":
    main()
