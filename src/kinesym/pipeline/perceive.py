"""Perception as the pipeline uses it: a frame → the paper's 9 object dims.

``kinesym.perception.locate`` finds the object and its two grasp points; the ProMP needs
them in a *consistent order* across demonstrations and trials (a swapped pair is a
different point in the 9-D space and would wreck the learned correlation), so the pair is
ordered by world y: grasp point 1 is the one on the robot's left (larger y). Over the
task's yaw range (±70° about the table's x axis) the fingers close within 70° of the y
axis, so the order never flips. The state stays in the camera's optical frame, as the
paper observes it in the Kinect's frame.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from kinesym.perception import locate
from kinesym.sim.robot_spec import BAXTER, RobotSpec, get_robot_spec
from kinesym.types import ObjectObservation, RGBDFrame

#: Gripper opening handed to the grasp planner by default (m): Baxter's ``max_opening_m`` (the widened
#: fingers open to ~6.4 cm); a run's own robot is passed as ``robot``.
MAX_GRASP_WIDTH_M = BAXTER.max_opening_m


def ordered(obs: ObjectObservation) -> ObjectObservation:
    """``obs`` with its grasp points ordered by world y (larger first)."""
    T = np.asarray(obs.T_world_camera, float)
    pts = np.asarray(obs.grasp_points, float)
    world_y = pts @ T[1, :3] + T[1, 3]
    if world_y[0] >= world_y[1]:
        return obs
    return replace(obs, grasp_points=pts[::-1].copy())


def perceive_object(frame: RGBDFrame, color: str, *, robot: RobotSpec | str = BAXTER) -> tuple[np.ndarray, ObjectObservation]:
    """Locate the ``color`` object and plan its grasp for ``robot``'s gripper (its ``max_opening_m``
    and ``planner_friction``).

    Returns
    -------
    state9 : ndarray, shape (9,)
        ``[centroid, grasp point 1, grasp point 2]`` in the camera frame (m).
    obs : ObjectObservation
        The full observation (camera frame), grasp points ordered.

    Raises
    ------
    ObjectNotFound, NoGraspFound, ContourError
        From perception and the grasp planner.
    """
    spec = get_robot_spec(robot)
    obs = ordered(locate(frame, color, max_width_m=spec.max_opening_m,
                         grasp_options={"friction": spec.planner_friction}))
    return obs.state9(), obs


def perceive_hand(frame: RGBDFrame, color: str) -> tuple[np.ndarray, ObjectObservation]:
    """Locate the human's hand marker; its 9 dims repeat the centroid (a hand has no grasp points).

    Returns
    -------
    state9 : ndarray, shape (9,)
        ``[centroid, centroid, centroid]`` in the camera frame (m).
    obs : ObjectObservation
    """
    obs = locate(frame, color, plan=False)
    c = np.asarray(obs.centroid, float)
    return np.concatenate([c, c, c]), obs


def to_world(T_world_camera: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Map camera-frame points, shape (..., 3), to the world with a (4, 4) pose."""
    T = np.asarray(T_world_camera, float)
    return np.asarray(points, float) @ T[:3, :3].T + T[:3, 3]
