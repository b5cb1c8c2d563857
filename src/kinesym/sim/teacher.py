"""A scripted stand-in for kinesthetic teaching: human-like reaches, recorded as y_t.

A person guiding the robot's arm moves the hand along a smooth curve with a bell-shaped speed
profile and comes onto the object along the gripper's approach axis. The teacher here
draws such a reach with random variation:

* the path is a cubic Bézier from the ready pose to a *pre-grasp* point ``approach_m``
  back along the approach axis, with the first control point lifted and jittered (a
  random via region) and the second on the approach axis (so the hand arrives aligned),
  followed by the straight approach onto the target;
* the whole path is timed by one minimum-jerk profile over its arc length
  (Flash & Hogan 1985, ``s(τ) = 10τ³ − 15τ⁴ + 6τ⁵``), with a random duration;
* the gripper turns from the ready orientation to the grasp orientation (slerp) while
  transporting, and keeps it during the approach.

The grasp the teacher reaches for is the one perception reports (the planned contacts'
direction and width around the perceived object centre, no deeper than the palm allows:
:func:`~kinesym.sim.grasp_exec.grasp_target`),
so the demonstrations tie the perceived state to a grasp the robot can later find again;
for the human variant the target is the perceived hand marker, approached from above.

The Cartesian path becomes a joint path by IK seeded with the previous solution, is
executed on the simulated arm, and the *measured* joint angles are recorded with the
object state perceived on the chest camera before the reach (the paper's eq. 4,
``y_t = [y^O_1..9, y^R_1..n]`` with the robot's ``n_joints`` joints). Perception is injected
as a callable, so of :mod:`kinesym.perception` this module uses only the camera maths
(:func:`~kinesym.perception.camera.camera_to_world`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pybullet as p

from kinesym.errors import InvalidParameterError, UnreachableTarget
from kinesym.perception.camera import camera_to_world
from kinesym.sim.camera import ChestCamera
from kinesym.sim.grasp_exec import grasp_lift_hold, grasp_target
from kinesym.sim.min_jerk import min_jerk
from kinesym.sim.robot import Robot, quaternion_from_matrix
from kinesym.sim.world import TABLE_TOP_Z, ObjectSpec, Placement, World
from kinesym.types import Demonstration, RGBDFrame

#: ``perceive(frame) -> state9`` in the camera frame: centroid, grasp point 1, grasp point 2.
Perceive = Callable[[RGBDFrame], np.ndarray]


@dataclass(frozen=True)
class TeacherConfig:
    """Variability of the scripted demonstrations.

    Attributes
    ----------
    duration_s : (float, float)
        Range of the reach duration (s).
    approach_m : (float, float)
        Range of the straight final approach length (m).
    lift_m : (float, float)
        Range of how far the first Bézier control point rises above the start (m).
    via_jitter_m : float
        Half-width of the uniform jitter of the first control point (m).
    ik_hz : float
        Rate of IK samples along the path (Hz).
    record_every : int
        Physics steps between recorded samples (4 at 240 Hz = 60 Hz).
    settle_s : float
        Time holding the final pose before the recording ends (s).
    max_joint_step_rad : float
        Largest allowed joint change between IK samples (a jump means IK changed branch).
    """

    duration_s: tuple[float, float] = (2.6, 3.4)
    approach_m: tuple[float, float] = (0.08, 0.12)
    lift_m: tuple[float, float] = (0.02, 0.08)
    via_jitter_m: float = 0.04
    ik_hz: float = 40.0
    record_every: int = 4
    settle_s: float = 0.25
    max_joint_step_rad: float = 0.35


def reach_path(start: np.ndarray, target: np.ndarray, approach_axis: np.ndarray, *, approach_m: float,
               lift_m: float, via_offset: np.ndarray, n: int = 400) -> tuple[np.ndarray, np.ndarray, float]:
    """A reach polyline: cubic Bézier to the pre-grasp point, then the straight approach.

    The Bézier's first control point is a quarter of the way to the pre-grasp point in the
    horizontal plane, raised by ``lift_m`` and displaced by ``via_offset``; the second lies on
    the approach axis, 30 % of the transport distance before the pre-grasp point, so the hand
    arrives moving along the approach axis.

    Parameters
    ----------
    start, target : array, shape (3,)
        Grasp-point positions at the start and at the grasp (m).
    approach_axis : array, shape (3,)
        Unit direction of the final motion (the gripper's z axis at the grasp).
    approach_m, lift_m : float
        Length of the final approach; rise of the first control point (m).
    via_offset : array, shape (3,)
        Extra displacement of the first control point (the random via region), m.
    n : int
        Number of samples of the polyline.

    Returns
    -------
    points : ndarray, shape (n, 3)
    arc : ndarray, shape (n,)
        Normalized arc length in [0, 1].
    pre_arc : float
        Normalized arc length of the pre-grasp point.
    """
    a = np.asarray(approach_axis, float) / np.linalg.norm(approach_axis)
    pre = target - approach_m * a
    c1 = start + 0.25 * (pre - start) * np.array([1.0, 1.0, 0.0]) + np.array([0.0, 0.0, lift_m]) + via_offset
    c2 = pre - 0.3 * np.linalg.norm(pre - start) * a
    n_b = int(0.8 * n)
    s = np.linspace(0.0, 1.0, n_b)[:, None]
    bez = (1 - s) ** 3 * start + 3 * (1 - s) ** 2 * s * c1 + 3 * (1 - s) * s**2 * c2 + s**3 * pre
    line = pre + np.linspace(0.0, 1.0, n - n_b + 1)[1:, None] * (target - pre)
    pts = np.vstack([bez, line])
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    return pts, arc / arc[-1], float(arc[n_b - 1] / arc[-1])


def check_reachable(robot: Robot, spec: ObjectSpec, placement: Placement, *, tol_m: float = 0.01) -> None:
    """Raise :class:`~kinesym.errors.UnreachableTarget` if no top-down grasp reaches the object.

    A quick test on the placement itself (not on perception): IK for the grasp point at the
    object's centre, gripper pointing down, at three yaws across the gripper's useful range
    (around the spec's ``grasp_yaw_center_rad``);
    the loose tolerances only reject placements that are clearly out of the arm's workspace.
    """
    centre = np.array([placement.x, placement.y, TABLE_TOP_Z + spec.resting_height(placement.orientation)])
    err: UnreachableTarget | None = None
    center = robot.spec.grasp_yaw_center_rad
    for yaw in (center, center - 1.2, center + 1.2):
        try:
            robot.ik(centre, robot.top_down(yaw), tol_m=tol_m, tol_rad=0.2, max_rounds=10)
            return
        except UnreachableTarget as exc:
            err = exc
    raise UnreachableTarget(f"placement ({placement.x:.3f}, {placement.y:.3f}) is out of the arm's reach: {err}")


class Teacher:
    """Scripted kinesthetic teacher for reach-to-grasp and reach-to-human demonstrations.

    Parameters
    ----------
    world : World
    camera : ChestCamera
    perceive : callable
        ``perceive(frame) -> state9`` (9,) in the camera frame.
    config : TeacherConfig
    seed : int
        Seed of all random variation.
    """

    def __init__(self, world: World, camera: ChestCamera, perceive: Perceive, *,
                 config: TeacherConfig | None = None, seed: int = 0) -> None:
        self.world, self.camera, self.perceive = world, camera, perceive
        self.config = config or TeacherConfig()
        if not (isinstance(seed, int | np.integer) and seed >= 0):
            raise InvalidParameterError(f"seed must be an integer >= 0, got {seed!r}")
        self.rng = np.random.default_rng(seed)
        self.seed = seed

    def perceive_state(self) -> tuple[np.ndarray, RGBDFrame]:
        """Render the chest camera and perceive; returns state9 (camera frame) and the frame."""
        frame = self.camera.render(self.world.client)
        state = np.asarray(self.perceive(frame), dtype=float)
        if state.shape != (9,) or not np.all(np.isfinite(state)):
            raise InvalidParameterError(f"perceive must return 9 finite numbers, got shape {state.shape}")
        return state, frame

    def demonstrate_grasp(self, spec: ObjectSpec, placement: Placement, *, verify: bool = True,
                          index: int = 0) -> Demonstration:
        """Place ``spec`` at ``placement``, perceive it, reach to its grasp points and record.

        With ``verify`` the teacher also closes, lifts and holds, and stores the physics
        judgement in ``meta["grasp"]`` (the demonstration itself is the reach only).

        Raises
        ------
        UnreachableTarget
            If the placement or the perceived grasp is outside the arm's workspace.
        """
        world = self.world
        world.clear()
        world.reset_robot()
        check_reachable(world.robot, spec, placement)
        body = world.add_object(spec, placement)
        world.settle(0.2)
        state, frame = self.perceive_state()
        points = camera_to_world(frame.T_world_camera, state[3:].reshape(2, 3))
        centroid = camera_to_world(frame.T_world_camera, state[:3])
        target, yaw = grasp_target(frame, points, centroid, robot=world.robot.spec)
        demo = self._reach(state, target, world.robot.top_down(yaw), np.array([0.0, 0.0, -1.0]),
                           meta={"task": "object", "index": index, "seed": self.seed, "object": spec.__dict__,
                                 "placement": placement.to_dict(), "target": target.tolist(), "yaw": yaw})
        if verify:
            demo.meta["grasp"] = grasp_lift_hold(world, body).to_dict()
        return demo

    def demonstrate_handover(self, hand_position: np.ndarray, *, color: str = "yellow", index: int = 0,
                             marker: bool = True) -> Demonstration:
        """Put a coloured marker (the human's hand) at ``hand_position``, perceive it, reach to it.

        The gripper comes down onto the hand from above (as when taking an object from a
        person's open hand) and ends with its grasp point at the perceived hand position.
        With ``marker=False`` the hand is already there (the simulated human's glove).
        """
        world = self.world
        if marker:
            world.clear()
        world.reset_robot()
        if marker:
            world.add_marker(np.asarray(hand_position, float), color=color)
        state, frame = self.perceive_state()
        target = camera_to_world(frame.T_world_camera, state[:3])
        return self._reach(state, target, world.robot.top_down(world.robot.spec.ready_yaw), np.array([0.0, 0.0, -1.0]),
                           meta={"task": "human", "index": index, "seed": self.seed,
                                 "hand_position": np.asarray(hand_position, float).tolist(), "target": target.tolist()})

    def _reach(self, state: np.ndarray, target: np.ndarray, orientation: tuple[float, ...], axis: np.ndarray,
               meta: dict) -> Demonstration:
        cfg, rng, world, robot = self.config, self.rng, self.world, self.world.robot
        duration = float(rng.uniform(*cfg.duration_s))
        start = np.array(world.ready_position)
        pts, arc, pre_arc = reach_path(start, target, axis, approach_m=float(rng.uniform(*cfg.approach_m)),
                              lift_m=float(rng.uniform(*cfg.lift_m)),
                              via_offset=rng.uniform(-cfg.via_jitter_m, cfg.via_jitter_m, size=3))
        n = max(int(duration * cfg.ik_hz), 10)
        t = np.linspace(0.0, duration, n)
        s = min_jerk(t / duration)
        pos = np.stack([np.interp(s, arc, pts[:, k]) for k in range(3)], axis=1)
        q_start = quaternion_from_matrix(robot.grasp_pose()[1])
        qs = [world.ready_q]
        for k in range(1, n):
            frac = min(s[k] / pre_arc, 1.0)
            orn = p.getQuaternionSlerp(q_start, orientation, float(min_jerk(frac)))
            qs.append(robot.ik(pos[k], orn, seed=qs[-1]))
            if np.max(np.abs(qs[-1] - qs[-2])) > cfg.max_joint_step_rad:
                raise UnreachableTarget(f"teacher: IK changed branch at {np.round(pos[k], 3).tolist()} "
                                        f"({np.max(np.abs(qs[-1] - qs[-2])):.2f} rad in one step)")
        q = np.array(qs)
        times, joints = robot.track(t, q, world.step, world.dt, record_every=cfg.record_every, settle_s=cfg.settle_s)
        hand = np.array([robot.fk(qk)[0] for qk in joints])
        meta = dict(meta, duration_s=float(times[-1]), reach_error_m=float(np.linalg.norm(robot.grasp_pose()[0] - target)))
        return Demonstration(t=times, object_state=state, joints=joints, extra={"grasp_point": hand}, meta=meta)

