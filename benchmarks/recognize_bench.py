"""Benchmark of ``kinesym demo --recognize`` on boxes: recognition in the loop vs the colour mask.

Runs the demo experiment twice in one process with the same seed, demonstrations and novel
placements of the blue 4x4x10 cm box: the default perception (grasp from the colour mask's
contour) and ``recognize=True`` (the box model's 6-D pose by correspondence grouping gives the
grasp and the ProMP context, for the demonstrations and the trials). Per run: success of the
executed reach mode and the medians of the per-trial perception errors against the
simulator's true box pose (``report.json["recognition"]``); the ``--recognize`` run measures
the mask's and the recognised orientation on the same frames.

Prints one JSON line; ratios are recognize / default. Usage:
``python benchmarks/recognize_bench.py [--demos N] [--trials N] [--seed S] [--robot baxter|panda]
[--workspace paper|table]``.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from kinesym.pipeline import DemoConfig, run_demo
from kinesym.sim.world import ObjectSpec

BOX = ObjectSpec("box", (0.04, 0.04, 0.10), "blue")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demos", type=int, default=None)
    parser.add_argument("--trials", type=int, default=24)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--robot", default="baxter")
    parser.add_argument("--workspace", default="paper", choices=("paper", "table"))
    args = parser.parse_args()
    out: dict[str, object] = {"bench": "recognize", "object": "box 4x4x10 cm", "seed": args.seed, "robot": args.robot,
                              "workspace": args.workspace}
    with tempfile.TemporaryDirectory() as tmp:
        for name, recognize in (("default", False), ("recognize", True)):
            cfg = DemoConfig(n_demos=args.demos, n_trials=args.trials, seed=args.seed, spec=BOX, robot=args.robot,
                             workspace=args.workspace, recognize=recognize)
            report = run_demo(cfg, Path(tmp) / name)
            out[name] = {"reach_mode": report.reach_mode, "n_demos": report.n_demos,
                         "n_trials": report.n_trials, "success_rate": report.success_rate,
                         "median_grasp_error_m": report.median_grasp_error_m,
                         "teacher_grasp_success_rate": report.teacher.grasp_success_rate,
                         "by_orientation": report.by_orientation, "recognition": report.recognition,
                         "failures": [t.failure_reason or "" for t in report.trials if not t.success],
                         "seconds": round(report.seconds, 1)}
    d, r = out["default"], out["recognize"]
    rec = r["recognition"] or {}
    out["success_ratio"] = (r["success_rate"] / d["success_rate"]) if d["success_rate"] else None
    if rec.get("median_mask_yaw_error_deg"):
        out["yaw_error_ratio_same_frames"] = rec["median_recognized_yaw_error_deg"] / rec["median_mask_yaw_error_deg"]
    print(json.dumps(out))


if __name__ == "__main__":
    main()
