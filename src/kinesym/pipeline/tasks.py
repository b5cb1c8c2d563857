"""Task kinds of ``kinesym demo``: what is placed, perceived, reached for and how a reach is judged.

A task is an object (:class:`Task`) with one method per step of a trial, so the experiment
(:mod:`kinesym.pipeline.experiment`) runs any task the same way:

``jobs`` (demonstrated / novel placements) → ``stage`` (build the scene) → ``perceive`` (a chest
camera frame → :class:`Percept`) → ``context`` (the numbers the ProMP is conditioned on) →
``target`` (where the hand must end, for the judge and the optional IK correction) → execute →
``judge`` (:class:`ModeResult`). ``demonstrate`` lets the scripted teacher record one
demonstration of the task.

Tasks here: :class:`ObjectGraspTask` (reach to grasp a cylinder or box on the table, judged by
physics), :class:`HandReachTask` (reach to a hand marker, judged by distance) and
:class:`HumanPartnerTask` (the same for the simulated person's gloved hand; ``--target human``).
Trial outcomes are :class:`~kinesym.pipeline.results.TrialResult` dataclasses with a
``to_dict`` for ``report.json`` (:mod:`kinesym.pipeline.results`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from kinesym.errors import InvalidParameterError, KinesymError, ObjectNotFound, UnreachableTarget
from kinesym.perception.camera import camera_to_world
from kinesym.pipeline.context import AUTO_CONTEXTS, CONTEXTS, hand_context
from kinesym.pipeline.job import DemoConfig, demo_placements, hand_positions, trial_placements
from kinesym.pipeline.perceive import perceive_hand, perceive_object
from kinesym.pipeline.recognition import perceive_recognized, perception_errors
from kinesym.pipeline.results import MODE_KEYS, ModeResult, Percept, Scene, TrialResult
from kinesym.registry import Registry
from kinesym.sim.grasp_exec import grasp_lift_hold, grasp_pose_from_points, grasp_target
from kinesym.sim.robot_spec import get_robot_spec
from kinesym.sim.teacher import Teacher, check_reachable
from kinesym.sim.world import Placement, World
from kinesym.types import Demonstration, RGBDFrame

__all__ = ["MODE_KEYS", "TASKS", "HandReachTask", "HumanPartnerTask", "ModeResult", "ObjectGraspTask", "Percept",
           "Scene", "Task", "TrialResult", "make_task"]


class Task(ABC):
    """One kind of reach: placements, scene, perception, context, target and judge.

    Parameters
    ----------
    cfg : DemoConfig
    T_world_camera : array, shape (4, 4)
        The chest camera's pose; perception is mapped to the world with it.
    shoulder_xy : array, shape (2,), optional
        World (x, y) of the arm's first, vertical shoulder axis (origin of polar contexts); default
        the robot spec's ``shoulder_xy``.
    """

    #: ``DemoConfig.target`` value of the task.
    name: str = ""

    def __init__(self, cfg: DemoConfig, T_world_camera: np.ndarray, *,
                 shoulder_xy: np.ndarray | tuple[float, float] | None = None) -> None:
        self.cfg = cfg
        self.robot = get_robot_spec(cfg.robot)
        self.T_world_camera = np.asarray(T_world_camera, float)
        self.eye = self.T_world_camera[:3, 3]
        self.shoulder_xy = np.asarray(self.robot.shoulder_xy if shoulder_xy is None else shoulder_xy, float)

    # --- what is learned -----------------------------------------------------------------
    @property
    @abstractmethod
    def context_names(self) -> tuple[str, ...]:
        """Names of the context dims, in the order of :meth:`context`."""

    @abstractmethod
    def context(self, state9: np.ndarray) -> np.ndarray:
        """ProMP context of a perceived state, shape (len(context_names),)."""

    def demo_context(self, demo: Demonstration) -> np.ndarray:
        """The context of a demonstration (from its perceived object state)."""
        return self.context(_state9(demo))

    def percept_context(self, percept: Percept) -> np.ndarray:
        """The context of a trial's percept (default: of its perceived state)."""
        return self.context(percept.state9)

    def demo_target(self, demo: Demonstration) -> np.ndarray:
        """Where the demonstration's reach had to end (world, m), as :meth:`perceive` would say."""
        return np.asarray(demo.meta["target"], float)

    #: Context names to choose from by leave-one-out (one = nothing to choose).
    context_candidates: tuple[str, ...] = ()

    def use_context(self, name: str) -> None:
        """Switch to the context ``name`` of :attr:`context_candidates`."""
        raise NotImplementedError(f"{type(self).__name__} has one context")

    # --- a trial -------------------------------------------------------------------------
    @abstractmethod
    def demo_jobs(self) -> list[Any]:
        """What to demonstrate (one job per demonstration)."""

    @abstractmethod
    def trial_jobs(self) -> list[tuple[Any, str]]:
        """Novel jobs with their region label."""

    @abstractmethod
    def stage(self, world: World, job: Any) -> Scene:
        """Empty the table, ready the arm and build the job's scene."""

    @abstractmethod
    def perceive(self, frame: RGBDFrame) -> Percept:
        """Perceive what is reached for (raises a KinesymError if it cannot)."""

    def target(self, percept: Percept) -> tuple[np.ndarray, tuple[float, float, float, float]]:
        """Grasp-point position (3,) and gripper quaternion the reach must end at."""
        return percept.target, self.robot.top_down_quaternion(percept.yaw)

    @abstractmethod
    def judge(self, world: World, scene: Scene, hand: np.ndarray, percept: Percept) -> ModeResult:
        """Judge the reach that ended with the grasp point at ``hand`` (world, m)."""

    @abstractmethod
    def demonstrate(self, teacher: Teacher, job: Any, index: int) -> Demonstration:
        """Let the teacher record one demonstration of ``job``."""

    def perception_report(self, world: World, scene: Scene, percept: Percept) -> dict[str, Any] | None:
        """How far this trial's perception is from the true scene, for the report (default: not measured)."""
        return None

    def explain_failure(self, world: World, job: Any, exc: KinesymError) -> KinesymError:
        """The error to report for a trial that failed before executing (default: ``exc``)."""
        return exc

    def trial(self, job: Any, region: str, scene: Scene) -> TrialResult:
        """An empty result for ``job`` staged as ``scene``."""
        return TrialResult(position=list(scene.position), orientation=scene.orientation, yaw=scene.yaw,
                           region=region, reach_mode=self.cfg.reach_mode)


