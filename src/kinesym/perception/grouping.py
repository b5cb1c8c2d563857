"""Geometric-consistency grouping of 3D point correspondences (pure numpy).

Correspondences ``(m_i, s_i)`` between model and scene points that belong to the same rigid
instance preserve pairwise distances: ``| ‖m_i − m_j‖ − ‖s_i − s_j‖ | < ε`` (Chen & Bhanu,
"3D free-form object recognition in range images using local surface patches", Pattern
Recognition Letters 28, 2007, §4; the criterion behind PCL's ``GeometricConsistencyGrouping``).
Clusters are grown greedily from the best-ranked unused correspondence, admitting a candidate
only if it is consistent with *every* member; each cluster gives a rigid transform by the
SVD (Kabsch / Arun et al. 1987, "Least-squares fitting of two 3-D point sets", eq. 13–16).
The caller verifies the hypotheses against the scene (see :mod:`kinesym.perception.recognize`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def rigid_fit(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Least-squares rigid transform taking ``src`` onto ``dst`` (Arun et al. 1987).

    Parameters
    ----------
    src, dst : ndarray, shape (N, 3)
        Paired points, N >= 3 and not collinear.

    Returns
    -------
    T : ndarray, shape (4, 4)
        ``dst ≈ R src + t``; ``R`` is a proper rotation (reflections are corrected).
    """
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    H = (src - cs).T @ (dst - cd)
    U, _, Vt = np.linalg.svd(H)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0])
    R = Vt.T @ D @ U.T
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = cd - R @ cs
    return T


def consistency_matrix(model_pts: np.ndarray, scene_pts: np.ndarray, eps: float, *,
                       model_normals: np.ndarray | None = None, scene_normals: np.ndarray | None = None,
                       cos_tol: float = 0.25) -> np.ndarray:
    """Pairwise geometric consistency of correspondences, shape (n, n), bool.

    ``C[i, j]`` iff ``| ‖m_i − m_j‖ − ‖s_i − s_j‖ | < eps`` (Chen & Bhanu 2007). With unit
    normals, a rigid motion also preserves the angle between the two normals of a pair (the
    normal-angle component of the point-pair feature, Drost et al., CVPR 2010, eq. 1), tested
    on its cosine: additionally ``| n^m_i · n^m_j − n^s_i · n^s_j | < cos_tol``. Computed in
    float32 (distances of objects a few decimetres across, tolerances of millimetres).
    """
    n = model_pts.shape[0]
    m = (model_pts - model_pts.mean(axis=0)).astype(np.float32)  # centred: no digits cancel
    s = (scene_pts - scene_pts.mean(axis=0)).astype(np.float32)
    msq, ssq = np.einsum("ij,ij->i", m, m), np.einsum("ij,ij->i", s, s)
    use_normals = model_normals is not None and scene_normals is not None
    if use_normals:
        nm, ns = np.asarray(model_normals, np.float32), np.asarray(scene_normals, np.float32)
    C = np.empty((n, n), dtype=bool)
    for a in range(0, n, _CHUNK):  # row blocks that stay in cache
        b = min(a + _CHUNK, n)
        dm = np.sqrt(np.maximum(msq[a:b, None] + msq[None, :] - 2.0 * (m[a:b] @ m.T), 0.0))
        ds = np.sqrt(np.maximum(ssq[a:b, None] + ssq[None, :] - 2.0 * (s[a:b] @ s.T), 0.0))
        block = np.abs(dm - ds) < eps
        if use_normals:
            block &= np.abs(nm[a:b] @ nm.T - ns[a:b] @ ns.T) < cos_tol
        C[a:b] = block
    return C


#: Rows per block of :func:`consistency_matrix` (a 256 × 3 000 float32 block is 3 MB).
_CHUNK = 256


@dataclass(frozen=True, eq=False)
class Hypothesis:
    """One consistent cluster of correspondences and the rigid transform it implies.

    Attributes
    ----------
    transform : ndarray, shape (4, 4)
        Model → scene rigid transform, re-fitted to every correspondence it explains.
    members : ndarray, shape (k,), int
        Indices of the cluster's correspondences.
    inliers : ndarray, shape (q,), int
        Indices of all correspondences within ``inlier_m`` under ``transform``.
    """

    transform: np.ndarray
    members: np.ndarray
    inliers: np.ndarray


