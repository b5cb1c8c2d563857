"""Everything robot-specific in one frozen record: :class:`RobotSpec`, and the shipped specs.

A spec names the URDF and where it comes from, the arm and gripper joints, the grasp link,
the gripper's limits, force, friction and opening, the motor settings, where the base sits in
the world, the ready pose, the camera mount and the physics settings measured for that robot.
The world (:class:`~kinesym.sim.world.World`), the robot (:class:`~kinesym.sim.robot.Robot`),
the physics judge (:mod:`kinesym.sim.grasp_exec`), perception's maximum grasp width and the
grasp planner's friction all read these fields; nothing else holds a robot or gripper fact.

World frame: Baxter's base frame (x forward, y left, z up; the floor at z = −0.926, the table
top at z = −0.20 in front of it). Other robots are mounted in that frame by ``base_position``
and ``base_orientation``, so the table, objects and demonstrated region stay where they are.

Shipped specs (:data:`ROBOT_SPECS`):

* ``"baxter"`` — Rethink Baxter's right arm and electric parallel gripper (example-robot-data).
  Measured facts in ``SIM-NOTES.md``: fingers 0..0.0208 m each in the URDF, widened at run
  time to 0.03 m so objects up to ~6 cm fit; tip gap 4.5 mm closed.
* ``"panda"`` — Franka Emika Panda with its hand (pybullet_data), on a stand beside the table
  (see :data:`PANDA` for the mount and the measured reachable area).
"""

from __future__ import annotations

import math
import site
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kinesym.errors import InvalidParameterError, SimulationError

#: Where a URDF can come from: the example-robot-data wheel, or the pybullet_data package.
URDF_SOURCES = ("example-robot-data", "pybullet_data")


def example_robot_data_share() -> Path:
    """The ``cmeel.prefix/share`` directory of the installed ``example-robot-data`` wheel.

    URDFs inside refer to meshes as ``package://example-robot-data/...``; PyBullet resolves them
    once this directory is on its search path.

    Raises
    ------
    SimulationError
        If the wheel is not installed.
    """
    roots = [Path(s) for s in site.getsitepackages()] + [Path(site.getusersitepackages())]
    for root in roots:
        share = root / "cmeel.prefix" / "share"
        if (share / "example-robot-data" / "robots").is_dir():
            return share
    raise SimulationError("example-robot-data not found: install the 'example-robot-data' package")


def _pybullet_data_root() -> Path:
    try:
        import pybullet_data
    except ImportError:  # pragma: no cover - pybullet ships it
        raise SimulationError("pybullet_data not found: install 'pybullet'") from None
    return Path(pybullet_data.getDataPath())


