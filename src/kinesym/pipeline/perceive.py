"""Perception as the ``kinesym demo`` job uses it: a frame → the paper's 9 object dims for a robot.

The functions live in :mod:`kinesym.perception.object_state`; this module binds the grasp
planner's gripper width and friction to the run's :class:`~kinesym.robots.RobotSpec`.
"""

from __future__ import annotations

from kinesym.perception import object_state
from kinesym.perception.object_state import ordered, perceive_hand
from kinesym.robots import RobotSpec, get_robot_spec
from kinesym.types import RGBDFrame

__all__ = ["ordered", "perceive_hand", "perceive_object"]


def perceive_object(frame: RGBDFrame, color: str, *, robot: RobotSpec | str):
    """:func:`kinesym.perception.object_state.perceive_object` for ``robot``'s gripper (its
    ``max_opening_m`` and ``planner_friction``); returns ``(state9 (9,), observation)``."""
    spec = get_robot_spec(robot)
    return object_state.perceive_object(frame, color, max_width_m=spec.max_opening_m,
                                        friction=spec.planner_friction)
