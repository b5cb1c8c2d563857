"""Recognise a known object model in a scene cloud by correspondence grouping (Open3D).

The paper (§II-A) recognises the object "by correspondence grouping" and uses that pose
to filter the point cloud. The pipeline here:

1. the model is prepared once (:class:`~kinesym.perception.model.ObjectModel`): FPFH
   descriptors of its visible part from a dozen viewpoints (Rusu et al., ICRA 2009);
2. the scene (in the sensor's frame) is voxel down-sampled, its dominant plane (a table) is
   dropped, and it gets normals oriented towards the sensor and FPFH descriptors;
3. correspondences: every scene keypoint to its nearest model descriptor, best first;
4. geometric-consistency grouping (:mod:`kinesym.perception.grouping`, Chen & Bhanu 2007,
   with the normal-angle test of point-pair features) gives pose hypotheses — or, as the
   peer/baseline, Open3D's ``registration_ransac_based_on_feature_matching``;
5. hypotheses are ranked by visibility-aware support, the best few refined by coarse
   point-to-plane ICP (Chen & Medioni 1992) on the keypoints, and the winner by a fine ICP at
   ``v / 2`` against the dense scene cropped around it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from kinesym.errors import InvalidParameterError, RecognitionError
from kinesym.perception.grouping import group_correspondences
from kinesym.perception.model import (
    ObjectModel,
    as_model,
    check_points,
    cloud,
    describe,
    estimate_normals,
    grid_subset,
    open3d,
)

METHODS = ("grouping", "ransac")
__all__ = ["METHODS", "ObjectModel", "Recognition", "as_model", "open3d", "recognize", "recognize_detailed"]


@dataclass(frozen=True, eq=False)
class Recognition:
    """Everything :func:`recognize_detailed` found.

    Attributes
    ----------
    pose : ndarray, shape (4, 4)
        Model → scene transform (the object's pose in the scene cloud's frame).
    fitness : float
        Fraction of model points with a scene point within ``voxel_size`` after ICP
        (Open3D's ICP fitness; a single view sees roughly 0.3–0.5 of a closed object).
    inlier_rmse : float
        RMS distance of those inliers, metres.
    n_correspondences : int
    n_inliers : int
        Correspondences the coarse hypothesis explains.
    n_clusters : int
        Consistent clusters found (0 for ``method="ransac"``).
    method : str
    """

    pose: np.ndarray
    fitness: float
    inlier_rmse: float
    n_correspondences: int
    n_inliers: int
    n_clusters: int
    method: str


def _view_support(T: np.ndarray, model: ObjectModel, tree: cKDTree, v: float,
                  self_occlusion: bool = False) -> tuple[int, int]:
    """Model points facing the sensor (at the origin) under pose ``T`` that have a scene
    keypoint within ``1.5 v`` (hits), and those that have none (misses).

    With ``self_occlusion``, facing points hidden behind the model itself are left out too: a
    z-buffer over rays binned at ``1.5 v`` (at the model's mean depth) keeps the points within
    ``1.5 v`` of the nearest one in their bin.
    """
    P = np.asarray(model.down.points) @ T[:3, :3].T + T[:3, 3]
    N = np.asarray(model.down.normals) @ T[:3, :3].T
    P = P[np.einsum("ij,ij->i", N, -P) > 0.0]
    if self_occlusion and P.shape[0] and np.all(P[:, 2] > 0):
        cell = 1.5 * v / float(P[:, 2].mean())
        _, bin_id = np.unique(np.floor(P[:, :2] / P[:, 2:3] / cell).astype(np.int64), axis=0, return_inverse=True)
        near = np.full(int(bin_id.max()) + 1, np.inf)
        np.minimum.at(near, bin_id.ravel(), P[:, 2])
        P = P[P[:, 2] <= near[bin_id.ravel()] + 1.5 * v]
    hit = np.isfinite(tree.query(P, distance_upper_bound=1.5 * v)[0])
    return int(hit.sum()), int((~hit).sum())


def _view_score(T: np.ndarray, model: ObjectModel, tree: cKDTree, v: float) -> float:
    """Visibility-aware support of a pose: hits minus half the misses (:func:`_view_support`)."""
    hit, miss = _view_support(T, model, tree, v)
    return hit - 0.5 * miss


#: A refined pose leaving more than this share of its sensor-facing model points unexplained
#: is suspect (on the box scenes right poses leave <= 1.5 %, face-slid wrong ones >= 9 %)...
MAX_MISS_FRACTION = 0.05
#: ... and then up to this many further hypotheses are refined, until one is not.
EXTRA_REFINE = 12


def _coarse_grouping(model: ObjectModel, scene_down: Any, keys: np.ndarray, scene_feats: np.ndarray, gc_size: float,
                     min_cluster: int, max_correspondences: int, n_verify: int = 20) -> tuple[list[np.ndarray], int, int, int]:
    """Geometric-consistency hypotheses: the ``n_verify`` with most inlier correspondences,
    re-ranked by :func:`_view_score`."""
    v = model.voxel_size
    dist, idx = cKDTree(model.features).query(scene_feats, k=1)
    order = np.argsort(dist, kind="stable")[:max_correspondences]
    match, scene_idx = idx[order], keys[order]
    hyps = group_correspondences(
        model.keypoints[match], np.asarray(scene_down.points)[scene_idx], eps=gc_size, inlier_m=2.0 * v,
        min_size=min_cluster, model_normals=model.normals[match],
        scene_normals=np.asarray(scene_down.normals)[scene_idx],
    )
    if not hyps:
        raise RecognitionError(f"no geometrically consistent cluster of >= {min_cluster} correspondences")
    tree = cKDTree(np.asarray(scene_down.points))
    best = hyps[:n_verify]  # sorted by inlier count; only the best-supported are verified
    scores = np.array([_view_score(h.transform, model, tree, v) for h in best])
    ranked = np.argsort(-scores, kind="stable")
    return [best[i].transform for i in ranked], len(order), int(best[ranked[0]].inliers.size), len(hyps)


def _coarse_ransac(model: ObjectModel, scene_down: Any, keys: np.ndarray, scene_feats: np.ndarray) -> tuple[list[np.ndarray], int, int, int]:
    """Open3D's feature-matching RANSAC with the parameters of its global-registration tutorial,
    on the same view-based descriptors."""
    reg = open3d().pipelines.registration
    src_f, dst_f = reg.Feature(), reg.Feature()
    src_f.data = np.ascontiguousarray(model.features.T)
    dst_f.data = np.ascontiguousarray(scene_feats.T)
    dist = 1.5 * model.voxel_size
    res = reg.registration_ransac_based_on_feature_matching(
        cloud(model.keypoints), scene_down.select_by_index(keys), src_f, dst_f, True, dist,
        reg.TransformationEstimationPointToPoint(False), 3,
        [reg.CorrespondenceCheckerBasedOnEdgeLength(0.9), reg.CorrespondenceCheckerBasedOnDistance(dist)],
        reg.RANSACConvergenceCriteria(100000, 0.999),
    )
    return [np.asarray(res.transformation).copy()], len(model.features), len(res.correspondence_set), 0


def _scene_keypoints(scene: np.ndarray, v: float, model_radius: float, remove_plane: bool,
                     keypoint_cell: float) -> tuple[Any, np.ndarray, np.ndarray]:
    """Down-sampled scene (normals towards the sensor), its keypoint indices (one per
    ``keypoint_cell`` voxel) and their FPFH. The dominant plane (a table) is dropped first if
    it spans more than the model's diameter — no face of the object can."""
    down = cloud(scene).voxel_down_sample(v)
    if remove_plane and len(down.points) > 100:
        _, inl = down.segment_plane(distance_threshold=1.5 * v, ransac_n=3, num_iterations=200)
        plane = np.asarray(down.points)[inl]
        if len(inl) > 3 and np.linalg.norm(plane.max(axis=0) - plane.min(axis=0)) > 2.2 * model_radius:
            down = down.select_by_index(inl, invert=True)
    if len(down.points) < 10:
        raise RecognitionError("the scene has fewer than 10 points off its dominant plane")
    keys = grid_subset(np.asarray(down.points), keypoint_cell) if keypoint_cell > v else np.arange(len(down.points))
    return down, keys, describe(down, v, viewpoint=np.zeros(3), indices=keys)


def _pick(model: ObjectModel, scene_down: Any, starts: list[np.ndarray], n_refine: int) -> np.ndarray:
    """Coarse point-to-plane ICP (``2 v``, keypoints) from the ``n_refine`` best starts; the
    result with the best :func:`_view_score` wins.

    If the winner so far leaves more than :data:`MAX_MISS_FRACTION` of its sensor-facing model
    points without scene support, up to :data:`EXTRA_REFINE` further starts are refined until
    one does not. On objects with flat faces (a box) FPFH hardly tells the faces apart, the
    best-supported clusters often pair the wrong faces, and the ICP from them slides along
    the faces into a local minimum (the right pose turned by ~90°, off by about half the
    difference of two edges) that explains most of the scene but not the model's own visible
    faces; the right basin is reached from a hypothesis further down the list. If none passes,
    the winner re-oriented by :func:`_reorientations` (best :data:`N_REORIENT`) is refined too.
    """
    reg = open3d().pipelines.registration
    v = model.voxel_size
    tree = cKDTree(np.asarray(scene_down.points))
    best, best_score, best_ok = starts[0], -np.inf, False
    for k, T0 in enumerate(starts[:n_refine + EXTRA_REFINE]):
        if k >= n_refine and best_ok:
            break
        res = reg.registration_icp(model.down, scene_down, 2.0 * v, T0, reg.TransformationEstimationPointToPlane(),
                                   reg.ICPConvergenceCriteria(max_iteration=20))
        T = np.asarray(res.transformation).copy()
        score = _view_score(T, model, tree, v)
        if score > best_score:
            hit, miss = _view_support(T, model, tree, v, self_occlusion=True)
            best, best_score, best_ok = T, score, miss <= MAX_MISS_FRACTION * max(hit + miss, 1)
    if not best_ok:  # no hypothesis explains the visible faces: try the winner re-oriented
        for T0 in _reorientations(model, scene_down, best, tree, v)[:N_REORIENT]:
            res = reg.registration_icp(model.down, scene_down, 2.0 * v, T0, reg.TransformationEstimationPointToPlane(),
                                       reg.ICPConvergenceCriteria(max_iteration=20))
            T = np.asarray(res.transformation).copy()
            score = _view_score(T, model, tree, v)
            if score > best_score:
                best, best_score = T, score
    return best


#: Re-oriented starts (:func:`_reorientations`) refined when no hypothesis passed the miss test.
N_REORIENT = 4


def _cube_group() -> np.ndarray:
    """The 24 proper rotations mapping the coordinate axes onto themselves, identity first, (24, 3, 3)."""
    out = []
    for perm in ((0, 1, 2), (1, 2, 0), (2, 0, 1), (1, 0, 2), (0, 2, 1), (2, 1, 0)):
        for signs in np.ndindex(2, 2, 2):
            Q = np.zeros((3, 3))
            Q[np.arange(3), perm] = 1.0 - 2.0 * np.asarray(signs)
            if np.linalg.det(Q) > 0:
                out.append(Q)
    return np.asarray(out)


def _reorientations(model: ObjectModel, scene_down: Any, T: np.ndarray, tree: cKDTree, v: float) -> list[np.ndarray]:
    """Starts from pose ``T`` turned about the model's centroid by the 23 non-trivial rotations
    of the cube group in the model's principal-axis frame (the face permutations of its
    bounding box: a face-slid box pose is one of them away from the right one), each shifted
    so that its sensor-facing points share the centroid of the scene points around it; best
    :func:`_view_score` first."""
    c = model.points.mean(axis=0)
    E = np.linalg.eigh(np.cov((model.points - c).T))[1]
    scene = np.asarray(scene_down.points)
    centre = T[:3, :3] @ c + T[:3, 3]
    near = scene[np.linalg.norm(scene - centre, axis=1) < model.radius + 2.0 * v]
    P, N = np.asarray(model.down.points), np.asarray(model.down.normals)
    starts, scores = [], []
    for Q in _cube_group()[1:]:
        S = np.eye(4)
        S[:3, :3] = T[:3, :3] @ E @ Q @ E.T
        S[:3, 3] = centre - S[:3, :3] @ c
        Pw = P @ S[:3, :3].T + S[:3, 3]
        facing = np.einsum("ij,ij->i", N @ S[:3, :3].T, -Pw) > 0.0
        if near.shape[0] and facing.any():
            S[:3, 3] += near.mean(axis=0) - Pw[facing].mean(axis=0)
        starts.append(S)
        scores.append(_view_score(S, model, tree, v))
    return [starts[i] for i in np.argsort(-np.asarray(scores), kind="stable")]


def _refine(model: ObjectModel, scene_pts: np.ndarray, T0: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Fine point-to-plane ICP (threshold ``v``) at resolution ``v / 2`` against the scene
    cropped to the model's bounding sphere around ``T0``."""
    reg = open3d().pipelines.registration
    v = model.voxel_size
    centre = T0[:3, :3] @ model.points.mean(axis=0) + T0[:3, 3]
    near = scene_pts[np.linalg.norm(scene_pts - centre, axis=1) < model.radius + 3.0 * v]
    if near.shape[0] < 10:
        raise RecognitionError("the coarse pose puts the model where the scene has no points")
    target = cloud(near).voxel_down_sample(v / 2.0)
    estimate_normals(target, v)
    res = reg.registration_icp(model.dense, target, v, T0, reg.TransformationEstimationPointToPlane(),
                               reg.ICPConvergenceCriteria(max_iteration=30))
    return np.asarray(res.transformation).copy(), float(res.fitness), float(res.inlier_rmse)


def recognize_detailed(
    scene_points: np.ndarray,
    model_points: Any,
    *,
    voxel_size: float = 0.005,
    method: str = "grouping",
    gc_size: float | None = None,
    min_cluster: int = 5,
    min_fitness: float = 0.1,
    remove_plane: bool = True,
    n_refine: int = 3,
    max_correspondences: int = 3000,
    keypoint_voxels: float = 1.5,
    seed: int = 0,
) -> Recognition:
    """Like :func:`recognize`, returning a :class:`Recognition` with diagnostics."""
    if method not in METHODS:
        raise InvalidParameterError(f"method must be one of {METHODS}, got {method!r}")
    if not voxel_size > 0:
        raise InvalidParameterError(f"voxel_size must be positive, got {voxel_size}")
    scene = check_points(scene_points, "scene_points")
    try:
        return _recognize(scene, as_model(model_points, voxel_size=voxel_size), method, gc_size, min_cluster,
                          min_fitness, remove_plane, n_refine, max_correspondences, keypoint_voxels, seed)
    except RuntimeError as exc:  # Open3D / Qhull on degenerate geometry
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RecognitionError(f"Open3D failed on this scene/model: {first}") from None


def _recognize(scene: np.ndarray, model: ObjectModel, method: str, gc_size: float | None, min_cluster: int,
               min_fitness: float, remove_plane: bool, n_refine: int, max_correspondences: int,
               keypoint_voxels: float, seed: int) -> Recognition:
    v = model.voxel_size
    open3d().utility.random.seed(int(seed))
    scene_down, keys, scene_feats = _scene_keypoints(scene, v, model.radius, remove_plane, keypoint_voxels * v)
    if method == "grouping":
        starts, n_corr, n_in, n_cl = _coarse_grouping(model, scene_down, keys, scene_feats, gc_size or 2.0 * v,
                                                      min_cluster, max_correspondences)
    else:
        starts, n_corr, n_in, n_cl = _coarse_ransac(model, scene_down, keys, scene_feats)
    T, fitness, rmse = _refine(model, scene, _pick(model, scene_down, starts, n_refine))
    if fitness < min_fitness:
        raise RecognitionError(f"best pose explains only {fitness:.1%} of the model (min_fitness {min_fitness:.1%})")
    return Recognition(T, fitness, rmse, n_corr, n_in, n_cl, method)


def recognize(
    scene_points: np.ndarray,
    model_points: Any,
    *,
    voxel_size: float = 0.005,
    method: str = "grouping",
    gc_size: float | None = None,
    min_cluster: int = 5,
    min_fitness: float = 0.1,
    remove_plane: bool = True,
    n_refine: int = 3,
    max_correspondences: int = 3000,
    keypoint_voxels: float = 1.5,
    seed: int = 0,
) -> tuple[np.ndarray, float]:
    """Find a known object in a scene cloud: 6-DoF pose and fit.

    Parameters
    ----------
    scene_points : ndarray, shape (N, 3)
        Scene cloud in the sensor's frame (sensor at the origin: scene normals and the
        visibility check need it), metres; non-finite rows are dropped.
    model_points : ndarray (M, 3), ObjectModel, or Open3D PointCloud / TriangleMesh
        The object in its own frame. Prepare an :class:`ObjectModel` once for repeated calls.
    voxel_size : float
        Down-sampling voxel ``v``, metres (ignored for a prepared model, which has its own).
    method : {"grouping", "ransac"}
        Coarse alignment: geometric-consistency grouping (default) or Open3D's RANSAC.
    gc_size : float, optional
        Consistency tolerance of the grouping, metres (default ``2 v``).
    min_cluster : int
        Smallest consistent cluster accepted as a hypothesis.
    min_fitness : float
        Reject the result if fewer model points than this fraction find a scene neighbour.
    remove_plane : bool
        Drop the scene's dominant plane (the table) before describing it, if that plane
        spans more than the model's diameter; the ICP still sees the full cloud.
    n_refine : int
        Coarse ICP refines this many of the best grouping hypotheses; the one with the best
        visibility-aware support (model points facing the sensor that the scene explains,
        minus half of those it does not) goes on to the fine ICP.
    max_correspondences : int
        Only this many correspondences, lowest descriptor distance first, are grouped.
    keypoint_voxels : float
        Scene descriptors are computed at one keypoint per ``keypoint_voxels * v`` cell
        (1 = every down-sampled point); their neighbourhoods use every point.
    seed : int
        Seed of Open3D's random generator (plane RANSAC, and the RANSAC baseline).

    Returns
    -------
    pose : ndarray, shape (4, 4)
        Model → scene transform.
    fitness : float
        Fraction of model points within ``v`` of the scene after ICP.

    Raises
    ------
    RecognitionError
        If no consistent hypothesis exists or the fit is below ``min_fitness``.
    """
    r = recognize_detailed(scene_points, model_points, voxel_size=voxel_size, method=method, gc_size=gc_size,
                           min_cluster=min_cluster, min_fitness=min_fitness, remove_plane=remove_plane, n_refine=n_refine,
                           max_correspondences=max_correspondences, keypoint_voxels=keypoint_voxels,
                           seed=seed)
    return r.pose, r.fitness
