"""Recognise a known object model in a scene cloud by correspondence grouping (Open3D).

The paper (§II-A) recognises the object "by correspondence grouping" and uses that pose
to filter the point cloud. The pipeline here:

1. voxel down-sampling of model and scene (Open3D);
2. normals (PCA over a ``2 v`` ball), oriented outward for the model and towards the sensor
   (the origin of the optical frame) for the scene, so both sides agree;
3. FPFH descriptors over a ``5 v`` ball (Rusu, Blodow & Beetz, "Fast Point Feature
   Histograms (FPFH) for 3D registration", ICRA 2009);
4. correspondences: every model keypoint to its nearest scene descriptor, sorted by
   descriptor distance;
5. geometric-consistency grouping (:mod:`kinesym.perception.grouping`, Chen & Bhanu 2007)
   — or, as the peer/baseline, Open3D's ``registration_ransac_based_on_feature_matching``;
6. point-to-plane ICP refinement (Chen & Medioni 1992), coarse (``2 v``) then fine (``v``),
   on model and scene re-sampled at ``v / 2``, the scene cropped around the hypothesis.

Open3D is imported lazily: a missing native dependency (Debian's ``libusb-1.0-0``) becomes a
:class:`~kinesym.errors.DependencyError` that says what to install.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from kinesym.errors import DependencyError, InvalidParameterError, RecognitionError
from kinesym.perception.grouping import group_correspondences

METHODS = ("grouping", "ransac")
#: FPFH support radius in voxels, and the neighbour cap of its search.
FPFH_RADIUS, FPFH_MAX_NN = 5.0, 100


def open3d() -> Any:
    """Import Open3D, or raise :class:`DependencyError` naming the library and libusb."""
    try:
        import open3d as o3d
    except (ImportError, OSError) as exc:  # OSError: libusb-1.0.so.0 missing
        raise DependencyError(
            f"Open3D could not be loaded ({exc}); install the 'open3d-cpu' wheel and Debian's "
            "libusb-1.0-0 (apt-get install libusb-1.0-0)"
        ) from exc
    return o3d


def _check_points(points: Any, name: str, min_points: int = 10) -> np.ndarray:
    a = np.asarray(points, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3:
        raise InvalidParameterError(f"{name} must have shape (N, 3), got {a.shape}")
    a = a[np.all(np.isfinite(a), axis=1)]
    if a.shape[0] < min_points:
        raise InvalidParameterError(f"{name} has {a.shape[0]} finite points, need at least {min_points}")
    return a


def _cloud(points: np.ndarray) -> Any:
    o3d = open3d()
    pcd = o3d.geometry.PointCloud()
    pcd.points = o3d.utility.Vector3dVector(points)
    return pcd


def _describe(pcd: Any, voxel: float, *, outward_from: np.ndarray | None) -> np.ndarray:
    """Estimate oriented normals on ``pcd`` in place and return its FPFH, shape (N, 33)."""
    o3d = open3d()
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=2.0 * voxel, max_nn=30))
    if outward_from is None:
        pcd.orient_normals_towards_camera_location(np.zeros(3))
    else:
        pts, nrm = np.asarray(pcd.points), np.asarray(pcd.normals)
        flip = np.einsum("ij,ij->i", nrm, pts - outward_from) < 0
        nrm[flip] *= -1.0
        pcd.normals = o3d.utility.Vector3dVector(nrm)
    fpfh = o3d.pipelines.registration.compute_fpfh_feature(
        pcd, o3d.geometry.KDTreeSearchParamHybrid(radius=FPFH_RADIUS * voxel, max_nn=FPFH_MAX_NN)
    )
    return np.asarray(fpfh.data).T.copy()


@dataclass(frozen=True, eq=False)
class ObjectModel:
    """A model prepared once for repeated recognition.

    Attributes
    ----------
    points : ndarray, shape (M, 3)
        Dense model points in the model's own frame, metres.
    voxel_size : float
        Down-sampling voxel edge ``v``, metres.
    keypoints : ndarray, shape (m, 3)
        Down-sampled points carrying descriptors.
    features : ndarray, shape (m, 33)
        FPFH of the keypoints.
    radius : float
        Largest distance of a model point from the model's centroid, metres.
    """

    points: np.ndarray
    voxel_size: float
    keypoints: np.ndarray
    features: np.ndarray
    radius: float
    _down: Any
    _dense: Any

    @classmethod
    def from_points(cls, points: np.ndarray, *, voxel_size: float = 0.005) -> ObjectModel:
        """Prepare a model from surface points, shape (M, 3); normals point away from the centroid
        (right for convex / star-shaped objects)."""
        if not voxel_size > 0:
            raise InvalidParameterError(f"voxel_size must be positive, got {voxel_size}")
        pts = _check_points(points, "model_points")
        centre = pts.mean(axis=0)
        down = _cloud(pts).voxel_down_sample(voxel_size)
        feats = _describe(down, voxel_size, outward_from=centre)
        dense = _cloud(pts).voxel_down_sample(voxel_size / 2.0)
        dense.estimate_normals(open3d().geometry.KDTreeSearchParamHybrid(radius=2.0 * voxel_size, max_nn=30))
        radius = float(np.max(np.linalg.norm(pts - centre, axis=1)))
        return cls(pts, float(voxel_size), np.asarray(down.points).copy(), feats, radius, down, dense)


def as_model(model: Any, *, voxel_size: float = 0.005, n_samples: int = 5000) -> ObjectModel:
    """An :class:`ObjectModel` from a model, an (M, 3) array, or an Open3D cloud / triangle mesh."""
    if isinstance(model, ObjectModel):
        return model
    o3d = open3d()
    if isinstance(model, o3d.geometry.TriangleMesh):
        model = np.asarray(model.sample_points_uniformly(number_of_points=n_samples).points)
    elif isinstance(model, o3d.geometry.PointCloud):
        model = np.asarray(model.points)
    return ObjectModel.from_points(model, voxel_size=voxel_size)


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
        Consistent clusters evaluated (0 for ``method="ransac"``).
    method : str
    """

    pose: np.ndarray
    fitness: float
    inlier_rmse: float
    n_correspondences: int
    n_inliers: int
    n_clusters: int
    method: str


