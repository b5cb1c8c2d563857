"""Context features: the perceived numbers a reach-to-grasp ProMP is conditioned on.

The paper conditions on the 9 perceived object dims (centroid and two grasp points, camera
frame). The ProMP is linear-Gaussian in its context: conditioning maps the context to the
joints through a linear regression learned from the demonstrations (Paraschos et al. 2013,
eq. 5–6). What the context *is* therefore decides how well one ProMP follows the arm's
inverse kinematics; the joints need not be linear in the raw camera coordinates, and they
are not. Each set here is a :class:`ContextFeatures` of the perceived state, the grasp target
derived from it (:func:`~kinesym.sim.grasp_exec.grasp_pose_from_points`, world frame) and the
gripper yaw ψ; :data:`CONTEXTS` lists them by name.

Measured (``kinesym demo``'s teacher, 640×480; fit on the demos of seed 0, then the kinematic
end error ‖FK(conditioned final joints) − grasp target‖ of 30–40 *other* demonstrations, seed 1;
median / 90th percentile, mm; ProMP with 12 basis functions and prior strength 2 — with the
demo's 16 and 0.03 (:class:`~kinesym.pipeline.job.DemoConfig`) ``polar2`` on the table is
3.6 / 8.0 and ``polar_q`` on the paper cylinder 2.2 / 5.4):

============  =====================  =====================  =========================
context       paper, cylinder (18)   paper, box (18)        table, cylinder (36)
============  =====================  =====================  =========================
``state9``    8.4 / 12.5             9.0 / 15.9             35.6 / 66.3
``grasp``     4.4 / 9.7              4.7 / 9.9              33.9 / 61.7
``polar``     2.8 / 7.4              3.0 / 7.3              13.6 / 40.0
``polar_q``   2.7 / 5.9              2.7 / 5.9              7.8 / 19.3
``polar2``    2.8 / 9.8              3.1 / 8.7              6.5 / 16.6
============  =====================  =====================  =========================

* World frame and the grasp target instead of raw surface points (``grasp``): halves the error;
  the target is where the hand must go, and the surface points' order flips with yaw.
* The yaw enters as ψ − π with ψ wrapped into [π/2, 3π/2) (the grasp's half-turn symmetry,
  centred on the wrist's mid-range): the last wrist joint is then linear in it. sin 2ψ / cos 2ψ
  measured worse on the table (32.0 vs 33.9 mm median was within noise, but nonlinear in the joint).
* Polar coordinates about the first shoulder joint's vertical axis (``polar``: azimuth φ, radius
  r, height z, ψ): the shoulder yaw follows φ and the other joints mostly r, z.
* Quadratic terms (``polar_q``: r², φr, ψφ; ``polar2``: all products of φ, r, z, ψ and a
  standing/lying flag) take up the curvature over the whole table; with 18 demos the 15 dims of
  ``polar2`` start to over-fit, so the experiment picks the context by leave-one-out on its own
  demonstrations (:func:`kinesym.pipeline.experiment.Experiment.fit`).
* A mixture of ProMPs (:class:`kinesym.promp.mixture.ProMPMixture`, same table data, prior 0.03,
  16 basis functions) helps a poor context — ``grasp`` 34.3 → 19.1 mm median with 2 components,
  ``polar`` 14.1 → 9.0 with 3 — but hardly ``polar2`` (3.6 → 4.2 / 3.4 mm, 90th percentile
  8.0 → 10.4 / 9.0, with 2 / 4); the features, not the mixture, carry the reach over the table.
  (``--model auto`` still takes the mixture when its held-out likelihood prefers it:
  ``benchmarks/demo_bench.py`` reports both on the same trials.)
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from kinesym.sim.world import TABLE_TOP_Z

#: Height of the grasp target above the table that separates standing from lying objects (m).
STANDING_ABOVE_TABLE_M = 0.035

#: ``fn(target (3,) world m, yaw rad, shoulder_xy (2,) world m) -> (c,)``
FeatureFn = Callable[[np.ndarray, float, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class ContextFeatures:
    """A named feature map of a grasp: target (3,), yaw ψ (rad) and the shoulder's axis (x, y) → (c,)."""

    names: tuple[str, ...]
    fn: FeatureFn

    def __call__(self, target: np.ndarray, yaw: float, shoulder_xy: np.ndarray) -> np.ndarray:
        return np.asarray(self.fn(np.asarray(target, float), float(yaw), np.asarray(shoulder_xy, float)), float)


def _polar(target: np.ndarray, yaw: float, shoulder_xy: np.ndarray) -> dict[str, float]:
    d = target[:2] - shoulder_xy
    return {"phi": float(np.arctan2(d[1], d[0])), "r": float(np.hypot(d[0], d[1])), "z": float(target[2]),
            "psi": yaw - np.pi}


def _grasp(target: np.ndarray, yaw: float, shoulder_xy: np.ndarray) -> np.ndarray:
    return np.array([*target, yaw - np.pi])


def _polar_linear(target: np.ndarray, yaw: float, shoulder_xy: np.ndarray) -> np.ndarray:
    b = _polar(target, yaw, shoulder_xy)
    return np.array([b["phi"], b["r"], b["z"], b["psi"]])


def _polar_q(target: np.ndarray, yaw: float, shoulder_xy: np.ndarray) -> np.ndarray:
    b = _polar(target, yaw, shoulder_xy)
    return np.array([b["phi"], b["r"], b["z"], b["psi"], b["r"] ** 2, b["phi"] * b["r"], b["psi"] * b["phi"]])


_POLAR = ("phi", "r", "z", "psi")
_PAIRS = tuple(itertools.combinations_with_replacement(_POLAR, 2))


def _polar2(target: np.ndarray, yaw: float, shoulder_xy: np.ndarray) -> np.ndarray:
    b = _polar(target, yaw, shoulder_xy)
    standing = float(target[2] - TABLE_TOP_Z > STANDING_ABOVE_TABLE_M)
    return np.array([*(b[k] for k in _POLAR), standing, *(b[u] * b[v] for u, v in _PAIRS)])


def hand_context(position: np.ndarray) -> np.ndarray:
    """Context of a reach to a hand: its perceived centroid, world frame (3,)."""
    return np.asarray(position, float).copy()


#: Object contexts by name (``state9`` is handled by the task: the raw camera-frame state).
CONTEXTS: dict[str, ContextFeatures] = {
    "grasp": ContextFeatures(("target_x", "target_y", "target_z", "yaw"), _grasp),
    "polar": ContextFeatures(("phi", "r", "z", "yaw"), _polar_linear),
    "polar_q": ContextFeatures(("phi", "r", "z", "yaw", "r2", "phi_r", "yaw_phi"), _polar_q),
    "polar2": ContextFeatures((*_POLAR[:3], "yaw", "standing", *(f"{u}_{v}" for u, v in _PAIRS)), _polar2),
}
#: Candidates of ``context="auto"``, chosen by leave-one-out on the demonstrations.
AUTO_CONTEXTS = ("polar", "polar_q", "polar2")
