"""The robot spec: every fact about a robot arm and its gripper that the project uses, as pure data.

A :class:`RobotSpec` names the URDF and where it comes from, the arm and gripper joints, the grasp
link, the gripper's limits, force, friction and opening, the motor settings, where the base sits in
the world, the ready pose, the shoulder, the table area it reaches top-down, the camera mount and the
physics settings measured for that robot. Every field must be given: a spec has no defaults, so a
new robot never inherits another's numbers silently. The concrete specs live one per module
(:mod:`kinesym.robots.baxter`, :mod:`kinesym.robots.panda`); loading the URDF is the simulator's
business (:mod:`kinesym.sim.robot_spec`).

World frame: Baxter's base frame (x forward, y left, z up; the floor at z = −0.926, the table
top at z = −0.20 in front of it). Other robots are mounted in that frame by ``base_position``
and ``base_orientation``, so the table, objects and demonstrated region stay where they are.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinesym.errors import InvalidParameterError

#: Where a URDF can come from: the example-robot-data wheel, or the pybullet_data package.
URDF_SOURCES = ("example-robot-data", "pybullet_data")
#: Kinect v2 depth camera: horizontal field of view (deg); both shipped robots carry one.
KINECT_V2_HFOV_DEG = 70.6
#: Gripper pointing straight down at yaw 0 (z axis down, fingers closing along −y): roll π (rad).
Z_DOWN_RPY = (math.pi, 0.0, 0.0)


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (PyBullet's Euler convention)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def top_down_quaternion(yaw_rad: float, top_down_rpy: tuple[float, float, float] = Z_DOWN_RPY
                        ) -> tuple[float, float, float, float]:
    """A gripper pointing straight down at ``yaw_rad``, quaternion (x, y, z, w).

    ``R = Rz(yaw) · R(top_down_rpy)``: the gripper's orientation at yaw 0 (``top_down_rpy``, roll,
    pitch, yaw in rad; :data:`Z_DOWN_RPY` for a gripper whose z axis is the approach) turned by
    ``yaw_rad`` about the world z axis, so the fingers close along ``(sin ψ, −cos ψ, 0)``.
    """
    roll, pitch, yaw0 = top_down_rpy
    return quaternion_from_rpy(roll, pitch, yaw0 + float(yaw_rad))


def _pair(value: object, name: str, *, increasing: bool = False) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise InvalidParameterError(f"RobotSpec.{name} must be two numbers, got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or (increasing and not lo < hi):
        raise InvalidParameterError(f"RobotSpec.{name} must be finite{' with lo < hi' if increasing else ''}, "
                                    f"got {value!r}")
    return lo, hi


@dataclass(frozen=True)
class RobotSpec:
    """One robot arm with a two-finger parallel gripper, as the project uses it.

    Every attribute is required.

    Attributes
    ----------
    name : str
        Key in :data:`kinesym.robots.ROBOT_SPECS`.
    urdf_source : str
        ``"example-robot-data"`` (the wheel's ``cmeel.prefix/share``) or ``"pybullet_data"``.
    urdf_relpath : str
        URDF path relative to that source's root.
    arm_joints : tuple of str
        The controlled arm joints, in the order of the joint vector (length = ``n_joints``).
    grasp_link : str
        Link whose origin is the grasp point, midway between the fingertip pads; its z axis is
        the approach direction and its y axis the closing direction of the fingers.
    finger_joints : tuple of (str, str)
        Prismatic joints of the left and the right finger; both are commanded (URDF mimics are
        ignored by PyBullet).
    finger_signs : tuple of (float, float)
        +1 if the joint value grows as that finger opens, −1 if it decreases.
    finger_urdf_travel_m : float
        Travel of each finger from closed to fully open in the URDF (m).
    finger_travel_m : float
        Travel of each finger at run time (m), possibly widened beyond the URDF's.
        The finger limits are set to ``[0, travel]`` (times the sign) when the robot is loaded.
    finger_links : tuple of (tuple of str, tuple of str)
        Links of the left and the right finger that may touch an object (finger, pad or tip).
    tip_gap_closed_m : float
        Distance between the fingertip pads with both finger joints at 0 (m).
    palm_height_m : float
        Height of the palm (the lowest part of the gripper that is not a finger) above the
        grasp point when pointing down (m): a grasp point lower than ``palm_height_m`` below
        an object's top would push the palm into it.
    max_opening_m : float
        Widest object the grasp planner may choose (m): at most the open tip gap
        :attr:`open_gap_m`, less a clearance for the approach.
    finger_force_n : float
        Force limit of each finger motor in position control (N).
    finger_friction : float
        Lateral friction coefficient of the finger links in Bullet (which multiplies it with
        the object's coefficient, 1.0 for every object).
    planner_friction : float
        Coulomb μ the grasp planner assumes for its force-closure test (Nguyen 1988): at most
        :attr:`finger_friction`, as a safety factor.
    arm_force_n : float
        Force/torque limit of each arm motor in position control (N·m).
    position_gain, velocity_gain : float
        PyBullet position-control gains of the arm motors.
    base_position : (float, float, float)
        Base origin in the world frame (m).
    base_orientation : (float, float, float, float)
        Base orientation in the world frame, quaternion (x, y, z, w).
    home_q : tuple of float
        A comfortable arm configuration (rad), ``n_joints`` values: the seed of the ready-pose IK
        and a restart of every IK.
    ready_position : (float, float, float)
        Grasp point between reaches: high and out of the camera's view (world, m).
    ready_yaw : float
        Gripper yaw at the ready pose (rad), about the world z axis; also the yaw at which the
        arm carries, places and hands over an object.
    shoulder_xy : (float, float)
        World (x, y) of the first arm joint's vertical axis (m): the origin of the polar features
        of a reach (the shoulder's yaw follows the target's azimuth about it).
    reach_x, reach_y : (float, float)
        A table rectangle (world x and y ranges, m) in which the gripper reaches every point top
        down at any yaw (measured with the robot's IK): what the robot's skills try to grasp.
    top_down_rpy : (float, float, float)
        Roll, pitch, yaw of the gripper pointing straight down at yaw 0 (rad); a gripper yaw ψ
        is added about the world z axis, so the fingers close along ``(sin ψ, −cos ψ, 0)``.
    grasp_yaw_center_rad : float
        A parallel gripper is symmetric under a half turn, so grasp yaws are wrapped into
        ``[center − π/2, center + π/2)``: around this yaw the last wrist joint is mid-range.
    camera_eye, camera_target : (float, float, float)
        The chest/head RGB-D camera: its position and a point on its optical axis (world, m).
    camera_hfov_deg : float
        The camera's horizontal field of view (deg).
    dt : float
        Physics time step (s).
    solver_iterations : int
        Bullet's constraint solver iterations per step.
    """

    name: str
    urdf_source: str
    urdf_relpath: str
    arm_joints: tuple[str, ...]
    grasp_link: str
    finger_joints: tuple[str, str]
    finger_signs: tuple[float, float]
    finger_urdf_travel_m: float
    finger_travel_m: float
    finger_links: tuple[tuple[str, ...], tuple[str, ...]]
    tip_gap_closed_m: float
    palm_height_m: float
    max_opening_m: float
    finger_force_n: float
    finger_friction: float
    planner_friction: float
    arm_force_n: float
    position_gain: float
    velocity_gain: float
    base_position: tuple[float, float, float]
    base_orientation: tuple[float, float, float, float]
    home_q: tuple[float, ...]
    ready_position: tuple[float, float, float]
    ready_yaw: float
    shoulder_xy: tuple[float, float]
    reach_x: tuple[float, float]
    reach_y: tuple[float, float]
    top_down_rpy: tuple[float, float, float]
    grasp_yaw_center_rad: float
    camera_eye: tuple[float, float, float]
    camera_target: tuple[float, float, float]
    camera_hfov_deg: float
    dt: float
    solver_iterations: int

    def __post_init__(self) -> None:
        if not self.name or not isinstance(self.name, str):
            raise InvalidParameterError(f"RobotSpec.name must be a non-empty string, got {self.name!r}")
        if self.urdf_source not in URDF_SOURCES:
            raise InvalidParameterError(f"RobotSpec.urdf_source must be one of {URDF_SOURCES}, got {self.urdf_source!r}")
        if len(self.arm_joints) < 1 or len(set(self.arm_joints)) != len(self.arm_joints):
            raise InvalidParameterError(f"RobotSpec.arm_joints must be distinct joint names, got {self.arm_joints}")
        if len(self.home_q) != len(self.arm_joints) or not all(math.isfinite(float(v)) for v in self.home_q):
            raise InvalidParameterError(f"RobotSpec.home_q needs {len(self.arm_joints)} finite values, got {self.home_q}")
        if len(self.finger_joints) != 2 or len(self.finger_links) != 2 or set(self.finger_signs) - {1.0, -1.0}:
            raise InvalidParameterError("RobotSpec: a parallel gripper has two finger joints, two link sets and "
                                        f"signs ±1, got {self.finger_joints}, {self.finger_links}, {self.finger_signs}")
        if not (0.0 < self.finger_urdf_travel_m <= 0.1 and 0.0 < self.finger_travel_m <= 0.1):
            raise InvalidParameterError("RobotSpec: finger_urdf_travel_m and finger_travel_m must be in (0, 0.1] m, got "
                                        f"{self.finger_urdf_travel_m}, {self.finger_travel_m}")
        if not 0.0 < self.max_opening_m <= self.open_gap_m:
            raise InvalidParameterError(f"RobotSpec.max_opening_m must be in (0, open gap {self.open_gap_m:.4f}] m, "
                                        f"got {self.max_opening_m}")
        positive = ("palm_height_m", "finger_force_n", "finger_friction", "planner_friction", "arm_force_n", "position_gain",
                    "velocity_gain", "dt", "solver_iterations", "camera_hfov_deg")
        for name in positive:
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InvalidParameterError(f"RobotSpec.{name} must be a positive number, got {value!r}")
        if self.planner_friction > self.finger_friction:
            raise InvalidParameterError(f"RobotSpec.planner_friction ({self.planner_friction}) must not exceed "
                                        f"finger_friction ({self.finger_friction})")
        for name, n in (("base_position", 3), ("base_orientation", 4), ("ready_position", 3), ("top_down_rpy", 3),
                        ("camera_eye", 3), ("camera_target", 3)):
            value = getattr(self, name)
            if len(value) != n or not all(math.isfinite(float(v)) for v in value):
                raise InvalidParameterError(f"RobotSpec.{name} must be {n} finite numbers, got {value!r}")
        for name in ("ready_yaw", "grasp_yaw_center_rad"):
            if not math.isfinite(float(getattr(self, name))):
                raise InvalidParameterError(f"RobotSpec.{name} must be finite, got {getattr(self, name)!r}")
        _pair(self.shoulder_xy, "shoulder_xy")
        _pair(self.reach_x, "reach_x", increasing=True)
        _pair(self.reach_y, "reach_y", increasing=True)

    # --- derived facts -------------------------------------------------------------------

    @property
    def n_joints(self) -> int:
        """Number of controlled arm joints (the ``y^R`` part of the paper's state, eq. 4)."""
        return len(self.arm_joints)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Channel names of the arm joints in a trajectory: ``q1 .. q{n_joints}``."""
        return tuple(f"q{i}" for i in range(1, self.n_joints + 1))

    @property
    def open_gap_m(self) -> float:
        """Fingertip gap with both fingers at their widened travel (m)."""
        return self.tip_gap_closed_m + 2.0 * self.finger_travel_m

    @property
    def finger_limits(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """Run-time (widened) joint limits ``(lower, upper)`` of the left and the right finger (m)."""
        return tuple(tuple(sorted((0.0, s * self.finger_travel_m))) for s in self.finger_signs)  # type: ignore[return-value]

    @property
    def finger_gear_ratio(self) -> float:
        """Ratio ``q_right / q_left`` of a gripper whose fingers move together (one motor): ``s_right / s_left``."""
        return float(self.finger_signs[1] / self.finger_signs[0])

    def finger_targets(self, opening_m: float) -> list[float]:
        """Joint targets of both fingers for ``opening_m`` of travel each (0 = closed), clipped, shape (2,)."""
        q = float(np.clip(opening_m, 0.0, self.finger_travel_m))
        return [s * q for s in self.finger_signs]

    def opening_m(self, finger_q) -> float:
        """Gap between the fingertips (m) for finger joint positions ``finger_q`` (2,): the closed tip gap plus
        each finger's travel, ``tip_gap_closed_m + Σ sign_i q_i`` (the inverse of :meth:`finger_targets`)."""
        q0, q1 = (float(v) for v in finger_q)
        return self.tip_gap_closed_m + self.finger_signs[0] * q0 + self.finger_signs[1] * q1

    def top_down_quaternion(self, yaw_rad: float) -> tuple[float, float, float, float]:
        """This gripper pointing straight down at ``yaw_rad``, quaternion (x, y, z, w) (:func:`top_down_quaternion`)."""
        return top_down_quaternion(yaw_rad, self.top_down_rpy)

    def wrap_grasp_yaw(self, yaw_rad: float) -> float:
        """``yaw_rad`` or its half turn, whichever lies in ``[center − π/2, center + π/2)`` (rad)."""
        lo = self.grasp_yaw_center_rad - math.pi / 2
        return float((yaw_rad - lo) % math.pi + lo)

    def in_reach(self, xy) -> bool:
        """Whether a table point (x, y) in metres lies in the top-down reach box :attr:`reach_x` × :attr:`reach_y`."""
        x, y = float(xy[0]), float(xy[1])
        return self.reach_x[0] <= x <= self.reach_x[1] and self.reach_y[0] <= y <= self.reach_y[1]
