"""Reproduction: perceived object → conditioned ProMP → joint trajectory → executed reach.

For a new placement the motion model learned from the demonstrations (a ProMP over
``[context c dims, joints 7]``, or a mixture of them) is conditioned on the task's perceived
context (paper §II-A: "the robot end-effector trajectory is inferred by computing the
posterior probability distribution of the weights w conditioned on the observed object
configuration"); its mean joint trajectory, clipped to the joint limits (violations are
reported), is the *pure ProMP* reach (reach mode ``"promp"``, the default). Only with
``correction`` a short correction is blended into the end of the trajectory (reach mode
``"promp+ik"``): IK for the perceived grasp pose, seeded with the ProMP's final joints, and
the joint difference faded in with a minimum-jerk weight over the last part of the phase.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinesym.errors import InvalidParameterError
from kinesym.sim.min_jerk import min_jerk
from kinesym.sim.robot import Robot
from kinesym.sim.world import World

#: Conditioning noise variance of each perceived object coordinate (m²): (1 mm)²; leave-one-out on
#: 18 demos it beat 1e-5 and 1e-4 (median end error 4.4 vs 5.2 and 8.2 mm).
OBJECT_NOISE_VAR = 1e-6


@dataclass(frozen=True, eq=False)
class ReachPlan:
    """A joint trajectory for one reach.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Time stamps (s).
    q_promp : ndarray, shape (n, J)
        Conditioned ProMP mean, clipped to the joint limits (rad).
    q : ndarray, shape (n, J)
        The trajectory to execute: ``q_promp`` or the corrected one (rad).
    target : ndarray, shape (3,)
        Grasp-point target from perception (world, m).
    limit_violation_rad : float
        Largest amount by which the ProMP mean left the joint limits before clipping.
    promp_end_error_m : float
        Kinematic distance of the ProMP's final pose from the target (m).
    corrected : bool
    """

    t: np.ndarray
    q_promp: np.ndarray
    q: np.ndarray
    target: np.ndarray
    limit_violation_rad: float
    promp_end_error_m: float
    corrected: bool


def conditioned_joints(model: Any, context: np.ndarray, *, noise: float = OBJECT_NOISE_VAR,
                       n_steps: int = 200) -> np.ndarray:
    """Mean joint trajectory of ``model`` given a perceived context, shape (n_steps, J).

    ``model`` is a ProMP (or a ProMP mixture) over ``[context c dims, joints J]``; it is
    conditioned with static-context conditioning (:meth:`ProMP.condition_context`) on its
    first ``c = len(context)`` dims. A mixture's posterior is executed as its most probable
    component (a responsibility-weighted average of two distinct reaches is neither).
    """
    values = np.asarray(context, float).ravel()
    dims = list(range(values.size))
    post = model.condition_context(values, dims=dims, noise=noise)
    if hasattr(post, "most_probable"):
        post = post.most_probable()
    return post.mean_trajectory(np.linspace(0.0, 1.0, n_steps))[:, values.size:]


def plan_reach(robot: Robot, model: Any, context: np.ndarray, target: np.ndarray,
               orientation: tuple[float, float, float, float], *,
               correction: bool = False, blend_from: float = 0.5, rate_hz: float = 60.0,
               noise: float = OBJECT_NOISE_VAR) -> ReachPlan:
    """Condition, clip, optionally correct: the joint trajectory of one reproduction.

    Parameters
    ----------
    robot : Robot
    model : ProMP or ProMP mixture
        Fitted on ``[context, joints]`` demonstrations.
    context : array, shape (c,)
        The task's perceived context (:meth:`kinesym.pipeline.tasks.Task.context`).
    target : array, shape (3,)
        Grasp-point target from perception (world); only measured against, unless ``correction``.
    orientation : quaternion
        Gripper orientation at the target (used by the correction only).
    correction : bool
        Blend in the IK correction (reach mode ``"promp+ik"``); without it IK is not called.
    blend_from : float
        Phase in (0, 1) where the correction starts fading in.
    rate_hz : float
        Samples per second of the returned trajectory.
    noise : float
        Conditioning noise variance (m²).

    Raises
    ------
    UnreachableTarget
        With ``correction``, if IK finds no configuration for the target (out of reach).
    """
    if not 0.0 < blend_from < 1.0:
        raise InvalidParameterError(f"blend_from must be in (0, 1), got {blend_from}")
    duration = float(model.duration_mean_)
    n = max(int(round(duration * rate_hz)), 10)
    q_raw = conditioned_joints(model, context, noise=noise, n_steps=n)
    violation = float(np.max(np.maximum(robot.lower - q_raw, 0.0) + np.maximum(q_raw - robot.upper, 0.0)))
    q_promp = np.clip(q_raw, robot.lower, robot.upper)
    end_error = float(np.linalg.norm(robot.fk(q_promp[-1])[0] - target))
    q = q_promp
    if correction:
        q_ik = robot.ik(np.asarray(target, float), orientation, seed=q_promp[-1])  # raises if unreachable
        s = np.linspace(0.0, 1.0, n)
        weight = min_jerk((s - blend_from) / (1.0 - blend_from))[:, None]
        q = np.clip(q_promp + weight * (q_ik - q_promp[-1]), robot.lower, robot.upper)
    return ReachPlan(t=np.linspace(0.0, duration, n), q_promp=q_promp, q=q, target=np.asarray(target, float),
                     limit_violation_rad=violation, promp_end_error_m=end_error, corrected=correction)


def execute_reach(world: World, q: np.ndarray, t: np.ndarray, *, settle_s: float = 0.25,
                  on_record: Callable[[float], None] | None = None) -> np.ndarray:
    """Track ``q`` (n, n_joints) at times ``t`` (n,) from the ready pose; returns the final grasp point (3,)."""
    robot = world.robot
    start = world.ready_q
    q, t = np.asarray(q, dtype=float), np.asarray(t, dtype=float)
    if q.ndim != 2 or q.shape[1] != robot.n_joints or q.shape[0] < 2:
        raise InvalidParameterError(f"execute_reach: q must have shape (n >= 2, {robot.n_joints}), got {q.shape}")
    if np.max(np.abs(q[0] - start)) > 0.05:
        # The ProMP's start is the demonstrations' mean start; ease into it from the ready pose.
        ease = np.linspace(0.0, 1.0, 10)[:, None]
        robot.track(np.linspace(0.0, 0.3, 10), start + min_jerk(ease) * (q[0] - start), world.step, world.dt)
    robot.track(t, q, world.step, world.dt, settle_s=settle_s, on_record=on_record)
    return robot.grasp_pose()[0]