class ObjectGraspTask(Task):
    """Reach to grasp ``cfg.spec`` standing or lying on the table; physics judges the grasp.

    Parameters
    ----------
    cfg : DemoConfig
    T_world_camera : array, shape (4, 4)
    context : str, optional
        ``"auto"`` (the best of :data:`~kinesym.pipeline.context.AUTO_CONTEXTS` by leave-one-out,
        chosen by the experiment), ``"state9"`` (the paper's 9 camera-frame dims) or a key of
        :data:`~kinesym.pipeline.context.CONTEXTS`; default ``cfg.context``.
    shoulder_xy : array, shape (2,), optional
    """

    name = "object"

    def __init__(self, cfg: DemoConfig, T_world_camera: np.ndarray, *, context: str | None = None,
                 shoulder_xy: np.ndarray | tuple[float, float] | None = None) -> None:
        super().__init__(cfg, T_world_camera, shoulder_xy=shoulder_xy)
        context = context or cfg.context
        if context not in (*CONTEXTS, "state9", "auto"):
            raise InvalidParameterError(f"context must be 'auto', 'state9' or one of {sorted(CONTEXTS)}, got {context!r}")
        self.context_candidates = AUTO_CONTEXTS if context == "auto" else (context,)
        self.use_context(self.context_candidates[-1])

    def use_context(self, name: str) -> None:
        if name not in self.context_candidates:
            raise InvalidParameterError(f"context {name!r} is not one of {self.context_candidates}")
        self.context_name = name

    @property
    def context_names(self) -> tuple[str, ...]:
        if self.context_name == "state9":
            return tuple(f"obj_{p}_{a}" for p in ("c", "g1", "g2") for a in "xyz")
        return CONTEXTS[self.context_name].names

    def grasp(self, state9: np.ndarray, frame: RGBDFrame | None = None) -> tuple[np.ndarray, float]:
        """World grasp target (3,) and yaw of a perceived state, as the teacher computes them (given the
        ``frame``, the object's perceived top keeps the palm clear: :func:`~kinesym.sim.grasp_exec.grasp_target`)."""
        T = self.T_world_camera
        points = camera_to_world(T, np.asarray(state9, float)[3:].reshape(2, 3))
        if frame is not None:
            return grasp_target(frame, points, camera_to_world(T, state9[:3]), robot=self.robot)
        return grasp_pose_from_points(points, centroid=camera_to_world(T, state9[:3]), eye=self.eye, robot=self.robot)

    def _grasp_context(self, state9: np.ndarray, target: np.ndarray, yaw: float) -> np.ndarray:
        if self.context_name == "state9":
            return np.asarray(state9, float).copy()
        return CONTEXTS[self.context_name](np.asarray(target, float), float(yaw), self.shoulder_xy)

    def demo_context(self, demo: Demonstration) -> np.ndarray:
        """The context of the grasp the teacher reached for (``meta["target"]``, ``meta["yaw"]``)."""
        if "target" not in demo.meta or "yaw" not in demo.meta:
            return self.context(_state9(demo))
        return self._grasp_context(_state9(demo), demo.meta["target"], demo.meta["yaw"])

    def percept_context(self, percept: Percept) -> np.ndarray:
        """The context of the perceived grasp (``percept.target``, ``percept.yaw``)."""
        return self._grasp_context(percept.state9, percept.target, percept.yaw)

    def context(self, state9: np.ndarray) -> np.ndarray:
        """The ``context_name`` features: ``state9`` itself, or features of the grasp it implies."""
        if self.context_name == "state9":
            return np.asarray(state9, float).copy()
        target, yaw = self.grasp(state9)
        return CONTEXTS[self.context_name](target, yaw, self.shoulder_xy)

    def demo_jobs(self) -> list[Placement]:
        return demo_placements(self.cfg)

    def trial_jobs(self) -> list[tuple[Placement, str]]:
        return trial_placements(self.cfg)

    def stage(self, world: World, job: Placement) -> Scene:
        world.clear()
        world.reset_robot()
        body = world.add_object(self.cfg.spec, job)
        world.settle(0.2)
        return Scene(tuple(world.object_pose(body)[0].tolist()), job.orientation, job.yaw, body)

    def perceive(self, frame: RGBDFrame) -> Percept:
        if self.cfg.recognize:
            state9, obs = perceive_recognized(frame, self.cfg.spec, robot=self.robot, seed=self.cfg.seed)
        else:
            state9, obs = perceive_object(frame, self.cfg.spec.color, robot=self.robot)
        target, yaw = self.grasp(state9, frame)
        midpoint = camera_to_world(frame.T_world_camera, obs.grasp_points).mean(axis=0)
        return Percept(state9, obs, target, yaw, midpoint, frame)

    def judge(self, world: World, scene: Scene, hand: np.ndarray, percept: Percept) -> ModeResult:
        result = grasp_lift_hold(world, scene.body)
        return ModeResult(result.success, result.reason, float(np.linalg.norm(hand - percept.target)),
                          midpoint_error_m=float(np.linalg.norm(hand - percept.midpoint)), lift_m=result.lift_m)

    def demonstrate(self, teacher: Teacher, job: Placement, index: int) -> Demonstration:
        return teacher.demonstrate_grasp(self.cfg.spec, job, index=index)

    def perception_report(self, world: World, scene: Scene, percept: Percept) -> dict[str, Any] | None:
        """Boxes: orientation errors of the colour-mask grasp and (with ``recognize``) of the
        recognised pose (:func:`~kinesym.pipeline.recognition.perception_errors`)."""
        position, rotation = world.object_pose(scene.body)
        return perception_errors(percept.observation, percept.state9, self.cfg.spec, position, rotation,
                                 robot=self.cfg.robot)

    def explain_failure(self, world: World, job: Placement, exc: KinesymError) -> KinesymError:
        if isinstance(exc, ObjectNotFound):  # out of view: say so if it is out of reach, too
            try:
                check_reachable(world.robot, self.cfg.spec, job)
            except UnreachableTarget as far:
                return far
        return exc


