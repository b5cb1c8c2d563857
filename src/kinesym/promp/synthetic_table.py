"""Synthetic reaches over a whole table, with joints that curve nonlinearly with the object.

The paper's demonstrated region is small enough for one linear-Gaussian ProMP; over the
reachable table (x in [0.45, 0.75] m, y in [-0.65, 0.10] m, any grasp yaw) the joint goal is an
inverse-kinematics-like function of the object: shoulder yaw ``atan2`` of the object's
direction from the shoulder, elbow and shoulder pitch from the law of cosines for the reach
distance, and a wrist pitch keeping the gripper vertical. The grasp yaw enters the wrist
roll and the last joint through ``cos``/``sin`` of the grasp axis (which the object state
holds linearly), so the nonlinearity is the arm's, over the object *position*. Demonstrations come from
:func:`kinesym.promp.synthetic.reach_demos` with this goal; no simulator runs.
"""

from __future__ import annotations

import numpy as np

from kinesym.promp.synthetic import reach_demos
from kinesym.types import Demonstration

TABLE_REGION = ((0.45, 0.75), (-0.65, 0.10))  #: (x range, y range) of the object centroid, m
_SHOULDER = np.array([0.06, -0.25, 0.25])  # right shoulder (m)
_LINKS = (0.45, 0.45)  # upper arm, forearm (m)


def table_goal_joints(state9: np.ndarray) -> np.ndarray:
    """Joint goal (rad), shape (7,), for an object state ``[c, g1, g2]`` (module docstring)."""
    c = state9[:3]
    axis = state9[3:6] - state9[6:9]
    yaw = float(np.arctan2(axis[1], axis[0]))
    rel = c - _SHOULDER
    q1 = float(np.arctan2(rel[1], rel[0]))
    horizontal, height = float(np.hypot(rel[0], rel[1])), float(rel[2]) + 0.12  # grasp above the centroid
    a, b = _LINKS
    dist = min(float(np.hypot(horizontal, height)), 0.98 * (a + b))
    elbow = float(np.arccos(np.clip((dist**2 - a * a - b * b) / (2 * a * b), -1.0, 1.0)))
    q2 = float(np.arctan2(-height, horizontal) - np.arctan2(b * np.sin(elbow), a + b * np.cos(elbow)))
    roll = 0.3 * np.cos(yaw) - q1
    return np.array([q1, q2, 0.2 * np.sin(q1), elbow, roll, np.pi / 2 - q2 - elbow, 0.2 * np.sin(yaw)])


def table_demos(
    n_demos: int = 36,
    *,
    seed: int = 0,
    steps: tuple[int, int] = (80, 130),
    noise_std: float = 1e-3,
    variability: float = 0.01,
) -> list[Demonstration]:
    """Reach-to-grasp demonstrations over :data:`TABLE_REGION` with :func:`table_goal_joints`.

    The defaults model a scripted (IK) teacher: 1 mm / 1 mrad sensor noise and 0.01 rad of
    goal variability, so the object -> joints map, not the teacher, dominates the spread.
    """
    return reach_demos(n_demos, steps, seed=seed, region=TABLE_REGION, goal=table_goal_joints,
                       noise_std=noise_std, variability=variability)
