"""Finger touch and the hold judge: what the fingers touch, and whether that is a hold.

:func:`finger_contacts` reads PyBullet's contact points of the robot's left and right finger
links (the finger and tip links of :attr:`~kinesym.sim.robot_spec.RobotSpec.finger_links`);
:func:`hold_failure` decides from the finger joints, the contacts and a height whether the
robot holds an object, with the finger limits of the robot's :class:`RobotSpec`. The grasp
judge (:func:`kinesym.sim.grasp_exec.judge_hold`), the skills' judges and the handover judge
all use these two.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import pybullet as p

if TYPE_CHECKING:
    from kinesym.sim.robot import Robot
    from kinesym.sim.robot_spec import RobotSpec

#: Finger-joint tolerance beyond the (widened) limits before the grasp counts as wedged (m).
LIMIT_TOL_M = 0.001


def finger_contacts(robot: Robot, body: int | None = None) -> tuple[bool, bool]:
    """Whether the left and the right finger (finger or tip link) touch ``body``.

    Parameters
    ----------
    robot : Robot
        The simulated robot (its body, physics client and finger link sets).
    body : int, optional
        The touched body's id; None: anything but the robot itself (touch sensing).

    Returns
    -------
    (bool, bool)
        Left finger touching, right finger touching.
    """
    if body is None:
        points = [c for c in p.getContactPoints(bodyA=robot.body, physicsClientId=robot.client) if c[2] != robot.body]
    else:
        points = p.getContactPoints(bodyA=robot.body, bodyB=body, physicsClientId=robot.client)
    touching = {c[3] for c in points}
    left, right = robot.finger_link_sets
    return bool(touching & left), bool(touching & right)


def fingers_within_limits(spec: RobotSpec, finger_q: Sequence[float]) -> bool:
    """Whether both finger joints (m) are within the spec's run-time ``finger_limits`` ± :data:`LIMIT_TOL_M`."""
    return all(lo - LIMIT_TOL_M <= q <= hi + LIMIT_TOL_M
               for q, (lo, hi) in zip(finger_q, spec.finger_limits, strict=True))


def hold_failure(spec: RobotSpec, finger_q: Sequence[float], contacts: tuple[bool, bool], *, height_m: float,
                 min_height_m: float, moved_m: float, no_contact: str = "no contact") -> str:
    """Why the robot does not hold the object, ``""`` when it does.

    Checked in this order: a finger joint past the spec's limits (``"finger past limit"``: the
    object wedged the gripper open); the object below ``min_height_m`` (``"dropped"`` if a
    finger still touches it or it rose above ``moved_m``, else ``"not lifted"``); not both
    fingers on it (``"one finger"``, or ``no_contact`` when neither touches it).

    Parameters
    ----------
    spec : RobotSpec
        Gives the finger limits (and so the fingers' signs).
    finger_q : sequence of 2 float
        Measured left and right finger joints (m).
    contacts : (bool, bool)
        Left and right finger touching the object (:func:`finger_contacts`).
    height_m, min_height_m, moved_m : float
        The object's height, the least height of a hold and the height above which it counts as
        having been raised (m; any common origin: a rise above rest, or world z).
    no_contact : str
        The reason given when neither finger touches the object.
    """
    if not fingers_within_limits(spec, finger_q):
        return "finger past limit"
    if height_m < min_height_m:
        return "dropped" if any(contacts) or height_m > moved_m else "not lifted"
    if not all(contacts):
        return "one finger" if any(contacts) else no_contact
    return ""