def consistent_clusters(C: np.ndarray, *, min_size: int = 4, max_clusters: int = 200) -> list[np.ndarray]:
    """Grow clusters greedily from the best-ranked unused correspondence (Chen & Bhanu 2007).

    A candidate joins a cluster only if it is consistent with every member; correspondences
    are visited in index order, so pass them sorted best-first.

    Parameters
    ----------
    C : ndarray, shape (n, n), bool
        Pairwise consistency (:func:`consistency_matrix`).
    min_size : int
        Clusters with fewer members are discarded.
    max_clusters : int
        Stop after this many clusters of at least ``min_size``.

    Returns
    -------
    list of ndarray (k,), int
    """
    n = C.shape[0]
    used = np.zeros(n, dtype=bool)
    clusters: list[np.ndarray] = []
    for seed in range(n):
        if len(clusters) >= max_clusters:
            break
        if used[seed]:
            continue
        members = [seed]
        alive = C[seed] & ~used
        alive[seed] = False
        cand = np.flatnonzero(alive)
        while cand.size:
            k = int(cand[0])
            members.append(k)
            alive &= C[k]
            alive[k] = False
            cand = np.flatnonzero(alive)
        used[members] = True
        if len(members) >= min_size:
            clusters.append(np.asarray(members))
    return clusters


def group_correspondences(
    model_pts: np.ndarray,
    scene_pts: np.ndarray,
    *,
    eps: float,
    inlier_m: float,
    min_size: int = 4,
    max_clusters: int = 200,
    model_normals: np.ndarray | None = None,
    scene_normals: np.ndarray | None = None,
    n_refit: int = 20,
) -> list[Hypothesis]:
    """Rigid-transform hypotheses from geometrically consistent correspondence clusters.

    Parameters
    ----------
    model_pts, scene_pts : ndarray, shape (n, 3)
        Corresponding points, **sorted best-first** (e.g. by descriptor distance).
    eps : float
        Consistency tolerance on pairwise distances, metres (PCL's ``gc_size``).
    inlier_m : float
        Residual under which a correspondence supports a transform, metres.
    min_size : int
        Smallest cluster that counts as a hypothesis (PCL's ``gc_threshold``), >= 3.
    max_clusters : int
        Stop after this many clusters have been grown.
    model_normals, scene_normals : ndarray, shape (n, 3), optional
        Unit normals at the corresponding points; if given, pairs must also preserve the
        angle between their normals (:func:`consistency_matrix`).
    n_refit : int
        The clusters with most inliers are re-fitted twice to all the correspondences they
        explain (the rest keep the fit to their members).

    Returns
    -------
    list of Hypothesis
        Sorted by decreasing number of inliers (the first ``n_refit`` after re-fitting);
        empty if no cluster reaches ``min_size``.
    """
    if model_pts.shape[0] < max(min_size, 3):
        return []
    C = consistency_matrix(model_pts, scene_pts, eps, model_normals=model_normals, scene_normals=scene_normals)
    def support(T: np.ndarray) -> np.ndarray:
        resid = np.linalg.norm(model_pts @ T[:3, :3].T + T[:3, 3] - scene_pts, axis=1)
        return np.flatnonzero(resid < inlier_m)

    out: list[Hypothesis] = []
    for idx in consistent_clusters(C, min_size=max(min_size, 3), max_clusters=max_clusters):
        T = rigid_fit(model_pts[idx], scene_pts[idx])
        out.append(Hypothesis(T, idx, support(T)))
    out.sort(key=lambda h: -h.inliers.size)
    for k, h in enumerate(out[:n_refit]):  # re-fit the best on everything they explain
        T, inliers = h.transform, h.inliers
        for _ in range(2):
            if inliers.size < 3:
                break
            T = rigid_fit(model_pts[inliers], scene_pts[inliers])
            inliers = support(T)
        out[k] = Hypothesis(T, h.members, inliers)
    out[:n_refit] = sorted(out[:n_refit], key=lambda h: -h.inliers.size)
    return out
