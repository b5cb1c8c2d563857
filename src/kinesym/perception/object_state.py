"""The perceived object state: a frame → the paper's 9 object dims.

:func:`~kinesym.perception.locate` finds the object and its two grasp points; the ProMP
needs them in a *consistent order* across demonstrations and trials (a swapped pair is a
different point in the 9-D space and would wreck the learned correlation), so the pair is
ordered by world y: grasp point 1 is the one on the robot's left (larger y). Over the
task's yaw range (±70° about the table's x axis) the fingers close within 70° of the y
axis, so the order never flips. The state stays in the camera's optical frame, as the
paper observes it in the Kinect's frame.

The gripper is described by numbers passed in (its widest opening and the friction the
grasp planner assumes), never by a robot model: this module knows no robot.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from kinesym.perception.locate import locate
from kinesym.types import ObjectObservation, RGBDFrame


def ordered(obs: ObjectObservation) -> ObjectObservation:
    """``obs`` with its grasp points ordered by world y (larger first)."""
    T = np.asarray(obs.T_world_camera, float)
    pts = np.asarray(obs.grasp_points, float)
    world_y = pts @ T[1, :3] + T[1, 3]
    if world_y[0] >= world_y[1]:
        return obs
    return replace(obs, grasp_points=pts[::-1].copy())


def perceive_object(frame: RGBDFrame, color: str, *, max_width_m: float,
                    friction: float) -> tuple[np.ndarray, ObjectObservation]:
    """Locate the ``color`` object and plan its grasp for a gripper of the given width and friction.

    Parameters
    ----------
    frame : RGBDFrame
    color : str
        A colour name of :mod:`kinesym.perception.segment`.
    max_width_m : float
        The gripper's widest opening (m); wider grasps are not planned.
    friction : float
        Friction coefficient of the grasp planner's force-closure test.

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
    obs = ordered(locate(frame, color, max_width_m=max_width_m, grasp_options={"friction": friction}))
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
