"""Perception benchmark: locate() at sensor rate, and recognition accuracy/speed vs. a peer.

Prints one JSON line:

* ``locate``: median wall time of :func:`kinesym.perception.locate` (segmentation, 3D
  centroid, EFD grasp, 3D contacts) on a 640×480 PyBullet TinyRenderer frame, against the
  10 ms budget and the 33 ms frame period of a 30 Hz sensor; the peer is the time Open3D
  needs merely to build the frame's full point cloud (``PointCloud.create_from_depth_image``),
  which locate avoids.
* ``recognize``: a 5 000-point model in 50 000-point tabletop scenes (the object resting on
  a table beside two boxes, seen from a random chest-height viewpoint; hidden-point removal
  keeps what the camera sees; 0.5 mm noise) —
  median time and pose errors of correspondence grouping (this package) and of the peer,
  Open3D's ``registration_ransac_based_on_feature_matching`` with its tutorial parameters
  (mutual filter, 1.5 v distance, edge-length 0.9 checker, 100 000 iterations, 0.999
  confidence) on the same FPFH features, followed by the same ICP.

Both methods run single-threaded (``OMP_NUM_THREADS`` / ``OPENBLAS_NUM_THREADS`` default to
1 here; set them to override): on a small machine shared with other jobs, BLAS/OpenMP thread
pools oversubscribe the cores and made the same recognition 3× slower in wall time.

Run: ``.venv/bin/python benchmarks/perception_bench.py [--trials N]``.
"""

# ruff: noqa: E402  (the thread-pool environment must be set before numpy is imported)
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # before numpy / Open3D start their thread pools

import argparse
import json
import platform
import time

import numpy as np
import pybullet as p
from scipy.spatial.transform import Rotation

from kinesym.errors import KinesymError
from kinesym.perception import ObjectModel, locate, recognize_detailed
from kinesym.perception.camera import (
    T_world_camera_from_view_matrix,
    depth_from_opengl_buffer,
    intrinsics_from_projection,
)
from kinesym.perception.recognize import open3d
from kinesym.types import RGBDFrame

NEAR, FAR = 0.05, 3.0


def render_frame(width: int = 640, height: int = 480) -> RGBDFrame:
    """A green box and a red cylinder on a grey table, seen by a chest-like camera."""
    cid = p.connect(p.DIRECT)
    try:
        def body(shape, rgba, pos, euler, **dims):
            vis = p.createVisualShape(shape, rgbaColor=rgba, physicsClientId=cid, **dims)
            p.createMultiBody(0, -1, vis, pos, p.getQuaternionFromEuler(euler), physicsClientId=cid)

        body(p.GEOM_BOX, (0.55, 0.55, 0.55, 1), (0.6, 0, -0.01), (0, 0, 0), halfExtents=(1, 1, 0.01))
        body(p.GEOM_BOX, (0.1, 0.8, 0.1, 1), (0.62, 0.08, 0.05), (0, 0, 0.4), halfExtents=(0.025, 0.035, 0.05))
        body(p.GEOM_CYLINDER, (0.85, 0.1, 0.1, 1), (0.58, -0.12, 0.025), (np.pi / 2, 0, 0.3), radius=0.025, length=0.12)
        view = p.computeViewMatrix((0.2, 0, 0.6), (0.65, 0, 0), (0, 0, 1))
        proj = p.computeProjectionMatrixFOV(58.0, width / height, NEAR, FAR)
        _, _, rgba, buf, _ = p.getCameraImage(width, height, view, proj, renderer=p.ER_TINY_RENDERER, physicsClientId=cid)
    finally:
        p.disconnect(cid)
    rgb = np.asarray(rgba, np.uint8).reshape(height, width, 4)[..., :3].copy()
    depth = depth_from_opengl_buffer(np.asarray(buf, float).reshape(height, width), NEAR, FAR)
    return RGBDFrame(rgb, depth, intrinsics_from_projection(proj, width, height), T_world_camera_from_view_matrix(view))


