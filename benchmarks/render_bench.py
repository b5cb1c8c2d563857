"""Camera frames: the backdrop camera against a full TinyRenderer frame, on the same scenes, in one run.

Prints ONE JSON line. For the handover scene (chest camera 160 x 120, the person's hand along
a trial motion, the arm moved) and the ``kinesym demo`` scene (640 x 480, an object on the
table, the arm moved): CPU milliseconds per frame of :class:`kinesym.sim.backdrop.BackdropCamera`
and of the plain :class:`kinesym.sim.camera.ChestCamera` (the peer), their ratio, the fraction
of pixels whose colour differs and the largest depth difference (m), and the backdrops drawn.

Usage::

    python benchmarks/render_bench.py [--frames 12]
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np


def _compare(scene_name: str, client: int, cam, pose_at, n: int) -> dict:  # noqa: ANN001 - cameras
    """Time ``cam`` and ``cam.camera`` on the ``n`` poses ``pose_at(k)`` sets."""
    ours = peer = 0.0
    differ, depth = [], 0.0
    for k in range(n):
        pose_at(k)
        t0 = time.process_time()
        a = cam.render(client)
        t1 = time.process_time()
        b = cam.camera.render(client)
        t2 = time.process_time()
        if k:  # the first frame draws the backdrop too
            ours, peer = ours + t1 - t0, peer + t2 - t1
        differ.append(float(np.mean(np.any(a.rgb != b.rgb, axis=-1))))
        depth = max(depth, float(np.max(np.abs(a.depth - b.depth))))
    return {f"{scene_name}_backdrop_ms": round(1000 * ours / (n - 1), 2),
            f"{scene_name}_full_ms": round(1000 * peer / (n - 1), 2),
            f"{scene_name}_ratio": round(ours / peer, 3),
            f"{scene_name}_pixels_differing_max": max(differ), f"{scene_name}_depth_diff_max_m": depth,
            f"{scene_name}_backdrops": cam.backdrops}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=12)
    args = ap.parse_args()
    from kinesym.pipeline.experiment import Experiment
    from kinesym.pipeline.handover_run import HandoverConfig, motions
    from kinesym.pipeline.job import DemoConfig
    from kinesym.sim.handover_sim import HandoverScene
    from kinesym.sim.world import ObjectSpec, Placement

    out: dict = {"bench": "render", "frames": args.frames, "load_average_before": round(os.getloadavg()[0], 2)}
    rng = np.random.default_rng(0)
    scene = HandoverScene.create("baxter", width=160, height=120)
    motion = motions(HandoverConfig(), "take", 1, unseen=True)[0]
    scene.reset("take", motion)

    def handover_pose(k: int) -> None:
        scene.human._reset(scene.human.ik(motion.position(k / (args.frames - 1) * motion.arrival_s)))
        scene.robot.reset_arm(scene.q_start + rng.normal(0.0, 0.1, scene.robot.n_joints))

    out.update(_compare("handover", scene.world.client, scene.camera, handover_pose, args.frames))
    scene.close()
    exp = Experiment(DemoConfig(depth_noise=0.0))
    world = exp.world
    world.add_object(ObjectSpec("cylinder", (0.02, 0.10), "green"), Placement(0.62, -0.25))

    def demo_pose(k: int) -> None:
        world.robot.reset_arm(world.ready_q + rng.normal(0.0, 0.1, world.robot.n_joints))

    out.update(_compare("demo", world.client, exp.camera, demo_pose, args.frames))
    exp.close()
    out["load_average_after"] = round(os.getloadavg()[0], 2)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
