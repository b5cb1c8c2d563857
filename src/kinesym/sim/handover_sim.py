"""One physical handover between the robot's arm and the simulated human, judged by physics.

:class:`HandoverScene` holds the world, the human (:class:`~kinesym.sim.human.Human`), the
chest camera and the object. :meth:`HandoverScene.run` plays one episode:

1. set-up — robot at :data:`ROBOT_START`, gripper down at its spec's ready yaw; the object (an upright
   cylinder) in the giver's hand (:meth:`~kinesym.sim.exchange.HandoverKind.hold_in_giver`: ``give``,
   closed in the gripper; ``take``, resting on the human's glove, held);
2. the human's hand follows a :class:`~kinesym.sim.hand_motion.HandMotion` (joint path by IK
   at :data:`HUMAN_IK_HZ`, interpolated every physics step);
3. every camera frame (``frame_hz``) the chest camera renders, ``perceive(frame)`` locates the
   glove and the :class:`Controller` updates the arm's reference, which the position
   controllers track at every physics step;
4. the exchange, the kind's protocol (:meth:`~kinesym.sim.exchange.HandoverKind.exchange`) — ``give``:
   once the hand closed on the object (a constraint made only on touch) the person pulls it gently;
   the robot feels the pull in its fingers (:class:`~kinesym.sim.touch.TugSense`) and opens;
   ``take``: when the controller says it is in place the gripper closes and, once both fingers
   touch the object, the human lets go;
5. both retract and the scene holds for ``hold_s``; :func:`~kinesym.sim.handover_judge.judge`
   decides from contacts, constraints and the object's history, the end with the kind's
   :meth:`~kinesym.sim.exchange.HandoverKind.end_failure`.

Perception and the controllers are injected, so nothing here imports perception or the ProMP.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pybullet as p

from kinesym.errors import InvalidParameterError, ObjectNotFound
from kinesym.robots import RobotSpec
from kinesym.sim.backdrop import BackdropCamera, cull_unseen_links, culled_links_drawn, still_links
from kinesym.sim.camera import ChestCamera
from kinesym.sim.exchange import HandoverKind, handover_kind
from kinesym.sim.hand_motion import HandMotion
from kinesym.sim.handover_judge import EpisodeLog, judge
from kinesym.sim.human import Human
from kinesym.sim.interpolate import interp_rows
from kinesym.sim.min_jerk import min_jerk
from kinesym.sim.third_person import VIEW_HZ, third_person_camera
from kinesym.sim.world import ObjectSpec, Placement, World
from kinesym.types import RGBDFrame

#: Grasp-point position of the arm before a handover (world, m), gripper down at the ready yaw.
ROBOT_START = (0.50, -0.42, 0.12)
#: The object handed over: an upright green cylinder.
HANDOVER_OBJECT = ObjectSpec("cylinder", (0.02, 0.12), "green", 0.1)
#: The gripper holds the object this far below its top (m).
GRIP_BELOW_TOP_M = 0.03
#: Rate of the human's IK samples along the hand path (Hz).
HUMAN_IK_HZ = 30.0
#: Palm rest position relative to the default stance's shoulder is taken from the model; the
#: handover points are sampled in this box (world, m): above the table, reachable by both.
HANDOVER_BOX = (np.array([0.74, -0.36, -0.02]), np.array([0.83, -0.14, 0.08]))
#: Where the palm starts (world, m): low, in front of the human's hip.
HAND_START = np.array([1.06, -0.12, -0.10])

#: How far the person pulls an object the robot holds before the robot lets go (m, towards the person).
TUG_M = 0.025
#: Physics steps between samples of contacts, distance and the object's state.
SAMPLE_EVERY = 2

#: ``perceive(frame) -> glove position (3,) world`` or raises ObjectNotFound.
Perceive = Callable[[RGBDFrame], np.ndarray]


class Controller(Protocol):
    """What drives the arm during an episode (teacher, Interaction ProMP, baselines)."""

    def start(self, scene: HandoverScene, kind: HandoverKind, q0: np.ndarray) -> None: ...

    def on_frame(self, t: float, glove: np.ndarray | None) -> None: ...

    def command(self, t: float) -> tuple[np.ndarray, np.ndarray]: ...

    def wants_frames(self, t: float) -> bool: ...

    def in_place(self, t: float) -> bool: ...


@dataclass
class EpisodeConfig:
    """Timing of one episode.

    Attributes
    ----------
    dt : float
        Physics step (s) — the world's.
    frame_hz : float
        Camera rate (simulated Hz), >= 15.
    time_limit_s : float
        The exchange must happen within this time after the hand stops (s).
    hold_s : float
        Time after the retreat before judging (s).
    retract_s : float
        Duration of the retreat of both partners (s).
    """

    frame_hz: float = 15.0
    time_limit_s: float = 3.0
    hold_s: float = 0.6
    retract_s: float = 0.8
    frames: list = field(default_factory=list)  # filled with RGB images when recording


class HandoverScene:
    """World + human + camera + object for handover episodes (the robot loads once).

    Parameters
    ----------
    world : World
    human : Human
    camera : ChestCamera
    """

    def __init__(self, world: World, human: Human, camera: ChestCamera) -> None:
        self.world, self.human, self.camera = world, human, camera
        self.robot = world.robot
        self.orientation = self.robot.top_down(world.ready_yaw)
        self.q_start = self.robot.ik(np.array(ROBOT_START), self.orientation, seed=world.ready_q)
        self.body: int | None = None
        self.culled = cull_unseen_links(world, camera, hide=[human.body])
        # the floor, table, pedestal, torso and the person's still body are drawn once, not every frame
        self.camera = BackdropCamera(camera, world.client, still_links(
            world.client, [world.floor, world.table], {self.robot.body: self.robot.arm, human.body: human.arm}))
        self._last_path: tuple[bytes, tuple[np.ndarray, np.ndarray]] | None = None
        self._motion: HandMotion | None = None  # the episode's, for the person's reach-in

    @classmethod
    def create(cls, robot: str | RobotSpec, *, width: int = 160, height: int = 120, seed: int = 0,
               dt: float = 1.0 / 120.0) -> HandoverScene:
        """A new world with ``robot`` (a spec or its name; physics step ``dt``: 1/120 s holds objects as
        well as 1/240 s), the human across the table and a ``width`` x ``height`` camera on the robot's mount."""
        world = World(robot, dt=dt)
        return cls(world, Human(world), ChestCamera.for_robot(world.spec, width, height, seed=seed))

    def close(self) -> None:
        self.world.close()

    # --- set-up ------------------------------------------------------------------------

    def reset(self, direction: str | HandoverKind, motion: HandMotion) -> None:
        """Arm at the start, human hand at ``motion.start``, object in the giver's hand."""
        kind = handover_kind(direction)
        world, robot, human = self.world, self.robot, self.human
        human.reset_pose()
        world.clear()
        robot.reset_arm(self.q_start)
        human.set_hand(motion.start)
        self.body = world.add_object(HANDOVER_OBJECT, Placement(0.6, -0.3))
        kind.hold_in_giver(robot, human, self.body, HANDOVER_OBJECT, GRIP_BELOW_TOP_M)
        world.settle(0.25)

    def object_position(self) -> np.ndarray:
        return np.array(p.getBasePositionAndOrientation(self.body, physicsClientId=self.world.client)[0])

    def robot_target(self, direction: str | HandoverKind, hand_target: np.ndarray) -> np.ndarray:
        """Grasp-point goal of the robot for a hand stopping at ``hand_target`` (ground truth, the teacher's):
        the object just touching the glove where the kind meets it (:meth:`HandoverKind.meeting_centre`;
        ``give``: beside the glove's robot-facing side, ``take``: resting on it), gripped
        :data:`GRIP_BELOW_TOP_M` below its top."""
        kind, human = handover_kind(direction), self.human
        saved = human.q.copy()
        human._reset(human.ik(hand_target))
        probe = self.world.add_object(HANDOVER_OBJECT, Placement(0.6, -0.3))
        try:
            p.resetBasePositionAndOrientation(probe, list(hand_target), [0, 0, 0, 1], physicsClientId=self.world.client)
            centre = kind.meeting_centre(human, probe, np.asarray(hand_target, float))
        finally:
            self.world.remove(probe)
            human._reset(saved)
        return centre + np.array([0.0, 0.0, HANDOVER_OBJECT.length / 2 - GRIP_BELOW_TOP_M])

    # --- the episode -------------------------------------------------------------------

    def human_path(self, motion: HandMotion, t_end: float) -> tuple[np.ndarray, np.ndarray]:
        """The human's joint path for ``motion`` up to ``t_end``: times (n,), joints (n, n_joints)."""
        t = np.arange(0.0, t_end + 1e-9, 1.0 / HUMAN_IK_HZ)
        t = t[(t <= motion.onset_s) | (t >= motion.onset_s)]
        qs = []
        for tk in t:
            q = self.human.ik(motion.position(tk))
            self.human._reset(q)
            qs.append(q)
        return t, np.array(qs)

    def _path_of(self, motion: HandMotion) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`human_path` up to the arrival, computed once for consecutive runs of one motion.

        The path is the human's IK from the pose :meth:`reset` gives for ``motion`` (the robot
        plays no part in it), so the controllers compared on one motion share it exactly.
        """
        key = np.concatenate([motion.start, motion.target, motion.via,
                              [motion.speed_factor, motion.delay_s, motion.nominal_s]]).tobytes()
        if self._last_path is None or self._last_path[0] != key:
            self._last_path = (key, self.human_path(motion, motion.arrival_s))
        return self._last_path[1]

    def run(self, direction: str | HandoverKind, motion: HandMotion, controller: Controller, perceive: Perceive, *,
            config: EpisodeConfig | None = None, record: bool = False) -> EpisodeLog:
        """Play one handover; returns the log with the judgement (see module docstring)."""
        kind = handover_kind(direction)
        self._motion = motion
        cfg = config or EpisodeConfig()
        if not 15.0 <= cfg.frame_hz <= 60.0:
            raise InvalidParameterError(f"frame_hz must be in [15, 60], got {cfg.frame_hz}")
        world, robot, human = self.world, self.robot, self.human
        self.reset(kind, motion)
        q_h0 = human.q.copy()
        th, qh = self._path_of(motion)
        human._reset(q_h0)
        log = EpisodeLog(direction=kind.name, motion=motion)
        view = third_person_camera() if record else None
        view_every = max(1, int(round(1.0 / (VIEW_HZ * world.dt))))
        controller.start(self, kind, robot.joint_positions())
        dt, every = world.dt, max(1, int(round(1.0 / (cfg.frame_hz * world.dt))))
        t_limit = motion.arrival_s + cfg.time_limit_s
        step, t = 0, 0.0
        exchange_t, retreat = None, None
        exchange = kind.exchange(self)
        while True:
            t = step * dt
            # --- the human's hand
            if t <= motion.arrival_s + 1e-9:
                human._reset(interp_rows(t, th, qh))
                human.hold()
                human._drag()
            elif retreat is not None:
                if step % 2 == 0:
                    human.set_hand(retreat["hand"](t))
            elif step % 2 == 0:
                exchange.person_acts(t, exchange_t is not None)
            # --- the camera and the controller
            if step % every == 0 and retreat is None and controller.wants_frames(t):
                frame = self.camera.render(world.client)
                try:
                    glove = np.asarray(perceive(frame), dtype=float)
                except ObjectNotFound:
                    glove = None
                log.frames.append((t, glove, robot.joint_positions()))
                if record:
                    log.images.append((t, frame.rgb))
                controller.on_frame(t, glove)
            elif record and step % every == 0 and t < (retreat or {}).get("t0", np.inf) + cfg.retract_s:
                log.images.append((t, self.camera.render(world.client).rgb))
            if view is not None and step % view_every == 0:
                with culled_links_drawn(world.client, self.robot.body, self.culled):
                    log.views.append((t, view.render(world.client).rgb))
            # --- the arm
            if retreat is None:
                q_cmd, qd_cmd = controller.command(t)
            else:
                q_cmd, qd_cmd = retreat["robot"](t)
            robot.command_arm(q_cmd, qd_cmd)
            log.robot_speed.append((t, float(np.max(np.abs(qd_cmd)))))
            # --- the exchange
            if exchange_t is None:
                exchange_t = exchange.robot_acts(t, step, controller)
                log.hand_closed_s, log.close_s = exchange.hand_closed_s, exchange.close_s
                if exchange_t is not None:
                    log.exchange_s = exchange_t
            elif retreat is None and t >= exchange_t + 0.25:
                retreat = self._retreat(t, cfg.retract_s)
            # --- physics and the log
            world.step()
            step += 1
            if step % SAMPLE_EVERY == 0:  # contacts at 60 Hz, distance (the costly query) at 30 Hz
                log.sample(world, robot, human, self.body, t + dt, distance=step % (2 * SAMPLE_EVERY) == 0)
            if retreat is not None and t >= retreat["t0"] + cfg.retract_s + cfg.hold_s:
                break
            if exchange_t is None and t > t_limit:
                break
        log.end_s = t
        return judge(log, kind, world, robot, human, self.body)

    def tug(self, since_s: float) -> None:
        """Holding the robot's object, the person pulls it gently towards themselves (:data:`TUG_M` over 0.25 s)."""
        if since_s <= 0.25:
            self.human.set_hand(self.human.hand_position() + np.array([TUG_M * 2 * self.world.dt / 0.25, 0.0, 0.0]))

    def reach_in(self, t: float) -> None:
        """After arriving without touching the object, the person moves the hand towards it (≤ 0.2 m/s)."""
        motion = self._motion
        hand = self.human.hand_position()
        obj = self.object_position()
        d = obj - hand
        d[2] = 0.0
        dist = float(np.linalg.norm(d))
        if dist < 1e-6 or np.linalg.norm(hand - motion.target) > 0.12:
            return
        step = min(0.2 * 2 * self.world.dt, dist)
        try:
            self.human.set_hand(hand + step * d / dist)
        except Exception:  # noqa: BLE001 - an unreachable nudge: keep the hand where it is
            pass

    def _retreat(self, t0: float, seconds: float) -> dict:
        """Retreat trajectories: the robot up and back 10 cm, the hand 12 cm back towards the human."""
        robot, human = self.robot, self.human
        grip, _ = robot.grasp_pose()
        q0 = robot.joint_positions()
        goal = grip + np.array([-0.10, 0.0, 0.10])
        try:
            q1 = robot.ik(goal, self.orientation, seed=q0, tol_m=5e-3)
        except Exception:  # noqa: BLE001 - fall back to the start pose
            q1 = self.q_start
        h0 = human.hand_position()
        h1 = h0 + np.array([0.12, 0.0, 0.03])

        def robot_ref(t: float) -> tuple[np.ndarray, np.ndarray]:
            s = float(min_jerk((t - t0) / seconds))
            tau = np.clip((t - t0) / seconds, 0.0, 1.0)
            sd = 30 * tau**2 * (1 - tau) ** 2 / seconds
            return q0 + s * (q1 - q0), sd * (q1 - q0)

        def hand_ref(t: float) -> np.ndarray:
            return h0 + float(min_jerk((t - t0) / seconds)) * (h1 - h0)

        return {"t0": t0, "robot": robot_ref, "hand": hand_ref}