def bench_locate(n: int = 60) -> dict:
    frame = render_frame()
    o3d = open3d()
    locate(frame, "green")  # warm-up (imports, first allocations)
    times, cpu = [], []
    for _ in range(n):
        t0, c0 = time.perf_counter(), time.process_time()
        obs = locate(frame, "green")
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    K = frame.K
    cam = o3d.camera.PinholeCameraIntrinsic(frame.shape[1], frame.shape[0], K[0, 0], K[1, 1], K[0, 2], K[1, 2])
    peer = []
    for _ in range(max(n // 3, 5)):
        t0 = time.perf_counter()
        o3d.geometry.PointCloud.create_from_depth_image(o3d.geometry.Image(frame.depth), cam, depth_scale=1.0, depth_trunc=FAR)
        peer.append(time.perf_counter() - t0)
    ms, peer_ms = 1e3 * float(np.median(times)), 1e3 * float(np.median(peer))
    return {
        "frame": "640x480", "median_ms": ms, "p90_ms": 1e3 * float(np.percentile(times, 90)),
        "median_cpu_ms": 1e3 * float(np.median(cpu)),
        "budget_ms": 10.0, "within_budget": ms <= 10.0, "within_budget_cpu": float(np.median(cpu)) * 1e3 <= 10.0,
        "frame_period_ms": 1000 / 30,
        "force_closure": bool(obs.grasp.force_closure),
        "peer": "open3d PointCloud.create_from_depth_image (full frame, cloud only)",
        "peer_median_ms": peer_ms, "ratio_vs_peer": ms / peer_ms,
    }


def object_mesh():
    """An asymmetric object: a bar, an upright at one end, a sideways cylinder at the other."""
    o3d = open3d()
    bar = o3d.geometry.TriangleMesh.create_box(0.12, 0.04, 0.04).translate((-0.06, -0.02, -0.02))
    upright = o3d.geometry.TriangleMesh.create_box(0.04, 0.04, 0.10).translate((-0.06, -0.02, 0.02))
    cyl = o3d.geometry.TriangleMesh.create_cylinder(0.015, 0.09)
    cyl.rotate(Rotation.from_euler("x", np.pi / 2).as_matrix(), center=(0, 0, 0)).translate((0.04, 0.055, 0.0))
    return bar + upright + cyl


def look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """T_world_camera of an optical frame (x right, y down, z forward) at ``eye`` facing ``target``."""
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
    T[:3, 3] = eye
    return T


def make_scene(model_mesh, rng: np.random.Generator, n_total: int = 50_000) -> tuple[np.ndarray, np.ndarray]:
    """A tabletop scene in the camera frame and the object's true pose (model → camera).

    The object rests on a table in one of its four stable poses about its bar, at a random
    yaw and place; two boxes stand beside it; a camera 0.45–0.6 m away looks down at 35–55°.
    Only what the camera sees is kept (hidden-point removal on the whole scene), resampled to
    ``n_total`` points, plus 0.5 mm noise.
    """
    o3d = open3d()
    R = Rotation.from_euler("z", rng.uniform(-np.pi, np.pi)) * Rotation.from_euler("x", rng.integers(4) * np.pi / 2)
    obj = model_mesh.sample_points_uniformly(number_of_points=30_000)
    pts = np.asarray(obj.points) @ R.as_matrix().T
    offset = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), -pts[:, 2].min()])
    T_world_model = np.eye(4)
    T_world_model[:3, :3], T_world_model[:3, 3] = R.as_matrix(), offset
    parts = [pts + offset, np.c_[rng.uniform(-0.35, 0.35, (60_000, 2)), np.zeros(60_000)]]
    for cx, cy in ((-0.2, 0.1), (0.18, -0.12)):
        b = rng.uniform(-1.0, 1.0, (8_000, 3))
        b[np.arange(len(b)), rng.integers(0, 3, len(b))] = rng.choice([-1.0, 1.0], len(b))
        parts.append(b * [0.035, 0.035, 0.05] + [cx, cy, 0.05])
    world = np.vstack(parts)
    elev, azim, dist = np.deg2rad(rng.uniform(35, 55)), rng.uniform(-np.pi, np.pi), rng.uniform(0.45, 0.6)
    eye = dist * np.array([np.cos(elev) * np.cos(azim), np.cos(elev) * np.sin(azim), np.sin(elev)])
    T_world_cam = look_at(eye, np.array([0.0, 0.0, 0.03]))
    cam = (world - T_world_cam[:3, 3]) @ T_world_cam[:3, :3]
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cam))
    _, visible = pcd.hidden_point_removal(np.zeros(3), 1000.0)
    seen = cam[np.asarray(visible)]
    seen = seen[rng.choice(len(seen), n_total, replace=len(seen) < n_total)]
    return seen + rng.normal(0.0, 5e-4, seen.shape), np.linalg.solve(T_world_cam, T_world_model)