def _coarse_grouping(model: ObjectModel, scene_kp: np.ndarray, scene_feats: np.ndarray, v: float,
                     gc_size: float, min_cluster: int) -> tuple[np.ndarray, int, int, int]:
    """Best grouping hypothesis, verified by how many model keypoints land on scene keypoints."""
    dist, idx = cKDTree(scene_feats).query(model.features, k=1)
    order = np.argsort(dist, kind="stable")
    m_pts, s_pts = model.keypoints[order], scene_kp[idx[order]]
    hyps = group_correspondences(m_pts, s_pts, eps=gc_size, inlier_m=2.0 * v, min_size=min_cluster)
    if not hyps:
        raise RecognitionError(f"no geometrically consistent cluster of >= {min_cluster} correspondences")
    tree = cKDTree(scene_kp)
    scores = [
        np.count_nonzero(tree.query(model.keypoints @ h.transform[:3, :3].T + h.transform[:3, 3],
                                    distance_upper_bound=1.5 * v)[0] < np.inf)
        for h in hyps
    ]
    best = hyps[int(np.argmax(scores))]
    return best.transform, len(order), int(best.inliers.size), len(hyps)


def _scene_keypoints(scene: np.ndarray, v: float, model_radius: float, remove_plane: bool) -> Any:
    """Down-sampled scene; its dominant plane (a table) is dropped if it spans more than the
    model's diameter — no face of the object can."""
    down = _cloud(scene).voxel_down_sample(v)
    if remove_plane and len(down.points) > 100:
        _, inl = down.segment_plane(distance_threshold=1.5 * v, ransac_n=3, num_iterations=200)
        plane = np.asarray(down.points)[inl]
        if len(inl) > 3 and np.linalg.norm(plane.max(axis=0) - plane.min(axis=0)) > 2.2 * model_radius:
            down = down.select_by_index(inl, invert=True)
    if len(down.points) < 10:
        raise RecognitionError("the scene has fewer than 10 points off its dominant plane")
    return down


