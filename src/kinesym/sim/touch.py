"""What the robot feels in its own fingers: touch, the force on the fingers, and a tug on a held object.

These read only the robot's own sensors — the contacts and contact forces on its finger links
(a force-sensing gripper) and its finger joints — never which body it touches or where that
body is. An exchange is sensed as a change of the force on the fingers: when the partner's
hand closes on an object the robot holds out and pulls it, the force the fingers feel changes
by many newtons (measured: about 1 N while the object only rests in the fingers, 18–30 N
once the partner's hand holds and tugs it).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pybullet as p

#: A change of the finger force beyond this (N) is a tug (the object's weight is 1 N).
TUG_N = 4.0
#: ... felt at this many consecutive checks (every 4 physics steps: 0.27 s at 1/120 s), so a bump is not a tug.
TUG_CHECKS = 8


def finger_force(robot) -> np.ndarray:  # noqa: ANN001 - a sim Robot
    """Total contact force (3,) on the robot's finger links from anything but the robot itself, world frame (N).

    Sum over contact points of the normal force along the contact normal and the two friction
    forces along their directions (PyBullet's contact report).
    """
    force = np.zeros(3)
    links = set(robot.finger_links)
    for c in p.getContactPoints(bodyA=robot.body, physicsClientId=robot.client):
        if c[2] == robot.body or c[3] not in links:
            continue
        force += c[9] * np.asarray(c[7]) + c[10] * np.asarray(c[11]) + c[12] * np.asarray(c[13])
    return force


def finger_touch(robot) -> tuple[bool, bool]:  # noqa: ANN001 - a sim Robot
    """Whether each finger (left, right) touches anything but the robot."""
    touching = {c[3] for c in p.getContactPoints(bodyA=robot.body, physicsClientId=robot.client) if c[2] != robot.body}
    left, right = robot.finger_link_sets
    return bool(touching & left), bool(touching & right)


def holds_something(robot) -> bool:  # noqa: ANN001 - a sim Robot
    """Both fingers touch something and the gripper is not closed on nothing (joints and touch only)."""
    opening = robot.spec.opening_m(robot.finger_positions())
    return all(finger_touch(robot)) and opening > robot.spec.tip_gap_closed_m + 0.004


@dataclass
class TugSense:
    """A gate that opens when the robot feels the held object being pulled (module docstring).

    Call it like a function; the first call takes the reference force.
    """

    robot: object
    threshold_n: float = TUG_N
    checks: int = TUG_CHECKS
    _ref: np.ndarray | None = field(default=None, repr=False)
    _count: int = 0
    _touched: bool = False

    def __call__(self) -> bool:
        f = finger_force(self.robot)
        if self._ref is None:
            self._ref = f
            self._touched = any(finger_touch(self.robot))
            return False
        # a pull changes the force; an object pulled out of the fingers leaves them touching nothing
        gone = self._touched and not any(finger_touch(self.robot))
        self._count = self._count + 1 if gone or np.linalg.norm(f - self._ref) > self.threshold_n else 0
        return self._count >= self.checks
