"""Robot specs as pure data: :class:`RobotSpec` and the shipped robots, by name.

Every robot fact the project uses (URDF, joints, gripper, ready pose, shoulder, reach, camera
mount, physics settings) is a field of the spec the configuration names; nothing else holds one.
This package imports numpy only; loading a spec's URDF is :mod:`kinesym.sim.robot_spec`'s.

Shipped specs (:data:`ROBOT_SPECS`): ``"baxter"`` (:mod:`kinesym.robots.baxter`, the default
robot, :data:`DEFAULT_ROBOT`) and ``"panda"`` (:mod:`kinesym.robots.panda`).
"""

from __future__ import annotations

from kinesym.errors import InvalidParameterError
from kinesym.robots.baxter import BAXTER
from kinesym.robots.panda import PANDA
from kinesym.robots.spec import (
    KINECT_V2_HFOV_DEG,
    URDF_SOURCES,
    Z_DOWN_RPY,
    RobotSpec,
    quaternion_from_rpy,
    top_down_quaternion,
)

#: The shipped robot specs by name.
ROBOT_SPECS: dict[str, RobotSpec] = {"baxter": BAXTER, "panda": PANDA}
#: The robot a configuration names when it names none (the paper's).
DEFAULT_ROBOT = "baxter"


def get_robot_spec(name: str | RobotSpec) -> RobotSpec:
    """The spec called ``name`` (a :class:`RobotSpec` is returned as is).

    Raises
    ------
    InvalidParameterError
        If ``name`` is not a key of :data:`ROBOT_SPECS`.
    """
    if isinstance(name, RobotSpec):
        return name
    if not isinstance(name, str) or name.lower() not in ROBOT_SPECS:
        raise InvalidParameterError(f"unknown robot {name!r}: choose one of {sorted(ROBOT_SPECS)}")
    return ROBOT_SPECS[name.lower()]


__all__ = ["BAXTER", "DEFAULT_ROBOT", "KINECT_V2_HFOV_DEG", "PANDA", "ROBOT_SPECS", "URDF_SOURCES", "Z_DOWN_RPY",
           "RobotSpec", "get_robot_spec", "quaternion_from_rpy", "top_down_quaternion"]