def _coarse_ransac(model: ObjectModel, scene_down: Any, scene_feats: np.ndarray, v: float) -> tuple[np.ndarray, int, int, int]:
    """Open3D's feature-matching RANSAC with the parameters of its global-registration tutorial."""
    o3d = open3d()
    reg = o3d.pipelines.registration
    src_f, dst_f = reg.Feature(), reg.Feature()
    src_f.data = np.ascontiguousarray(model.features.T)
    dst_f.data = np.ascontiguousarray(scene_feats.T)
    dist = 1.5 * v
    res = reg.registration_ransac_based_on_feature_matching(
        model._down, scene_down, src_f, dst_f, True, dist,
        reg.TransformationEstimationPointToPoint(False), 3,
        [reg.CorrespondenceCheckerBasedOnEdgeLength(0.9), reg.CorrespondenceCheckerBasedOnDistance(dist)],
        reg.RANSACConvergenceCriteria(100000, 0.999),
    )
    return np.asarray(res.transformation).copy(), len(model.features), len(res.correspondence_set), 0


def _refine(model: ObjectModel, scene_pts: np.ndarray, T0: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Point-to-plane ICP, coarse (2 v) then fine (v), at resolution v / 2 against the scene
    cropped to the model's bounding sphere around ``T0``."""
    o3d = open3d()
    reg = o3d.pipelines.registration
    v = model.voxel_size
    centre = T0[:3, :3] @ model.points.mean(axis=0) + T0[:3, 3]
    near = scene_pts[np.linalg.norm(scene_pts - centre, axis=1) < model.radius + 3.0 * v]
    if near.shape[0] < 10:
        raise RecognitionError("the coarse pose puts the model where the scene has no points")
    target = _cloud(near).voxel_down_sample(v / 2.0)
    target.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=2.0 * v, max_nn=30))
    T = T0
    res = None
    for thr, iters in ((2.0 * v, 30), (v, 30)):
        res = reg.registration_icp(model._dense, target, thr, T, reg.TransformationEstimationPointToPlane(),
                                   reg.ICPConvergenceCriteria(max_iteration=iters))
        T = np.asarray(res.transformation).copy()
    return T, float(res.fitness), float(res.inlier_rmse)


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
    seed: int = 0,
) -> Recognition:
    """Like :func:`recognize`, returning a :class:`Recognition` with diagnostics."""
    if method not in METHODS:
        raise InvalidParameterError(f"method must be one of {METHODS}, got {method!r}")
    if not voxel_size > 0:
        raise InvalidParameterError(f"voxel_size must be positive, got {voxel_size}")
    model = as_model(model_points, voxel_size=voxel_size)
    v = model.voxel_size
    scene = _check_points(scene_points, "scene_points")
    o3d = open3d()
    o3d.utility.random.seed(int(seed))
    scene_down = _scene_keypoints(scene, v, model.radius, remove_plane)
    scene_feats = _describe(scene_down, v, outward_from=None)
    scene_kp = np.asarray(scene_down.points)
    if method == "grouping":
        T0, n_corr, n_in, n_cl = _coarse_grouping(model, scene_kp, scene_feats, v, gc_size or 2.0 * v, min_cluster)
    else:
        T0, n_corr, n_in, n_cl = _coarse_ransac(model, scene_down, scene_feats, v)
    T, fitness, rmse = _refine(model, scene, T0)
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
    seed: int = 0,
) -> tuple[np.ndarray, float]:
    """Find a known object in a scene cloud: 6-DoF pose and fit.

    Parameters
    ----------
    scene_points : ndarray, shape (N, 3)
        Scene cloud, metres (non-finite rows are dropped).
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
                           min_cluster=min_cluster, min_fitness=min_fitness, remove_plane=remove_plane,
                           seed=seed)
    return r.pose, r.fitness