class HandReachTask(Task):
    """Reach to a person's hand (a coloured marker above the table); success within ``hand_tolerance_m``.

    The context is the perceived hand centroid in the world frame (a hand has no grasp points).
    """

    name = "human"
    context_names = ("hand_x", "hand_y", "hand_z")

    def context(self, state9: np.ndarray) -> np.ndarray:
        return hand_context(camera_to_world(self.T_world_camera, np.asarray(state9, float)[:3]))

    def demo_jobs(self) -> list[np.ndarray]:
        return [p for p, _ in hand_positions(self.cfg, self.cfg.n_demos, novel=False)]

    def trial_jobs(self) -> list[tuple[np.ndarray, str]]:
        return hand_positions(self.cfg, self.cfg.n_trials, novel=True)

    def stage(self, world: World, job: np.ndarray) -> Scene:
        world.clear()
        world.reset_robot()
        world.add_marker(np.asarray(job, float), color=self.cfg.hand_color)
        return Scene(tuple(np.asarray(job, float).tolist()), "hand", 0.0, None)

    def perceive(self, frame: RGBDFrame) -> Percept:
        state9, obs = perceive_hand(frame, self.cfg.hand_color)
        return Percept(state9, obs, camera_to_world(frame.T_world_camera, obs.centroid), self.robot.ready_yaw, None, frame)

    def judge(self, world: World, scene: Scene, hand: np.ndarray, percept: Percept) -> ModeResult:
        err = float(np.linalg.norm(hand - percept.target))
        ok = err <= self.cfg.hand_tolerance_m
        return ModeResult(ok, "" if ok else f"hand {100 * err:.1f} cm from target", err,
                          true_hand_error_m=float(np.linalg.norm(hand - np.asarray(scene.position))))

    def demonstrate(self, teacher: Teacher, job: np.ndarray, index: int) -> Demonstration:
        return teacher.demonstrate_handover(job, color=self.cfg.hand_color, index=index)


