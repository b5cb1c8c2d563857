"""One RGB-D frame + a colour → :class:`~kinesym.types.ObjectObservation` (the paper's sensing).

Following §II-A of the paper: the pure-coloured object is segmented by colour; the 3D
*centroid* is the point seen at the mask's pixel centroid (back-projected with a robust
depth: the median of valid object depths near that pixel, or the nearest valid object pixel
if the neighbourhood is all holes); the grasp comes from the object's contour
(:func:`kinesym.grasp.plan_grasp`, in pixels) and each contact is lifted to 3D with depth
taken from the object itself — silhouette pixels often carry the background's depth, so
the lift steps inward along the contact's normal to eroded-mask pixels with valid depth.
With a ``model``, correspondence grouping (:func:`~kinesym.perception.recognize.recognize`)
on the cloud around the object gives its 6-DoF ``pose``, and that pose filters the object's
cloud (points farther than ``2 v`` from the posed model are dropped), as the paper does.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np
from scipy.spatial import cKDTree

from kinesym.errors import FrameError, ObjectNotFound
from kinesym.grasp import plan_grasp
from kinesym.perception.camera import backproject, depth_near, point_cloud, valid_depth
from kinesym.perception.recognize import as_model, recognize
from kinesym.perception.segment import HSVRange, Segmentation, segment
from kinesym.types import GraspPair, ObjectObservation, RGBDFrame


def _lift_contact(p_px: np.ndarray, n_px: np.ndarray, depth: np.ndarray, inner: np.ndarray,
                  K: np.ndarray, max_steps: int) -> tuple[np.ndarray, int]:
    """3D point at contact pixel ``p_px`` with depth from the object, stepping along ``-n_px``.

    Returns the point (3,) and how many pixels inward the depth came from. The depth is the
    median of the first three valid interior pixels met along the inward normal.
    """
    H, W = depth.shape
    d = -np.asarray(n_px, float) / max(float(np.linalg.norm(n_px)), 1e-12)
    found: list[float] = []
    first = -1
    for k in range(max_steps + 1):
        c, r = (int(round(x)) for x in np.asarray(p_px, float) + k * d)
        if 0 <= r < H and 0 <= c < W and inner[r, c]:
            found.append(float(depth[r, c]))
            first = k if first < 0 else first
            if len(found) == 3:
                break
    if found:
        z = float(np.median(found))
    else:  # thin object or odd normal: nearest interior depth
        z = depth_near(depth, float(p_px[0]), float(p_px[1]), inner)
    return backproject(np.array([p_px[0]]), np.array([p_px[1]]), np.array([z]), K)[0], first


def _grasp(seg: Segmentation, frame: RGBDFrame, support: np.ndarray, z_ref: float,
           max_width_m: float | None, options: dict[str, Any]) -> tuple[GraspPair, np.ndarray, list[int]]:
    opts = dict(options)
    if max_width_m is not None and "max_width" not in opts:
        opts["max_width"] = float(frame.K[0, 0] * max_width_m / z_ref)  # metres → pixels at the object
    pair = plan_grasp(seg.contour_px, **opts)
    inner = cv2.erode(support.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    if not inner.any():
        inner = support
    reach = max(8, int(0.5 * np.sqrt(seg.area_px)))
    pts, steps = [], []
    for p_px, n_px in ((pair.p1, pair.n1), (pair.p2, pair.n2)):
        pt, k = _lift_contact(p_px, n_px, frame.depth, inner, frame.K, reach)
        pts.append(pt)
        steps.append(k)
    return pair, np.stack(pts), steps


def _recognize_pose(frame: RGBDFrame, centroid: np.ndarray, model: Any, voxel_size: float,
                    seed: int) -> tuple[np.ndarray, float, Any]:
    prepared = as_model(model, voxel_size=voxel_size)
    scene, _ = point_cloud(frame.depth, frame.K)
    crop = scene[np.linalg.norm(scene - centroid, axis=1) < 1.5 * prepared.radius + 4.0 * prepared.voxel_size]
    pose, fitness = recognize(crop, prepared, seed=seed)
    return pose, fitness, prepared


def locate(
    frame: RGBDFrame,
    color: str | HSVRange,
    *,
    model: Any = None,
    plan: bool = True,
    max_width_m: float | None = None,
    grasp_options: dict[str, Any] | None = None,
    kernel_px: int = 3,
    min_area_px: int = 20,
    depth_radius_px: int = 3,
    voxel_size: float = 0.005,
    seed: int = 0,
) -> ObjectObservation:
    """Find the ``color`` object in ``frame``: centroid, mask, contour, grasp, and optional pose.

    Parameters
    ----------
    frame : RGBDFrame
        Registered colour + depth (metres, 0/NaN holes) with intrinsics and camera pose.
    color : str or HSVRange
        Preset name (``red``, ``green``, ``blue``, ``yellow``, ``orange``, ``purple``) or a range.
    model : ndarray (M, 3), ObjectModel, or Open3D cloud / mesh, optional
        Known object model (its own frame, metres). If given, correspondence grouping fills
        ``pose`` (model → camera) and filters the object's cloud with it. Prepare it once with
        :meth:`ObjectModel.from_points <kinesym.perception.model.ObjectModel.from_points>`
        for repeated frames (preparation takes ~0.3 s; the recognition itself ~0.2–0.4 s).
    plan : bool
        Plan the grasp (``False`` leaves ``grasp=None`` and NaN ``grasp_points``).
    max_width_m : float, optional
        Gripper opening in metres, converted to pixels at the object's depth for the planner.
    grasp_options : dict, optional
        Further keyword arguments of :func:`kinesym.grasp.plan_grasp` (``order``, ``friction``, ...).
    kernel_px, min_area_px : int
        Segmentation clean-up kernel and smallest blob (:func:`~kinesym.perception.segment.segment`).
    depth_radius_px : int
        Half-size of the window whose median object depth lifts the pixel centroid.
    voxel_size : float
        Recognition voxel, metres (only with ``model``).
    seed : int
        Seed for the recognition's random steps.

    Returns
    -------
    ObjectObservation
        In the camera's optical frame; ``extra`` holds ``pixel_centroid`` (u, v),
        ``cloud_centroid`` (3,), ``n_components``, ``area_px``, ``n_cloud_points``,
        ``lift_steps_px`` and, with a model, ``fitness``.

    Raises
    ------
    FrameError
        ``frame`` is not an RGBDFrame or its depth has no valid pixel.
    ObjectNotFound
        No blob of the colour, or no valid depth on it.
    NoGraspFound, ContourError
        From the grasp planner (``plan=True``).
    RecognitionError
        The model could not be registered (``model`` given).
    """
    if not isinstance(frame, RGBDFrame):
        raise FrameError(f"frame must be an RGBDFrame, got {type(frame).__name__}")
    with np.errstate(invalid="ignore"):
        if not np.any(frame.depth > 0):
            raise FrameError("depth has no valid pixel (all holes)")
    seg = segment(frame.rgb, color, kernel_px=kernel_px, min_area_px=min_area_px)
    (c0, r0), (c1, r1) = seg.contour_px.min(axis=0).astype(int), seg.contour_px.max(axis=0).astype(int) + 1
    support = np.zeros_like(seg.mask)
    support[r0:r1, c0:c1] = seg.mask[r0:r1, c0:c1] & valid_depth(frame.depth[r0:r1, c0:c1])
    if not support.any():
        raise ObjectNotFound(f"the {seg.color.name} object ({seg.area_px} px) has no valid depth")
    u, v = seg.pixel_centroid
    z = depth_near(frame.depth, u, v, support, radius_px=depth_radius_px)
    centroid = backproject(np.array([u]), np.array([v]), np.array([z]), frame.K)[0]
    cloud, _ = point_cloud(frame.depth, frame.K, support)
    extra: dict[str, Any] = {
        "pixel_centroid": seg.pixel_centroid.copy(),
        "n_components": seg.n_components,
        "area_px": seg.area_px,
        "n_cloud_points": int(cloud.shape[0]),
    }
    pose = None
    if model is not None:
        pose, fitness, prepared = _recognize_pose(frame, cloud.mean(axis=0), model, voxel_size, seed)
        posed = prepared.points @ pose[:3, :3].T + pose[:3, 3]
        near, _ = cKDTree(posed).query(cloud, distance_upper_bound=2.0 * prepared.voxel_size)
        kept = cloud[np.isfinite(near)]
        cloud = kept if kept.shape[0] else cloud
        extra.update(fitness=fitness, n_filtered_points=int(kept.shape[0]))
    extra["cloud_centroid"] = cloud.mean(axis=0)
    grasp, grasp_points = None, np.full((2, 3), np.nan)
    if plan:
        grasp, grasp_points, steps = _grasp(seg, frame, support, z, max_width_m, grasp_options or {})
        extra["lift_steps_px"] = steps
    return ObjectObservation(
        color=seg.color.name, centroid=centroid, mask=seg.mask, contour_px=seg.contour_px, grasp=grasp,
        grasp_points=grasp_points, pose=pose, frame="camera", T_world_camera=frame.T_world_camera, extra=extra,
    )
