"""Benchmark of ``kinesym demo``: ProMP reproduction against a nearest-demonstration replay.

Teaches the default 18 demonstrations, then for the default 24 novel placements (half up
to 5 cm outside the demonstrated region, both orientations) measures, in the same run and
on the same placements:

* kinesym's pure ProMP reach (conditioned on the perceived 9 object dims),
* kinesym's ProMP reach with the final IK correction,
* the peer: replaying the recorded joints of the demonstration whose perceived object state
  is nearest (Euclidean in the 9 dims) — what a system without a learned correlation does.

Prints one JSON line: success rates, median grasp-point errors, seconds, and ratios
(kinesym / peer). Usage: ``python benchmarks/demo_bench.py [--demos N] [--trials N]``.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from kinesym.errors import KinesymError
from kinesym.pipeline import (
    DemoConfig,
    Experiment,
    execute_reach,
    perceive_object,
    trial_placements,
)
from kinesym.pipeline.perceive import to_world
from kinesym.sim.grasp_exec import grasp_lift_hold, grasp_pose_from_points


def nearest_demo_trial(exp: Experiment, demos: list, placement) -> tuple[bool, float]:
    """Replay the nearest demonstration's joints for ``placement``; (success, grasp error m)."""
    body = exp.place(exp.cfg.spec, placement)
    frame = exp.camera.render(exp.world.client)
    try:
        state9, obs = perceive_object(frame, exp.cfg.spec.color)
    except KinesymError:
        return False, float("nan")
    points = to_world(frame.T_world_camera, obs.grasp_points)
    target, _ = grasp_pose_from_points(points, centroid=to_world(frame.T_world_camera, obs.centroid), eye=exp.eye)
    demo = min(demos, key=lambda d: float(np.linalg.norm(d.object_state - state9)))
    hand = execute_reach(exp.world, demo.joints, demo.t)
    return grasp_lift_hold(exp.world, body).success, float(np.linalg.norm(hand - target))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demos", type=int, default=18)
    parser.add_argument("--trials", type=int, default=24)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    cfg = DemoConfig(n_demos=args.demos, n_trials=args.trials, seed=args.seed)
    exp = Experiment(cfg)
    try:
        t0 = time.perf_counter()
        demos = exp.collect()
        exp.fit(demos)
        t_teach = time.perf_counter() - t0
        rows, peer, t_ours, t_peer = [], [], 0.0, 0.0
        for placement, _ in trial_placements(cfg):
            t1 = time.perf_counter()
            rows.append(exp.object_trial(placement, ""))
            t_ours += time.perf_counter() - t1
            t1 = time.perf_counter()
            peer.append(nearest_demo_trial(exp, demos, placement))
            t_peer += time.perf_counter() - t1
    finally:
        exp.close()

    def stats(successes: list[bool], errors: list[float]) -> dict[str, float | None]:
        finite = [e for e in errors if e is not None and np.isfinite(e)]
        return {"success_rate": float(np.mean(successes)), "median_grasp_error_m": float(np.median(finite)) if finite else None}

    pure = stats([r.get("pure_promp", {}).get("success", False) for r in rows],
                 [r.get("pure_promp", {}).get("grasp_error_m") for r in rows])
    corrected = stats([r["success"] for r in rows], [r["grasp_error_m"] for r in rows])
    nearest = stats([s for s, _ in peer], [e for _, e in peer])

    def ratio(a: float | None, b: float | None) -> float | None:
        return None if a is None or not b else a / b

    print(json.dumps({
        "benchmark": "demo", "n_demos": len(demos), "n_trials": len(rows),
        "kinesym_promp": pure, "kinesym_promp_ik": corrected, "peer_nearest_demo": nearest,
        "ratios": {
            "promp_error_over_nearest": ratio(pure["median_grasp_error_m"], nearest["median_grasp_error_m"]),
            "promp_success_over_nearest": ratio(pure["success_rate"], nearest["success_rate"]),
            "promp_ik_success_over_nearest": ratio(corrected["success_rate"], nearest["success_rate"]),
        },
        "seconds": {"teach_and_fit": t_teach, "kinesym_trials_both_modes": t_ours, "peer_trials": t_peer},
    }))


if __name__ == "__main__":
    main()