class HumanPartnerTask(HandReachTask):
    """Reach to the simulated person's gloved hand (:class:`~kinesym.sim.human.Human`, across the table).

    The partner is example-robot-data's human model; its arm puts the palm at the job's position
    by IK (or as far towards it as the arm reaches — the scene records where the hand really is),
    and the chest camera finds the :data:`~kinesym.sim.human.GLOVE_COLOR` glove.
    """

    name = "human"

    def __init__(self, cfg: DemoConfig, T_world_camera: np.ndarray, **kwargs: Any) -> None:
        super().__init__(cfg, T_world_camera, **kwargs)
        self._human: Any = None

    def stage(self, world: World, job: np.ndarray) -> Scene:
        from kinesym.sim.human import Human

        world.clear()
        world.reset_robot()
        if self._human is None or self._human.world is not world:
            self._human = Human(world)
        self._human.reset_pose()
        hand = self._human.reach_toward(np.asarray(job, float))
        return Scene(tuple(hand.tolist()), "hand", 0.0, None)

    def perceive(self, frame: RGBDFrame) -> Percept:
        from kinesym.sim.human import GLOVE_COLOR

        state9, obs = perceive_hand(frame, GLOVE_COLOR)
        return Percept(state9, obs, camera_to_world(frame.T_world_camera, obs.centroid), self.robot.ready_yaw, None, frame)

    def demonstrate(self, teacher: Teacher, job: np.ndarray, index: int) -> Demonstration:
        from kinesym.sim.human import GLOVE_COLOR

        scene = self.stage(teacher.world, job)
        return teacher.demonstrate_handover(np.asarray(scene.position), color=GLOVE_COLOR, index=index, marker=False)


def _state9(demo: Demonstration) -> np.ndarray:
    return demo.object_state if demo.object_state.ndim == 1 else demo.object_state[0]


#: ``DemoConfig.target`` → task class.
TASKS: Registry[type[Task]] = Registry("demo target", {t.name: t for t in (ObjectGraspTask, HumanPartnerTask)})


def make_task(cfg: DemoConfig, T_world_camera: np.ndarray, **kwargs: Any) -> Task:
    """The task of ``cfg.target`` (keyword arguments go to its constructor).

    Raises
    ------
    InvalidParameterError
        ``cfg.target`` names no task of :data:`TASKS`.
    """
    return TASKS[cfg.target](cfg, T_world_camera, **kwargs)