def bench_recognize(trials: int, voxel: float, seed: int = 0) -> dict:
    o3d = open3d()
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)  # RANSAC's mutual-filter notes
    o3d.utility.random.seed(seed)
    rng = np.random.default_rng(seed)
    mesh = object_mesh()
    model_pts = np.asarray(mesh.sample_points_uniformly(number_of_points=5000).points)
    t0 = time.perf_counter()
    model = ObjectModel.from_points(model_pts, voxel_size=voxel)
    prep_ms = 1e3 * (time.perf_counter() - t0)
    out: dict = {"model_points": len(model_pts), "scene_points": 50_000, "voxel_m": voxel, "trials": trials,
                 "model_prep_ms": prep_ms}
    results: dict[str, dict[str, list]] = {m: {"ms": [], "cpu_ms": [], "t_mm": [], "r_deg": []}
                                           for m in ("grouping", "ransac")}
    for k in range(trials):
        scene, T = make_scene(mesh, rng)
        R = T[:3, :3]
        for method, res in results.items():
            t0, c0 = time.perf_counter(), time.process_time()
            try:
                rec = recognize_detailed(scene, model, method=method, min_fitness=0.0, seed=seed + k)
                pose = rec.pose
            except KinesymError:  # a failed registration counts as a miss, not a crash
                pose = np.full((4, 4), np.nan)
            res["ms"].append(1e3 * (time.perf_counter() - t0))
            res["cpu_ms"].append(1e3 * (time.process_time() - c0))
            res["t_mm"].append(1e3 * float(np.linalg.norm(pose[:3, 3] - T[:3, 3])))
            dr = Rotation.from_matrix(pose[:3, :3].T @ R).magnitude() if np.all(np.isfinite(pose)) else np.inf
            res["r_deg"].append(float(np.rad2deg(dr)))
    for method, res in results.items():
        ok = (np.array(res["t_mm"]) <= 5.0) & (np.array(res["r_deg"]) <= 2.0)
        out[method] = {
            "median_ms": float(np.median(res["ms"])), "max_ms": float(np.max(res["ms"])),
            "median_cpu_ms": float(np.median(res["cpu_ms"])),
            "success_rate": float(ok.mean()),
            "median_t_err_mm": float(np.median(res["t_mm"])), "median_r_err_deg": float(np.median(res["r_deg"])),
            "max_t_err_mm_of_successes": float(np.max(np.array(res["t_mm"])[ok])) if ok.any() else None,
            "max_r_err_deg_of_successes": float(np.max(np.array(res["r_deg"])[ok])) if ok.any() else None,
        }
    g, r = out["grouping"], out["ransac"]
    out["peer"] = "open3d registration_ransac_based_on_feature_matching (tutorial parameters) + same ICP"
    out["time_ratio_vs_peer"] = g["median_ms"] / r["median_ms"]
    out["success_ratio_vs_peer"] = g["success_rate"] / r["success_rate"] if r["success_rate"] else None
    out["budget_ms"] = 300.0
    out["within_budget"] = g["median_ms"] <= 300.0
    out["within_budget_cpu"] = g["median_cpu_ms"] <= 300.0
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--voxel", type=float, default=0.005)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    payload = {
        "benchmark": "perception",
        "machine": {"cpus": __import__("os").cpu_count(), "python": platform.python_version(),
                    "threads": os.environ["OMP_NUM_THREADS"],
                    "note": "shared, loaded machine: wall times are noisy; *_cpu_ms is this process's CPU time"},
        "locate": bench_locate(),
        "recognize": bench_recognize(args.trials, args.voxel, args.seed),
    }
    print(json.dumps(payload))


if __name__ == "__main__":
    main()
