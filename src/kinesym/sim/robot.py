"""A robot arm with a parallel gripper in PyBullet, driven by a :class:`RobotSpec`: limits, IK,
tracking, fingers.

Everything robot-specific (URDF, joint names, grasp link, gripper limits, forces, friction,
base mount) comes from the spec (:mod:`kinesym.sim.robot_spec`); this module holds only the
behaviour, measured first on Baxter (``SIM-NOTES.md``):

* joints and links are looked up by name; the arm's joint vector has ``spec.n_joints`` entries;
* the grasp point is the spec's ``grasp_link``, exactly between the fingertips; the gripper
  approaches along its z axis and the fingers close along its y axis;
* IK solves PyBullet's damped least squares for all movable joints, keeps the arm values, and
  iterates (reset, re-solve) until the position error is below tolerance, restarting from the
  given seed, the spec's ``home_q`` and mid-range;
* joint values are wrapped by ±2π into their limits (Baxter's ``right_w2`` otherwise stalls);
* arm motors: position control with ``arm_force_n`` (Baxter: 300; the URDF efforts of 50/15 N·m
  let the uncompensated arm sag ~8 mm; the real Baxter runs gravity compensation);
* fingers: prismatic, position control with ``finger_force_n``, limits set at run time to the
  spec's ``finger_travel_m`` (Baxter: widened from 0.0208 to 0.03 m so 5–6 cm objects fit).

The spec is always given: a robot is never a default one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pybullet as p

from kinesym.errors import InvalidParameterError, SimulationError, UnreachableTarget
from kinesym.robots import RobotSpec, get_robot_spec, top_down_quaternion
from kinesym.sim._quiet import quiet_fd
from kinesym.sim.interpolate import interp_rows
from kinesym.sim.robot_spec import urdf_path

__all__ = ["Robot", "quaternion_from_matrix", "top_down_quaternion"]


class Robot:
    """A robot arm and parallel gripper loaded into a PyBullet client from a :class:`RobotSpec`.

    Parameters
    ----------
    client : int
        PyBullet physics client id.
    spec : RobotSpec or str
        The robot (a spec or a key of :data:`~kinesym.robots.ROBOT_SPECS`).
    arm_force_n, finger_force_n, finger_limit_m, position_gain, velocity_gain : float, optional
        Overrides of the spec's ``arm_force_n``, ``finger_force_n``, ``finger_travel_m``,
        ``position_gain`` and ``velocity_gain``.

    Attributes
    ----------
    spec : RobotSpec
        The spec, with the overrides applied.
    n_joints : int
        Number of arm joints.
    lower, upper : ndarray, shape (n_joints,)
        Arm joint limits in radians.
    finger_limit_m : float
        Travel of each finger (m); the tip gap opens to ``spec.open_gap_m``.
    """

    def __init__(
        self,
        client: int,
        spec: RobotSpec | str,
        *,
        arm_force_n: float | None = None,
        finger_force_n: float | None = None,
        finger_limit_m: float | None = None,
        position_gain: float | None = None,
        velocity_gain: float | None = None,
    ) -> None:
        spec = get_robot_spec(spec)
        overrides = {k: float(v) for k, v in (("arm_force_n", arm_force_n), ("finger_force_n", finger_force_n),
                                              ("finger_travel_m", finger_limit_m), ("position_gain", position_gain),
                                              ("velocity_gain", velocity_gain)) if v is not None}
        if finger_limit_m is not None and not 0.0 < finger_limit_m <= 0.04:
            raise InvalidParameterError(f"finger_limit_m must be in (0, 0.04], got {finger_limit_m}")
        if "finger_travel_m" in overrides:
            overrides["max_opening_m"] = min(spec.max_opening_m, spec.tip_gap_closed_m + 2 * overrides["finger_travel_m"])
        self.spec = spec = replace(spec, **overrides) if overrides else spec
        self.client = client
        urdf, search = urdf_path(spec)
        p.setAdditionalSearchPath(str(search), physicsClientId=client)
        try:
            with quiet_fd("stdout"):  # Bullet's URDF importer prints link names
                self.body = p.loadURDF(str(urdf), basePosition=list(spec.base_position),
                                       baseOrientation=list(spec.base_orientation), useFixedBase=True, flags=0,
                                       physicsClientId=client)
        except p.error as exc:  # pragma: no cover - depends on the installation
            raise SimulationError(f"PyBullet could not load {urdf}: {exc}") from None
        joints: dict[str, int] = {}
        links: dict[str, int] = {}
        self._movable: list[int] = []
        for j in range(p.getNumJoints(self.body, physicsClientId=client)):
            info = p.getJointInfo(self.body, j, physicsClientId=client)
            joints[info[1].decode()] = j
            links[info[12].decode()] = j
            if info[2] != p.JOINT_FIXED:
                self._movable.append(j)
        missing = [n for n in (*spec.arm_joints, *spec.finger_joints) if n not in joints]
        missing += [n for n in (spec.grasp_link, *spec.finger_links[0], *spec.finger_links[1]) if n not in links]
        if missing:
            raise SimulationError(f"{spec.name}: {urdf.name} has no joint/link named {missing}")
        self.n_joints = spec.n_joints
        self.arm = [joints[n] for n in spec.arm_joints]
        self.fingers = [joints[n] for n in spec.finger_joints]
        self.grasp_link = links[spec.grasp_link]
        self.finger_link_sets = (frozenset(links[n] for n in spec.finger_links[0]),
                                 frozenset(links[n] for n in spec.finger_links[1]))
        self.finger_links = sorted(self.finger_link_sets[0] | self.finger_link_sets[1])
        self._arm_in_movable = [self._movable.index(j) for j in self.arm]
        info = [p.getJointInfo(self.body, j, physicsClientId=client) for j in self.arm]
        self.lower = np.array([i[8] for i in info])
        self.upper = np.array([i[9] for i in info])
        self.home_q = np.asarray(spec.home_q, float)
        self.arm_force_n, self.finger_force_n = spec.arm_force_n, spec.finger_force_n
        self.finger_limit_m = spec.finger_travel_m
        self.position_gain, self.velocity_gain = spec.position_gain, spec.velocity_gain
        for j, (lo, hi) in zip(self.fingers, spec.finger_limits, strict=True):
            p.changeDynamics(self.body, j, jointLowerLimit=lo, jointUpperLimit=hi, physicsClientId=client)
        for link in self.finger_links:
            p.changeDynamics(self.body, link, lateralFriction=spec.finger_friction, physicsClientId=client)

    def arm_links(self) -> set[int]:
        """Link indices that move with the arm: those with an arm joint on their chain to the base."""
        from kinesym.sim.backdrop import links_moving_with

        return links_moving_with(self.client, self.body, self.arm)

    def top_down(self, yaw_rad: float) -> tuple[float, float, float, float]:
        """This gripper pointing straight down at ``yaw_rad`` (:meth:`RobotSpec.top_down_quaternion`)."""
        return self.spec.top_down_quaternion(yaw_rad)

    # --- state ---------------------------------------------------------------------------

    def joint_positions(self) -> np.ndarray:
        """Measured arm joint angles, shape (n_joints,), radians."""
        states = p.getJointStates(self.body, self.arm, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def finger_positions(self) -> np.ndarray:
        """Measured finger joint positions ``[left, right]``, shape (2,), metres."""
        states = p.getJointStates(self.body, self.fingers, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def reset_arm(self, q: np.ndarray, *, hold: bool = True) -> None:
        """Teleport the arm to ``q`` (n_joints,) with zero velocity; keep the motors there if ``hold``."""
        q = self._check_q(q, "q")
        for j, v in zip(self.arm, q, strict=True):
            p.resetJointState(self.body, j, float(v), 0.0, physicsClientId=self.client)
        if hold:
            self.command_arm(q)

    def reset_gripper(self, opening_m: float | None = None) -> None:
        """Teleport the fingers to ``opening_m`` per finger (default fully open) and hold them."""
        q = self.finger_limit_m if opening_m is None else float(opening_m)
        for j, v in zip(self.fingers, self.spec.finger_targets(q), strict=True):
            p.resetJointState(self.body, j, v, 0.0, physicsClientId=self.client)
        self.command_gripper(q)

    def grasp_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) and rotation (3, 3) of the grasp point between the fingertips."""
        s = p.getLinkState(self.body, self.grasp_link, computeForwardKinematics=True, physicsClientId=self.client)
        return np.array(s[4]), np.array(p.getMatrixFromQuaternion(s[5])).reshape(3, 3)

    def fk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Grasp-point pose for arm angles ``q`` (n_joints,), leaving the simulation state unchanged."""
        saved = self._save()
        try:
            for j, v in zip(self.arm, self._check_q(q, "q"), strict=True):
                p.resetJointState(self.body, j, float(v), 0.0, physicsClientId=self.client)
            return self.grasp_pose()
        finally:
            self._restore(saved)

    # --- inverse kinematics --------------------------------------------------------------

    def ik(
        self,
        position: np.ndarray,
        orientation: tuple[float, float, float, float],
        *,
        seed: np.ndarray | None = None,
        tol_m: float = 1e-3,
        tol_rad: float = 0.035,
        max_rounds: int = 30,
    ) -> np.ndarray:
        """Arm angles that put the grasp point at ``position`` with ``orientation``.

        Parameters
        ----------
        position : array, shape (3,)
            World position of the grasp point (m).
        orientation : quaternion (x, y, z, w)
            World orientation of the gripper (e.g. :func:`top_down_quaternion`).
        seed : array, shape (n_joints,), optional
            Initial guess (default: the current arm state); successive calls seeded with the
            previous answer give continuous joint paths.
        tol_m, tol_rad : float
            Accepted position and orientation errors.
        max_rounds : int
            Reset-and-resolve rounds of PyBullet's solver.

        Returns
        -------
        q : ndarray, shape (n_joints,)
            Within the joint limits. The simulation state is left unchanged.

        Raises
        ------
        UnreachableTarget
            If no solution within the limits reaches the tolerances.
        """
        target = np.asarray(position, dtype=float)
        if target.shape != (3,) or not np.all(np.isfinite(target)):
            raise InvalidParameterError(f"ik: position must be 3 finite numbers, got {position!r}")
        quat = np.asarray(orientation, dtype=float) if not isinstance(orientation, str) else np.zeros(0)
        if quat.shape != (4,) or not np.all(np.isfinite(quat)) or np.linalg.norm(quat) < 1e-9:
            raise InvalidParameterError(f"ik: orientation must be a quaternion (x, y, z, w), got {orientation!r}")
        if abs(np.linalg.norm(quat) - 1.0) > 1e-9:
            orientation = tuple(quat / np.linalg.norm(quat))
        goal_R = np.array(p.getMatrixFromQuaternion(orientation)).reshape(3, 3)
        seeds = [None if seed is None else self._check_q(seed, "seed"), self.home_q, (self.lower + self.upper) / 2]
        saved = self._save()
        best = (np.inf, np.inf)
        try:
            for start in seeds:
                if start is not None:
                    for j, v in zip(self.arm, start, strict=True):
                        p.resetJointState(self.body, j, float(v), 0.0, physicsClientId=self.client)
                for _ in range(max_rounds):
                    sol = p.calculateInverseKinematics(self.body, self.grasp_link, target.tolist(), orientation,
                                                       maxNumIterations=100, residualThreshold=1e-6,
                                                       physicsClientId=self.client)
                    q = self.wrap(np.asarray(sol)[self._arm_in_movable])
                    for j, v in zip(self.arm, q, strict=True):
                        p.resetJointState(self.body, j, float(v), 0.0, physicsClientId=self.client)
                    pos, R = self.grasp_pose()
                    err = (float(np.linalg.norm(pos - target)), _rotation_angle(R, goal_R))
                    best = min(best, err)
                    if err[0] < tol_m and err[1] < tol_rad:
                        return q
        finally:
            self._restore(saved)
        err_m, err_rad = best
        raise UnreachableTarget(
            f"ik: no arm configuration within the joint limits reaches {np.round(target, 3).tolist()} "
            f"(best error {1000 * err_m:.1f} mm, {np.degrees(err_rad):.1f} deg)"
        )

    def wrap(self, q: np.ndarray) -> np.ndarray:
        """Shift each angle by ±2π into its joint range where possible, then clip, shape (n_joints,)."""
        q = np.array(q, dtype=float)
        for k in range(q.size):
            for shift in (0.0, 2 * np.pi, -2 * np.pi):
                if self.lower[k] <= q[k] + shift <= self.upper[k]:
                    q[k] += shift
                    break
        return np.clip(q, self.lower, self.upper)

    # --- motors --------------------------------------------------------------------------

    def command_arm(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Position-control targets for the arm (n_joints,) with optional velocity feed-forward (n_joints,)."""
        kwargs = {}
        if qd is not None:
            kwargs["targetVelocities"] = np.asarray(qd, float).tolist()
        p.setJointMotorControlArray(
            self.body, self.arm, p.POSITION_CONTROL, targetPositions=np.asarray(q, float).tolist(),
            forces=[self.arm_force_n] * self.n_joints, positionGains=[self.position_gain] * self.n_joints,
            velocityGains=[self.velocity_gain] * self.n_joints, physicsClientId=self.client, **kwargs,
        )

    def command_gripper(self, opening_m: float) -> None:
        """Finger position targets: each finger at ``opening_m`` from closed (0 = closed)."""
        p.setJointMotorControlArray(
            self.body, self.fingers, p.POSITION_CONTROL, targetPositions=self.spec.finger_targets(opening_m),
            forces=[self.finger_force_n] * 2, physicsClientId=self.client,
        )

    def track(
        self,
        t: np.ndarray,
        q: np.ndarray,
        step: Callable[[], None],
        dt: float,
        *,
        record_every: int = 4,
        settle_s: float = 0.0,
        on_record: Callable[[float], None] | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Follow a joint trajectory with the position controllers, stepping the world.

        Targets are linearly interpolated at every physics step; the finite-difference
        velocity of the reference is fed forward.

        Parameters
        ----------
        t : ndarray, shape (n,)
            Reference time stamps (s), increasing, starting anywhere.
        q : ndarray, shape (n, n_joints)
            Reference joint angles (rad).
        step : callable
            Advances the physics by ``dt``.
        dt : float
            Physics time step (s).
        record_every : int
            Record the measured joints every this many steps.
        settle_s : float
            Extra time holding the last target (s).
        on_record : callable, optional
            Called with the elapsed time (s) at every recording (e.g. to render frames).

        Returns
        -------
        times : ndarray, shape (m,)
            Recording times from the start (s).
        joints : ndarray, shape (m, n_joints)
            Measured joint angles (rad).
        """
        t = np.asarray(t, float)
        q = np.asarray(q, float)
        if t.ndim != 1 or q.shape != (t.size, self.n_joints) or t.size < 2 or np.any(np.diff(t) <= 0):
            raise InvalidParameterError(f"track: need increasing t (n,) and q (n, {self.n_joints}), got {t.shape}, {q.shape}")
        qd = np.gradient(q, t, axis=0)
        t0 = t[0]
        n_steps = int(np.ceil((t[-1] - t0 + settle_s) / dt))
        times, joints = [0.0], [self.joint_positions()]
        for k in range(1, n_steps + 1):
            tk = min(t0 + k * dt, t[-1])
            ref = interp_rows(tk, t, q)
            vel = np.zeros(self.n_joints) if tk >= t[-1] else interp_rows(tk, t, qd)
            self.command_arm(ref, vel)
            step()
            if k % record_every == 0 or k == n_steps:
                times.append(k * dt)
                joints.append(self.joint_positions())
                if on_record is not None:
                    on_record(k * dt)
        return np.array(times), np.array(joints)

    # --- helpers -------------------------------------------------------------------------

    def _check_q(self, q: np.ndarray, name: str) -> np.ndarray:
        arr = np.asarray(q, dtype=float)
        if arr.shape != (self.n_joints,) or not np.all(np.isfinite(arr)):
            raise InvalidParameterError(f"{name} must be {self.n_joints} finite joint angles, got shape {arr.shape}")
        return arr

    def _save(self) -> list[tuple[float, float]]:
        states = p.getJointStates(self.body, self.arm, physicsClientId=self.client)
        return [(s[0], s[1]) for s in states]

    def _restore(self, saved: list[tuple[float, float]]) -> None:
        for j, (pos, vel) in zip(self.arm, saved, strict=True):
            p.resetJointState(self.body, j, pos, vel, physicsClientId=self.client)


def _rotation_angle(Ra: np.ndarray, Rb: np.ndarray) -> float:
    """Angle of the relative rotation ``Raᵀ Rb`` (rad)."""
    c = (np.trace(Ra.T @ Rb) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def quaternion_from_matrix(R: np.ndarray) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of a rotation matrix, Shepperd's method (largest-term branch)."""
    m = np.asarray(R, float)
    tr = np.trace(m)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        w, x, y, z = 0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        w, x, y, z = (m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        w, x, y, z = (m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        w, x, y, z = (m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s
    return (float(x), float(y), float(z), float(w))