@dataclass(frozen=True)
class RobotSpec:
    """One robot arm with a two-finger parallel gripper, as the simulation uses it.

    Attributes
    ----------
    name : str
        Key in :data:`ROBOT_SPECS`.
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
        +1 if the joint value grows as that finger opens, −1 if it decreases (Baxter's right
        finger opens towards negative values).
    finger_urdf_travel_m : float
        Travel of each finger from closed to fully open in the URDF (m).
    finger_travel_m : float
        Travel of each finger at run time (m): Baxter's is widened beyond the URDF's.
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
        Coulomb μ the grasp planner assumes for its force-closure test (Nguyen 1988): below
        :attr:`finger_friction` as a safety factor.
    arm_force_n : float
        Force/torque limit of each arm motor in position control (N·m).
    position_gain, velocity_gain : float
        PyBullet position-control gains of the arm motors.
    base_position : (float, float, float)
        Base origin in the world frame (m).
    base_orientation : (float, float, float, float)
        Base orientation in the world frame, quaternion (x, y, z, w).
    home_q : tuple of float
        A comfortable arm configuration (rad): the seed of the ready-pose IK and a restart of
        every IK.
    ready_position : (float, float, float)
        Grasp point between reaches: high and out of the camera's view (world, m).
    ready_yaw : float
        Gripper yaw at the ready pose (rad), about the world z axis.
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
    finger_force_n: float = 20.0
    finger_friction: float = 1.0
    planner_friction: float = 0.5
    arm_force_n: float = 300.0
    position_gain: float = 0.3
    velocity_gain: float = 1.0
    base_position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    base_orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    home_q: tuple[float, ...] = field(default=())
    ready_position: tuple[float, float, float] = (0.30, -0.80, 0.25)
    ready_yaw: float = math.pi
    top_down_rpy: tuple[float, float, float] = (math.pi, 0.0, 0.0)
    grasp_yaw_center_rad: float = math.pi
    camera_eye: tuple[float, float, float] = (0.15, -0.05, 0.62)
    camera_target: tuple[float, float, float] = (0.68, -0.30, -0.20)
    camera_hfov_deg: float = 70.6
    dt: float = 1.0 / 240.0
    solver_iterations: int = 50

    def __post_init__(self) -> None:
        if not self.name or not isinstance(self.name, str):
            raise InvalidParameterError(f"RobotSpec.name must be a non-empty string, got {self.name!r}")
        if self.urdf_source not in URDF_SOURCES:
            raise InvalidParameterError(f"RobotSpec.urdf_source must be one of {URDF_SOURCES}, got {self.urdf_source!r}")
        if len(self.arm_joints) < 1 or len(set(self.arm_joints)) != len(self.arm_joints):
            raise InvalidParameterError(f"RobotSpec.arm_joints must be distinct joint names, got {self.arm_joints}")
        if not self.home_q:
            object.__setattr__(self, "home_q", (0.0,) * len(self.arm_joints))
        if len(self.home_q) != len(self.arm_joints):
            raise InvalidParameterError(f"RobotSpec.home_q needs {len(self.arm_joints)} values, got {len(self.home_q)}")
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
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InvalidParameterError(f"RobotSpec.{name} must be a positive number, got {value!r}")
        if self.planner_friction > self.finger_friction:
            raise InvalidParameterError(f"RobotSpec.planner_friction ({self.planner_friction}) must not exceed "
                                        f"finger_friction ({self.finger_friction})")

    # --- derived facts -------------------------------------------------------------------

    @property
    def n_joints(self) -> int:
        """Number of controlled arm joints (the ``y^R`` part of the paper's state, eq. 4)."""
        return len(self.arm_joints)

    @property
    def open_gap_m(self) -> float:
        """Fingertip gap with both fingers at their widened travel (m)."""
        return self.tip_gap_closed_m + 2.0 * self.finger_travel_m

    @property
    def finger_limits(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """Run-time (widened) joint limits ``(lower, upper)`` of the left and the right finger (m)."""
        return tuple(tuple(sorted((0.0, s * self.finger_travel_m))) for s in self.finger_signs)  # type: ignore[return-value]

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
        """Gripper orientation pointing straight down at ``yaw_rad``, quaternion (x, y, z, w).

        ``R = Rz(yaw) · R(top_down_rpy)``, the fingers closing along ``(sin ψ, −cos ψ, 0)``.
        """
        import pybullet as p

        roll, pitch, yaw0 = self.top_down_rpy
        return p.getQuaternionFromEuler([roll, pitch, yaw0 + float(yaw_rad)])

    def wrap_grasp_yaw(self, yaw_rad: float) -> float:
        """``yaw_rad`` or its half turn, whichever lies in ``[center − π/2, center + π/2)`` (rad)."""
        lo = self.grasp_yaw_center_rad - math.pi / 2
        return float((yaw_rad - lo) % math.pi + lo)

    def urdf_path(self) -> tuple[Path, Path]:
        """Paths of the URDF and of the directory its meshes resolve against.

        Raises
        ------
        SimulationError
            If the source package or the file is missing.
        """
        root = example_robot_data_share() if self.urdf_source == "example-robot-data" else _pybullet_data_root()
        urdf = root / self.urdf_relpath
        if not urdf.is_file():
            raise SimulationError(f"{self.name}: URDF {urdf} not found (package {self.urdf_source!r})")
        return urdf, root


#: Rethink Baxter, right arm and electric gripper; today's simulated experiment (SIM-NOTES.md).
BAXTER = RobotSpec(
    name="baxter",
    urdf_source="example-robot-data",
    urdf_relpath="example-robot-data/robots/baxter_description/urdf/baxter.urdf",
    arm_joints=("right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2"),
    grasp_link="right_gripper",
    finger_joints=("r_gripper_l_finger_joint", "r_gripper_r_finger_joint"),
    finger_signs=(1.0, -1.0),
    finger_urdf_travel_m=0.020833,
    finger_travel_m=0.03,
    finger_links=(("r_gripper_l_finger", "r_gripper_l_finger_tip"), ("r_gripper_r_finger", "r_gripper_r_finger_tip")),
    tip_gap_closed_m=0.0045,
    palm_height_m=0.100,
    max_opening_m=0.06,
)

#: Franka Emika Panda with its hand: PyBullet's own ``franka_panda/panda.urdf`` (example-robot-data's
#: ``panda_description`` loads too; this one ships with PyBullet and has a ``panda_grasptarget`` link
#: midway between the fingertips). Measured on this URDF:
#:
#: * fingers ``panda_finger_joint1/2``, 0..0.04 m each, both opening towards positive values; tip gap 0
#:   closed, 8 cm open; the planner may use 7.5 cm. The palm (hand collision hull) is 3.5 cm above the
#:   grasp point and the fingertips reach 1.1 cm below it, so standing 10 cm objects are grasped
#:   near their top (:func:`~kinesym.sim.grasp_exec.grasp_target`).
#: * Mount: base on a stand level with the table top, 34 cm behind its near edge (x = 0.44) and
#:   centred on the demonstrated region's y: base (0.10, −0.28, −0.20) in Baxter's world frame.
#: * Reachable table area (this spec's ``Robot.ik``, top-down, grasp point 3 cm above the top, both
#:   yaw 0 and 90° within 1 mm, 5 cm grid): x 0.45–0.65 m for y −0.85..+0.40 (the table's whole width
#:   but its last 5 cm); x 0.70: y −0.80..+0.25; 0.75: −0.70..+0.15; 0.80: −0.65..+0.10;
#:   0.85: −0.55..0.00; 0.90: −0.30..−0.25; nothing from x = 0.95. This holds the demonstrated region
#:   (x 0.56..0.72, y −0.38..−0.18) and all of Baxter's reachable area (x 0.45..0.75, y −0.65..0.10).
#: * Wrist: with the gripper pointing down over that area, ``panda_joint7`` ≈ 0.5 − 1.1 ψ rad, so grasp
#:   yaws are wrapped around ψ = 0 (the same lines of closing as Baxter's window around π); the ready
#:   pose (grasp point at (0.35, −0.62, 0.15), yaw 0) keeps the arm at the right edge of the camera view.
#: * Physics as Baxter's (dt 1/240 s, 50 iterations, finger friction 1.0); fingers 40 N (the real hand
#:   holds 70 N continuously); arm position control with 300 N·m stands in for gravity compensation.
#:   Scripted top-down grasp-lift-hold of the default cylinder and the 4×4×10 cm box, standing and
#:   lying, random yaw over the demonstrated region: 16/16.
PANDA = RobotSpec(
    name="panda",
    urdf_source="pybullet_data",
    urdf_relpath="franka_panda/panda.urdf",
    arm_joints=tuple(f"panda_joint{k}" for k in range(1, 8)),
    grasp_link="panda_grasptarget",
    finger_joints=("panda_finger_joint1", "panda_finger_joint2"),
    finger_signs=(1.0, 1.0),
    finger_urdf_travel_m=0.04,
    finger_travel_m=0.04,
    finger_links=(("panda_leftfinger",), ("panda_rightfinger",)),
    tip_gap_closed_m=0.0,
    palm_height_m=0.035,
    max_opening_m=0.075,
    finger_force_n=40.0,
    arm_force_n=300.0,
    base_position=(0.10, -0.28, -0.20),
    home_q=(0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
    ready_position=(0.35, -0.62, 0.15),
    ready_yaw=0.0,
    grasp_yaw_center_rad=0.0,
)

#: The shipped robot specs by name.
ROBOT_SPECS: dict[str, RobotSpec] = {"baxter": BAXTER, "panda": PANDA}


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
