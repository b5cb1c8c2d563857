"""A skill: a name, a ProMP over ``[context, joints, gripper]``, its perceived context, executor, judge.

Execution (no IK): render the chest camera, build the context (:mod:`kinesym.skills.kinds`),
condition the motion model on it (static context, Paraschos et al. 2013 eq. 5–6 as
:meth:`kinesym.promp.ProMP.condition_context`), take the posterior mean of the arm's joints
(clipped to the joint limits) and of the gripper channel over the mean demonstrated
duration, track it in physics (:func:`kinesym.skills.motion.track`), and let the skill's
physics judge decide.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from kinesym.blas import small_blas
from kinesym.errors import InvalidParameterError, KinesymError, ObjectNotFound
from kinesym.skills.kinds import KINDS, NotStarted, SkillKind, Target
from kinesym.skills.motion import track
from kinesym.types import RGBDFrame

#: Conditioning noise variance of each context value (m²): (1 mm)², as for the demo's reach.
CONTEXT_NOISE_VAR = 1e-6
#: Samples per second of the executed reference trajectory.
RATE_HZ = 60.0


@dataclass(frozen=True)
class SkillOutcome:
    """How one execution ended, judged from physics.

    Attributes
    ----------
    success : bool
    reason : str
        ``""`` on success, else why (``"not lifted"``, ``"slipped"``, ``"dropped"``,
        ``"target out of reach"``, ``"nothing held"``, ``"hand did not close"``, ...).
    duration_s : float
        Simulated time the skill took (0 if it did not start).
    wall_s, cpu_s : float
        Wall-clock and CPU time of the execution (s; on a busy machine the wall time grows, the CPU
        time does not); ``cpu_s`` is None when the skill did not start.
    color, region : str or None
        The object acted on and a place's region (as perceived, or as asked when it did not start).
    context : tuple of float or None
        The perceived context the motion was conditioned on (None when it did not start).
    """

    success: bool
    reason: str
    duration_s: float
    wall_s: float = 0.0
    cpu_s: float | None = None
    color: str | None = None
    region: str | None = None
    context: tuple[float, ...] | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class Skill:
    """One learned skill.

    Parameters
    ----------
    name : str
        ``"pick"``, ``"place"``, ``"give"`` or ``"take"``.
    model : ProMP
        Fitted over ``[context (c), joints (J), gripper (1)]``: J is the arm's joint count of the
        robot it was taught on.

    Attributes
    ----------
    context_dims : tuple of int
        Indices of the model's dims the skill conditions on (``range(c)``).
    context_names : tuple of str
    n_joints : int
        J, the model's joint dims (``c .. c + J - 1``); executing needs a robot with that many.
    """

    def __init__(self, name: str, model: Any) -> None:
        if name not in KINDS:
            raise InvalidParameterError(f"unknown skill {name!r} (skills: {sorted(KINDS)})")
        self.name = name
        self.kind: SkillKind = KINDS[name]
        self.model = model
        self.context_names = self.kind.context_names
        self.context_dims = tuple(range(len(self.context_names)))
        n_dims = getattr(model, "n_dims_", None)
        c = len(self.context_dims)
        if not isinstance(n_dims, int | np.integer) or n_dims < c + 2:
            raise InvalidParameterError(f"skill {name!r}: the model has {n_dims} dims, expected at least "
                                        f"{c + 2} ({c} context, >= 1 joint, gripper)")
        names = tuple(getattr(model, "dim_names_", ()) or ())
        if names and (names[:c] != tuple(self.context_names) or names[-1] != "gripper"):
            raise InvalidParameterError(f"skill {name!r}: the model's dims {list(names)} are not "
                                        f"[{', '.join(self.context_names)}, joints..., gripper]")
        self.n_joints = int(n_dims) - c - 1

    def __repr__(self) -> str:
        return f"Skill({self.name!r}, context={list(self.context_names)})"

    def perceive(self, scene, **args: Any) -> Target:
        """The skill's target from a fresh chest-camera frame (raises :class:`NotStarted`)."""
        args = self.kind.check_args(args)
        return self.kind.target(scene, scene.render(), args)

    def context(self, world_or_obs, **args: Any) -> np.ndarray:
        """The context vector (c,): from a :class:`CollabScene` (renders) or a :class:`Target`."""
        if isinstance(world_or_obs, Target):
            return world_or_obs.context
        if isinstance(world_or_obs, RGBDFrame):
            raise InvalidParameterError("Skill.context needs the scene (the robot's hand pose is part of it)")
        return self.perceive(world_or_obs, **args).context

    @small_blas
    def plan(self, target: Target) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Posterior-mean trajectory for ``target``: times (n,), joints (n, n_joints), gripper (n,)."""
        c = len(self.context_dims)
        post = self.model.condition_context(target.context, dims=list(self.context_dims), noise=CONTEXT_NOISE_VAR)
        if hasattr(post, "most_probable"):
            post = post.most_probable()
        duration = float(self.model.duration_mean_)
        n = max(int(round(duration * RATE_HZ)), 10)
        y = post.mean_trajectory(np.linspace(0.0, 1.0, n))
        j = self.n_joints
        return np.linspace(0.0, duration, n), y[:, c:c + j], y[:, c + j]

    def execute(self, scene, *, monitor: Any = None, **args: Any) -> SkillOutcome:
        """Perceive, condition, track and judge in ``scene``'s physics.

        ``monitor`` is an optional speed-and-separation monitor (:class:`kinesym.skills.safety.SeparationMonitor`)
        that scales the motion's clock.

        Raises
        ------
        InvalidParameterError
            Unknown colour, region or argument (bad input, not a physical failure), or a robot
            with another joint count than the skill's.
        """
        robot = scene.world.robot
        if robot.n_joints != self.n_joints:
            raise InvalidParameterError(f"skill {self.name!r} moves {self.n_joints} joints; the scene's robot "
                                        f"{robot.spec.name!r} has {robot.n_joints}")
        wall, cpu = time.perf_counter(), time.process_time()
        t0 = scene.world.time_s
        args = self.kind.check_args(args)

        def not_started(reason: str) -> SkillOutcome:
            return SkillOutcome(False, reason, 0.0, wall_s=time.perf_counter() - wall, color=args.get("color"),
                                region=args.get("region"))

        try:
            target = self.kind.target(scene, scene.render(), args)
        except NotStarted as exc:
            return not_started(str(exc))
        except ObjectNotFound as exc:
            return not_started(f"not visible: {exc}")
        except KinesymError as exc:
            if isinstance(exc, InvalidParameterError):
                raise
            return not_started(f"not perceived: {exc}")
        t, q, grip = self.plan(target)
        q = np.clip(q, robot.lower, robot.upper)
        with scene.judging():
            target = self.kind.judge_start(scene, target)
        tracked = track(scene, t, q, grip, gate=self.kind.gate(scene, target), monitor=monitor,
                        max_wait_s=self.kind.max_wait_s)
        with scene.judging():
            reason = self.kind.judge(scene, target, tracked.aborted)
        self.kind.finish(scene, target, reason)
        return SkillOutcome(not reason, reason, float(scene.world.time_s - t0), wall_s=time.perf_counter() - wall,
                            cpu_s=time.process_time() - cpu, color=target.color, region=target.region,
                            context=tuple(float(v) for v in target.context))
