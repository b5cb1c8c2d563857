"""Joint + gripper trajectories: the teacher's Cartesian scripts and their tracking in physics.

A skill's state trajectory has ``n_joints + 1`` robot channels: the arm joints of the robot's spec
(rad) and the gripper *command* (opening of each finger from closed, m), as a person teaching a
robot kinesthetically moves the arm and presses the cuff's gripper button. The teacher (IK is
allowed only here) turns a script of Cartesian :class:`Move` and :class:`Grip` segments into
such a trajectory; :func:`track` executes any of them — the teacher's, or a conditioned
ProMP's mean — with the position controllers, reading the gripper channel as open/closed
about half the finger travel.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as p

from kinesym.errors import InvalidParameterError, UnreachableTarget
from kinesym.sim.min_jerk import min_jerk
from kinesym.sim.robot import Robot, quaternion_from_matrix

#: Rate at which :func:`track` records the measured joints by default (Hz).
RECORD_HZ = 60.0


@dataclass(frozen=True, eq=False)
class Move:
    """Carry the grasp point along a polyline with minimum-jerk timing over its arc length.

    Attributes
    ----------
    points : ndarray, shape (n, 3)
        The path, world (m); the first point is where the previous segment ended.
    yaw : float
        Gripper yaw (rad) of the robot's top-down orientation
        (:meth:`~kinesym.robots.RobotSpec.top_down_quaternion`), reached at ``turn`` of the arc
        length and kept after it.
    duration_s : float
    turn : float
        Fraction of the arc over which the orientation is slerped (min-jerk weighted).
    """

    points: np.ndarray
    yaw: float
    duration_s: float
    turn: float = 1.0


@dataclass(frozen=True)
class Grip:
    """Hold the arm still and command the gripper ``opening_m`` for ``duration_s``."""

    opening_m: float
    duration_s: float


def _arc(points: np.ndarray) -> np.ndarray:
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    return arc / arc[-1] if arc[-1] > 0 else np.linspace(0.0, 1.0, len(points))


def script_to_joints(robot: Robot, q0: np.ndarray, grip0: float, segments: Sequence[Move | Grip], *,
                     ik_hz: float = 20.0, max_joint_step_rad: float = 0.35) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint waypoints of a Cartesian script by IK seeded with the previous solution.

    Returns
    -------
    t : ndarray, shape (n,)
        Seconds from the start.
    q : ndarray, shape (n, n_joints)
    grip : ndarray, shape (n,)
        Gripper command (m per finger).

    Raises
    ------
    UnreachableTarget
        IK failed or jumped to another branch.
    """
    ts, qs, gs = [0.0], [np.asarray(q0, float)], [float(grip0)]
    orn = quaternion_from_matrix(robot.fk(qs[0])[1])
    for seg in segments:
        t0 = ts[-1]
        if isinstance(seg, Grip):
            n = max(int(seg.duration_s * ik_hz), 2)
            for k in range(1, n + 1):
                ts.append(t0 + seg.duration_s * k / n)
                qs.append(qs[-1])
                gs.append(float(seg.opening_m))
            continue
        pts = np.asarray(seg.points, float)
        arc = _arc(pts)
        n = max(int(seg.duration_s * ik_hz), 4)
        start_orn, goal_orn = orn, robot.top_down(seg.yaw)
        for k in range(1, n + 1):
            s = float(min_jerk(k / n))
            pos = np.array([np.interp(s, arc, pts[:, i]) for i in range(3)])
            w = float(min_jerk(min(s / max(seg.turn, 1e-6), 1.0)))
            o = p.getQuaternionSlerp(start_orn, goal_orn, w)
            q = robot.ik(pos, o, seed=qs[-1], tol_m=2e-3)
            if np.max(np.abs(q - qs[-1])) > max_joint_step_rad:
                raise UnreachableTarget(f"teacher: IK changed branch at {np.round(pos, 3).tolist()}")
            ts.append(t0 + seg.duration_s * k / n)
            qs.append(q)
            gs.append(gs[-1])
        orn = tuple(goal_orn)
    return np.array(ts), np.array(qs), np.array(gs)


@dataclass(frozen=True, eq=False)
class Tracked:
    """A tracked trajectory: measured joints and commanded gripper at the recording rate.

    Attributes
    ----------
    t : ndarray, shape (m,)
    joints : ndarray, shape (m, n_joints)
    grip : ndarray, shape (m,)
    duration_s : float
        Simulated time spent, waits included.
    aborted : str
        ``""`` or why the motion stopped early.
    """

    t: np.ndarray
    joints: np.ndarray
    grip: np.ndarray
    duration_s: float
    aborted: str = ""


