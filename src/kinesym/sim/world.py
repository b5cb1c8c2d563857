"""The tabletop scene: floor, table, a robot, pure-coloured objects, stepping.

World frame = Baxter's base frame (x forward, y left, z up); the floor is at z = −0.926.
The table top is at :data:`TABLE_TOP_Z` in front of the robot. The robot comes from the
:class:`~kinesym.robots.RobotSpec` the caller names (mounted in this frame by its base pose;
its ready pose is the spec's). Objects are boxes or cylinders, *standing* (``"vertical"``:
long axis up) or *lying* (``"horizontal"``: long axis along the yaw direction on the table),
at any yaw. Physics settings come from the spec (dt, solver iterations, finger friction);
objects have friction 1.0 and mass 0.1 kg, self-collision is off. PyBullet in DIRECT mode is deterministic: the same sequence of
calls gives the same result; random choices (placements) take a seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from kinesym.errors import InvalidParameterError, PlacementOffTable, SimulationError
from kinesym.robots import RobotSpec, get_robot_spec
from kinesym.sim.robot import Robot

FLOOR_Z = -0.926
TABLE_TOP_Z = -0.20
#: Table extent in x and y (m); the robot's base is at the origin.
TABLE_X = (0.44, 1.10)
TABLE_Y = (-0.85, 0.45)
ORIENTATIONS = ("vertical", "horizontal")
SHAPES = ("box", "cylinder")

#: Pure colours (RGBA) by name; no red (a robot's colour: Baxter renders dark red).
COLORS = {
    "green": (0.05, 0.75, 0.10, 1.0),
    "blue": (0.05, 0.20, 0.90, 1.0),
    "yellow": (0.95, 0.85, 0.05, 1.0),
    "purple": (0.55, 0.10, 0.80, 1.0),
    "orange": (1.0, 0.45, 0.0, 1.0),
}


@dataclass(frozen=True)
class ObjectSpec:
    """Geometry, colour and mass of one object.

    Attributes
    ----------
    shape : str
        ``"box"`` or ``"cylinder"``.
    size : tuple of float
        Box: ``(width, depth, length)``; cylinder: ``(radius, length)``; metres. ``length``
        is the long axis (up when standing); a lying box has its width vertical.
    color : str
        A key of :data:`COLORS`.
    mass_kg : float
    """

    shape: str = "cylinder"
    size: tuple[float, ...] = (0.02, 0.10)
    color: str = "green"
    mass_kg: float = 0.1

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise InvalidParameterError(f"ObjectSpec.shape must be one of {SHAPES}, got {self.shape!r}")
        n = 3 if self.shape == "box" else 2
        try:
            size = tuple(float(s) for s in self.size)
        except (TypeError, ValueError):
            raise InvalidParameterError(f"ObjectSpec.size must be {n} lengths in metres, got {self.size!r}") from None
        object.__setattr__(self, "size", size)
        if len(self.size) != n or not all(0.005 <= s <= 0.5 for s in self.size):
            raise InvalidParameterError(f"ObjectSpec.size of a {self.shape} must be {n} lengths in [5 mm, 0.5 m], got {self.size}")
        if self.color not in COLORS:
            raise InvalidParameterError(f"ObjectSpec.color must be one of {sorted(COLORS)}, got {self.color!r}")
        if not self.mass_kg > 0:
            raise InvalidParameterError(f"ObjectSpec.mass_kg must be positive, got {self.mass_kg}")

    @property
    def length(self) -> float:
        """Long-axis length (m)."""
        return float(self.size[-1])

    def resting_height(self, orientation: str) -> float:
        """Height of the centre above the table when placed with ``orientation`` (m)."""
        if orientation == "vertical":
            return self.length / 2
        return float(self.size[0]) if self.shape == "cylinder" else float(self.size[0]) / 2


@dataclass(frozen=True)
class Placement:
    """Where an object stands on the table.

    Attributes
    ----------
    x, y : float
        Centre on the table, world frame (m).
    yaw : float
        Rotation about the vertical (rad); for a lying object the long axis points along
        ``(cos yaw, sin yaw)``.
    orientation : str
        ``"vertical"`` (standing) or ``"horizontal"`` (lying).
    """

    x: float
    y: float
    yaw: float = 0.0
    orientation: str = "vertical"

    def __post_init__(self) -> None:
        if self.orientation not in ORIENTATIONS:
            raise InvalidParameterError(f"Placement.orientation must be one of {ORIENTATIONS}, got {self.orientation!r}")
        for name in ("x", "y", "yaw"):
            try:
                value = float(getattr(self, name))
            except (TypeError, ValueError):
                raise InvalidParameterError(f"Placement.{name} must be a number, got {getattr(self, name)!r}") from None
            if not np.isfinite(value):
                raise InvalidParameterError(f"Placement.{name} must be finite, got {value}")
            object.__setattr__(self, name, value)
        if not (TABLE_X[0] + 0.05 <= self.x <= TABLE_X[1] - 0.05 and TABLE_Y[0] + 0.05 <= self.y <= TABLE_Y[1] - 0.05):
            raise PlacementOffTable(f"Placement ({self.x:.3f}, {self.y:.3f}) is not on the table {TABLE_X} x {TABLE_Y} "
                                    "(so out of reach)")

    def to_dict(self) -> dict[str, float | str]:
        return {"x": self.x, "y": self.y, "yaw": self.yaw, "orientation": self.orientation}


class World:
    """A PyBullet DIRECT world with a table, a robot and at most a few objects.

    Parameters
    ----------
    robot : str or RobotSpec
        A key of :data:`~kinesym.robots.ROBOT_SPECS` (``"baxter"``, ``"panda"``) or any :class:`RobotSpec`.
    dt : float, optional
        Physics time step (s); default the spec's.
    solver_iterations : int, optional
        Default the spec's.
    robot_kwargs : dict, optional
        Overrides passed to :class:`~kinesym.sim.robot.Robot` (``arm_force_n``, ...).

    Attributes
    ----------
    client : int
    robot : Robot
        ``robot.spec`` is the spec, ``robot.n_joints`` its number of arm joints.
    spec : RobotSpec
        The robot's spec (``robot.spec``).
    ready_position : ndarray, shape (3,)
        The spec's ready grasp-point position (m).
    ready_yaw : float
        The spec's ready gripper yaw (rad).
    ready_q : ndarray, shape (n_joints,)
        Arm angles of the ready pose (rad).
    time_s : float
        Simulated time since creation or the last :meth:`restart_clock` (whole steps of ``dt``).
    """

    def __init__(self, robot: str | RobotSpec, *, dt: float | None = None,
                 solver_iterations: int | None = None, robot_kwargs: dict | None = None) -> None:
        spec = get_robot_spec(robot)
        dt = spec.dt if dt is None else dt
        solver_iterations = spec.solver_iterations if solver_iterations is None else solver_iterations
        if not 1e-4 <= dt <= 1.0 / 60.0:
            raise InvalidParameterError(f"dt must be in [1e-4, 1/60] s, got {dt}")
        self.client = p.connect(p.DIRECT)
        if self.client < 0:  # pragma: no cover
            raise SimulationError("could not start a PyBullet DIRECT client")
        self.dt = float(dt)
        self.steps = 0
        p.resetSimulation(physicsClientId=self.client)
        p.setGravity(0, 0, -9.81, physicsClientId=self.client)
        p.setPhysicsEngineParameter(fixedTimeStep=self.dt, numSolverIterations=solver_iterations,
                                    deterministicOverlappingPairs=1, physicsClientId=self.client)
        self._build_static()
        self.robot = Robot(self.client, spec, **(robot_kwargs or {}))
        self.spec = self.robot.spec
        self.objects: dict[int, tuple[ObjectSpec, Placement]] = {}
        self.markers: list[int] = []
        self.ready_position = np.array(spec.ready_position, dtype=float)
        self.ready_yaw = float(spec.ready_yaw)
        self.ready_q = self.robot.ik(self.ready_position, self.robot.top_down(spec.ready_yaw), seed=self.robot.home_q)
        self.reset_robot()

    def reset_robot(self) -> None:
        """Teleport the arm to the spec's ready pose (``ready_position``, ``ready_yaw``) with the gripper open.

        Every other joint of the robot (the idle arm, the head) goes back to its state at the
        world's creation, at rest: nothing of earlier episodes stays in the robot's state.
        """
        robot = self.robot
        if not hasattr(self, "_idle_joints"):
            driven = set(robot.arm) | set(robot.fingers)
            n = p.getNumJoints(robot.body, physicsClientId=self.client)
            idle = [j for j in range(n) if j not in driven
                    and p.getJointInfo(robot.body, j, physicsClientId=self.client)[2] != p.JOINT_FIXED]
            self._idle_joints = [(j, p.getJointState(robot.body, j, physicsClientId=self.client)[0]) for j in idle]
        for j, q in self._idle_joints:
            p.resetJointState(robot.body, j, q, 0.0, physicsClientId=self.client)
        robot.reset_arm(self.ready_q)
        robot.reset_gripper()

    def _build_static(self) -> None:
        c = self.client
        floor = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=c)
        self.floor = p.createMultiBody(0, floor, basePosition=[0, 0, FLOOR_Z], physicsClientId=c)
        p.changeVisualShape(self.floor, -1, rgbaColor=[0.55, 0.55, 0.58, 1], physicsClientId=c)
        half = [(TABLE_X[1] - TABLE_X[0]) / 2, (TABLE_Y[1] - TABLE_Y[0]) / 2, (TABLE_TOP_Z - FLOOR_Z) / 2]
        centre = [(TABLE_X[0] + TABLE_X[1]) / 2, (TABLE_Y[0] + TABLE_Y[1]) / 2, (TABLE_TOP_Z + FLOOR_Z) / 2]
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=[0.80, 0.74, 0.62, 1], physicsClientId=c)
        self.table = p.createMultiBody(0, col, vis, basePosition=centre, physicsClientId=c)
        p.changeDynamics(self.table, -1, lateralFriction=1.0, physicsClientId=c)

    # --- objects -------------------------------------------------------------------------

    def add_object(self, spec: ObjectSpec, placement: Placement) -> int:
        """Create ``spec`` at ``placement`` resting on the table; returns its body id."""
        if not isinstance(spec, ObjectSpec) or not isinstance(placement, Placement):
            raise InvalidParameterError(f"add_object needs an ObjectSpec and a Placement, got "
                                        f"{type(spec).__name__} and {type(placement).__name__}")
        c = self._live()
        rgba = COLORS[spec.color]
        if spec.shape == "box":
            w, d, h = spec.size
            half = [w / 2, d / 2, h / 2]
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=c)
        else:
            r, h = spec.size
            col = p.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=h, physicsClientId=c)
            vis = p.createVisualShape(p.GEOM_CYLINDER, radius=r, length=h, rgbaColor=rgba, physicsClientId=c)
        z = TABLE_TOP_Z + spec.resting_height(placement.orientation)
        body = p.createMultiBody(spec.mass_kg, col, vis, basePosition=[placement.x, placement.y, z],
                                 baseOrientation=object_quaternion(placement), physicsClientId=c)
        p.changeDynamics(body, -1, lateralFriction=1.0, spinningFriction=0.001, rollingFriction=0.0005,
                         physicsClientId=c)
        self.objects[body] = (spec, placement)
        return body

    def add_marker(self, position: np.ndarray, *, radius_m: float = 0.03, color: str = "yellow") -> int:
        """A visual-only coloured sphere (the simulated human hand); returns its body id."""
        position = np.asarray(position, dtype=float)
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            raise InvalidParameterError(f"add_marker: position must be 3 finite numbers (m), got shape {position.shape}")
        if color not in COLORS:
            raise InvalidParameterError(f"add_marker: color must be one of {sorted(COLORS)}, got {color!r}")
        vis = p.createVisualShape(p.GEOM_SPHERE, radius=radius_m, rgbaColor=COLORS[color], physicsClientId=self.client)
        body = p.createMultiBody(0, -1, vis, basePosition=np.asarray(position, float).tolist(), physicsClientId=self.client)
        self.markers.append(body)
        return body

    def remove(self, body: int) -> None:
        """Delete an object or marker."""
        p.removeBody(body, physicsClientId=self.client)
        self.objects.pop(body, None)
        if body in self.markers:
            self.markers.remove(body)

    def clear(self) -> None:
        """Delete every object and marker."""
        for body in list(self.objects) + list(self.markers):
            self.remove(body)

    def object_pose(self, body: int) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) and rotation matrix (3, 3) of a body."""
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        return np.array(pos), np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)

    # --- time ----------------------------------------------------------------------------

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` steps of ``dt``."""
        self._live()
        for _ in range(n):
            p.stepSimulation(physicsClientId=self.client)
        self.steps += n

    @property
    def time_s(self) -> float:
        """Simulated time (s): whole steps since creation or :meth:`restart_clock`, times ``dt``."""
        return self.steps * self.dt

    def restart_clock(self) -> None:
        """Count simulated time from zero again (an episode that starts from a reset state).

        Time is kept as a step count, so differences of times are the same whatever ran before;
        restarting it makes the float times themselves the same as in a fresh world.
        """
        self.steps = 0

    def settle(self, seconds: float) -> None:
        """Step for ``seconds`` of simulated time with the current motor targets."""
        if not (np.isfinite(seconds) and seconds >= 0):
            raise InvalidParameterError(f"settle: seconds must be finite and >= 0, got {seconds}")
        self.step(int(round(seconds / self.dt)))

    def _live(self) -> int:
        if self.client < 0:
            raise SimulationError("the world is closed")
        return self.client

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        if self.client >= 0:
            try:
                p.disconnect(physicsClientId=self.client)
            except p.error:
                pass
            self.client = -1

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def pose_key(client: int) -> bytes:
    """What a render of the world depends on that physics changes: every body's id, base pose and joint angles.

    Two equal keys (same visual shapes, nothing added or removed in between) give identical
    camera images, so a frame can be reused instead of rendered again (:class:`CachedCamera`).
    """
    values: list[float] = []
    for i in range(p.getNumBodies(physicsClientId=client)):
        body = p.getBodyUniqueId(i, physicsClientId=client)
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=client)
        values += [float(body), *pos, *orn]
        n = p.getNumJoints(body, physicsClientId=client)
        if n:
            values += [s[0] for s in p.getJointStates(body, range(n), physicsClientId=client)]
    return np.asarray(values, dtype=np.float64).tobytes()


def object_quaternion(placement: Placement) -> tuple[float, float, float, float]:
    """Orientation of an object's body frame (its long axis is the body z) for ``placement``."""
    if placement.orientation == "vertical":
        return p.getQuaternionFromEuler([0.0, 0.0, placement.yaw])
    # Lying: turn the long (z) axis onto x by π/2 about y, then yaw about world z.
    return p.getQuaternionFromEuler([0.0, np.pi / 2, placement.yaw])


def random_placements(
    n: int,
    *,
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    yaw_range: tuple[float, float] = (-np.pi / 3, np.pi / 3),
    orientations: tuple[str, ...] = ORIENTATIONS,
    seed: int = 0,
) -> list[Placement]:
    """``n`` placements stratified over the rectangle, alternating orientations.

    Positions are a jittered grid (Latin-hypercube in x and y) so small ``n`` still covers the
    region; yaws are uniform in ``yaw_range``.
    """
    if n < 1:
        raise InvalidParameterError(f"n must be >= 1, got {n}")
    if not (isinstance(seed, int | np.integer) and seed >= 0):
        raise InvalidParameterError(f"seed must be an integer >= 0, got {seed!r}")
    rng = np.random.default_rng(seed)
    ux = (rng.permutation(n) + rng.uniform(size=n)) / n
    uy = (rng.permutation(n) + rng.uniform(size=n)) / n
    xs = x_range[0] + ux * (x_range[1] - x_range[0])
    ys = y_range[0] + uy * (y_range[1] - y_range[0])
    yaws = rng.uniform(*yaw_range, size=n)
    return [Placement(float(x), float(y), float(a), orientations[i % len(orientations)])
            for i, (x, y, a) in enumerate(zip(xs, ys, yaws, strict=True))]