def track(scene, t: np.ndarray, q: np.ndarray, grip: np.ndarray, *, gate: Callable[[], bool] | None = None,
          max_wait_s: float = 1.5, record_every: int | None = None, ease_s: float = 0.3,
          monitor: Callable[[float, float], float] | None = None, max_stop_s: float = 10.0) -> Tracked:
    """Follow ``q`` (n, n_joints) and the gripper channel ``grip`` (n,) at times ``t`` (n,), stepping ``scene``.

    Targets are interpolated at every physics step with finite-difference velocity
    feed-forward. If the arm is away from ``q[0]`` it first eases there over ``ease_s``. The
    gripper is commanded open while the channel is above half the finger travel, closed
    below. When it is about to open and ``gate`` is given, the trajectory's clock stops until
    ``gate()`` is true (checked every 4 steps); if ``max_wait_s`` passes first, the rest of
    the motion runs with the gripper kept closed and ``aborted`` says so. The measured joints are
    recorded every ``record_every`` steps (default: at 60 Hz whatever the physics step).

    ``monitor(t, dt) -> scale`` (speed and separation monitoring, :mod:`kinesym.skills.safety`)
    scales the trajectory's clock at every step: 1 runs it as planned, 0 holds the arm where
    it is; the clock resumes when the scale does. After ``max_stop_s`` of standing still the
    motion is given up (``aborted = "safety stop"``).
    """
    t, q, grip = np.asarray(t, float), np.asarray(q, float), np.asarray(grip, float)
    world, robot = scene.world, scene.world.robot
    n_joints = robot.n_joints
    if t.ndim != 1 or q.shape != (t.size, n_joints) or grip.shape != t.shape or t.size < 2 or np.any(np.diff(t) <= 0):
        raise InvalidParameterError(f"track: need increasing t (n,), q (n, {n_joints}), grip (n,); "
                                    f"got {t.shape}, {q.shape}, {grip.shape}")
    dt, half = world.dt, 0.5 * robot.finger_limit_m
    if record_every is None:
        record_every = max(1, int(round(1.0 / (RECORD_HZ * dt))))
    start_time = world.time_s
    q_now = robot.joint_positions()
    if np.max(np.abs(q[0] - q_now)) > 0.02:
        n_e = max(int(ease_s / dt), 2)
        tt = np.linspace(0.0, ease_s, n_e)
        ease = q_now + min_jerk(tt / ease_s)[:, None] * (q[0] - q_now)
        t = np.concatenate([tt, t - t[0] + ease_s + dt])
        q = np.vstack([ease, q])
        grip = np.concatenate([np.full(n_e, grip[0]), grip])
    grid = np.arange(t[0], t[-1] + 0.5 * dt, dt)
    qd = np.gradient(q, t, axis=0)
    ref = np.stack([np.interp(grid, t, q[:, i]) for i in range(n_joints)], axis=1)
    vel = np.stack([np.interp(grid, t, qd[:, i]) for i in range(n_joints)], axis=1)
    vel[-1] = 0.0
    opens = np.interp(grid, t, grip) > half
    times, joints, grips = [], [], []
    is_open = bool(opens[0])
    scene.command_gripper(robot.finger_limit_m if is_open else 0.0)
    clock, waited, stopped, aborted, n_step = 0.0, 0.0, 0.0, "", 0
    last = grid.size - 1
    while True:
        k = min(int(clock), last)
        if opens[k] and not is_open and gate is not None and not aborted and not gate():
            if waited < max_wait_s:
                scene.step(4)
                waited += 4 * dt
                continue
            aborted = "gate"  # keep holding and finish the motion (the arm goes home with the object)
        if aborted == "gate":
            opens[k] = False
        if opens[k] != is_open:
            is_open = bool(opens[k])
            scene.command_gripper(robot.finger_limit_m if is_open else 0.0)
        scale = 1.0 if monitor is None else float(monitor(world.time_s, dt))
        if scale <= 0.0:
            if stopped < max_stop_s:
                stopped += dt
            else:
                aborted, scale = aborted or "safety stop", 1.0
        nxt = min(k + 1, last)
        robot.command_arm(ref[k] + (clock - k) * (ref[nxt] - ref[k]), scale * vel[k])
        scene.step()
        if n_step % record_every == 0:
            times.append(world.time_s - start_time)
            joints.append(robot.joint_positions())
            grips.append(robot.finger_limit_m if is_open else 0.0)
        n_step += 1
        if clock >= last:
            break
        clock = min(clock + scale, float(last))
    return Tracked(np.array(times), np.array(joints), np.array(grips), world.time_s - start_time, aborted)
