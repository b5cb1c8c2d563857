"""Online handover control: watch the glove, estimate the phase, condition, blend (Maeda et al. 2017).

Every chest-camera frame (:class:`InteractionController`):

1. :func:`locate_glove` — colour segmentation of :data:`~kinesym.sim.human.GLOVE_COLOR` →
   the glove's 3-D centroid (world frame); a frame without it is a missed observation (NaN);
2. once the glove has started to move (:class:`~kinesym.sim.handover_teacher.OnsetDetector`,
   the rule the demonstrations were cut with), :func:`kinesym.promp.estimate_phase` finds the
   speed factor whose time scaling best explains the observations so far;
3. the Interaction ProMP over ``[glove xyz, q1..qJ]`` is conditioned on the observed glove at
   those phases (:func:`kinesym.promp.online.condition_on_estimate`); its robot dims, timed with
   the estimated duration, are the arm's new trajectory. The last part of that trajectory is
   pulled onto the IK solution of the goal the posterior predicts (the predicted final glove
   plus the demonstrations' mean glove→grasp-point offset), faded in by a minimum-jerk weight
   over the second half of the phase;
4. :func:`kinesym.promp.online.blend_trajectory` switches the running command to it without a
   jump in position or velocity.

Baselines on the same trials: ``phase_estimation=False`` conditions at the phases of the
nominal speed (``no_phase_estimation``), and :class:`WaitThenReach` waits until the hand has
stopped, then reaches the perceived hand by IK in the demonstrations' mean duration.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from kinesym.errors import ObjectNotFound, UnreachableTarget
from kinesym.perception import locate
from kinesym.perception.camera import camera_to_world
from kinesym.promp import ProMP
from kinesym.promp.online import blend_trajectory, condition_on_estimate
from kinesym.promp.phase_estimation import PhaseEstimate, estimate_phase
from kinesym.sim.exchange import HandoverKind
from kinesym.sim.handover_teacher import OnsetDetector
from kinesym.sim.human import GLOVE_COLOR
from kinesym.sim.min_jerk import min_jerk
from kinesym.types import RGBDFrame

#: The ProMP's human dims (glove xyz); the robot's J joint dims follow them (:func:`robot_dims`).
HUMAN_DIMS = (0, 1, 2)


def robot_dims(n_joints: int) -> list[int]:
    """The Interaction ProMP's robot dims: the ``n_joints`` arm joints after the glove's xyz."""
    return list(range(len(HUMAN_DIMS), len(HUMAN_DIMS) + int(n_joints)))
#: Perception noise variance of the glove centroid (m²): (1 cm)².
GLOVE_NOISE_VAR = 1e-4
#: Speed factors searched, relative to the demonstrations' mean duration.
SPEED_SEARCH = (0.45, 2.0)
#: Blend time of a new trajectory into the running one (s).
BLEND_S = 0.15
#: The hand counts as stopped when its last :data:`STOP_FRAMES` glove positions lie within this (m).
STOP_SPREAD_M = 0.006
STOP_FRAMES = 3


def locate_glove(frame: RGBDFrame) -> np.ndarray:
    """World position (3,) of the glove's centroid in ``frame`` (m).

    Raises
    ------
    ObjectNotFound
        No glove-coloured blob (or no depth on it) in the frame.
    """
    return camera_to_world(frame.T_world_camera, locate(frame, GLOVE_COLOR, plan=False).centroid)


def nominal_estimate(promp: ProMP, times_s: np.ndarray, values: np.ndarray) -> PhaseEstimate:
    """The phases a robot assuming the nominal speed uses: ``z = t / duration_mean_`` (speed 1)."""
    dur = float(promp.duration_mean_)
    phases = np.clip(np.asarray(times_s, float) / dur, 0.0, 1.0)
    used = ~np.any(np.isnan(values), axis=1)
    return PhaseEstimate(speed=1.0, duration_s=dur, phase_now=float(phases[-1]), phases=phases,
                         log_likelihood=float("nan"), used=used, candidate_speeds=np.array([1.0]),
                         candidate_log_likelihoods=np.array([np.nan]))


class _Tracker:
    """A piecewise-linear joint reference with finite-difference velocity; holds its ends."""

    def __init__(self, q0: np.ndarray) -> None:
        self.t = np.array([0.0, 1.0])
        self.q = np.array([q0, q0])

    def set(self, t: np.ndarray, q: np.ndarray) -> None:
        self.t, self.q = np.asarray(t, float), np.asarray(q, float)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        ts, qs = self.t, self.q
        if t <= ts[0]:
            return qs[0].copy(), np.zeros(qs.shape[1])
        if t >= ts[-1]:
            return qs[-1].copy(), np.zeros(qs.shape[1])
        k = int(np.searchsorted(ts, t))
        w = (t - ts[k - 1]) / (ts[k] - ts[k - 1])
        return qs[k - 1] + w * (qs[k] - qs[k - 1]), (qs[k] - qs[k - 1]) / (ts[k] - ts[k - 1])


@dataclass
class FrameRecord:
    """One frame of the online loop (for the report and the figures)."""

    t: float
    observed: bool
    phase: float | None = None
    speed: float | None = None
    update_ms: float | None = None


@dataclass
class InteractionController:
    """The Interaction ProMP with phase estimation as a handover controller (module docstring).

    Parameters
    ----------
    promp : ProMP
        Fitted on rows ``[glove xyz, q1..qJ]`` with times from the detected onset.
    goal_offset : array, shape (3,)
        Mean over the demonstrations of (final grasp point − final perceived glove), m.
    phase_estimation : bool
        False: condition at the nominal speed's phases (the ``no_phase_estimation`` baseline).
    correction : bool
        Fade the IK solution of the predicted goal into the end of the trajectory.
    """

    promp: ProMP
    goal_offset: np.ndarray
    phase_estimation: bool = True
    correction: bool = True
    records: list[FrameRecord] = field(default_factory=list)

    def start(self, scene, kind: HandoverKind, q0: np.ndarray) -> None:  # noqa: ANN001 - HandoverScene
        self.scene, self.kind = scene, kind
        self.q0 = np.asarray(q0, float)
        self.ref = _Tracker(self.q0)
        self.detector = OnsetDetector()
        self.times: list[float] = []
        self.values: list[np.ndarray] = []
        self.records = []
        self.stopped_at: float | None = None
        self.goal_cache: tuple[np.ndarray, np.ndarray] | None = None
        self.estimate: PhaseEstimate | None = None

    # --- the per-frame update ----------------------------------------------------------

    def on_frame(self, t: float, glove: np.ndarray | None) -> None:
        tic = time.perf_counter()
        rec = FrameRecord(t=t, observed=glove is not None)
        self.records.append(rec)
        if not self.detector.update(t, glove):
            return
        onset = self.detector.onset_s
        self.times.append(t - onset)
        self.values.append(np.full(3, np.nan) if glove is None else np.asarray(glove, float))
        vals = np.array(self.values)
        if np.sum(~np.isnan(vals[:, 0])) < 2:
            return
        times = np.array(self.times)
        if self.phase_estimation:
            est = estimate_phase(self.promp, HUMAN_DIMS, times, vals, noise=GLOVE_NOISE_VAR, speeds=SPEED_SEARCH)
        else:
            est = nominal_estimate(self.promp, times, vals)
        post = condition_on_estimate(self.promp, HUMAN_DIMS, vals, est, noise=GLOVE_NOISE_VAR)
        rec.update_ms = 1000 * (time.perf_counter() - tic)  # locate is timed by the caller
        rec.phase, rec.speed = est.phase_now, est.speed
        self.estimate = est
        self._replan(t, onset, est, post)
        self._check_stopped(t)

    def _replan(self, t: float, onset: float, est: PhaseEstimate, post: ProMP) -> None:
        t_end = onset + est.duration_s
        grid = np.arange(t, max(t_end, t + 0.1) + 1e-9, 1.0 / 60.0)
        if grid.size < 2:
            grid = np.array([t, t + 0.1])
        z = np.clip((grid - onset) / est.duration_s, 0.0, 1.0)
        mean = post.mean_trajectory(z)
        dims = robot_dims(self.scene.robot.n_joints)
        q = mean[:, dims]
        if self.correction:
            final = post.mean_trajectory(np.array([1.0]))[0]
            goal = final[list(HUMAN_DIMS)] + self.goal_offset
            delta = self._goal_delta(goal, final[dims])
            q = q + min_jerk((z - 0.5) / 0.5)[:, None] * delta
        robot = self.scene.robot
        q = np.clip(q, robot.lower, robot.upper)
        q_now, qd_now = self.ref(t)
        bt, bq = blend_trajectory(t, q_now, qd_now, grid, q, BLEND_S)
        self.ref.set(bt, bq)

    def _goal_delta(self, goal: np.ndarray, q_end: np.ndarray) -> np.ndarray:
        """IK correction (n_joints,) of the ProMP's final joints onto ``goal``; re-solved when the goal moves > 3 mm."""
        if self.goal_cache is not None and np.linalg.norm(self.goal_cache[0] - goal) < 0.003:
            return self.goal_cache[1] - q_end
        robot = self.scene.robot
        try:
            q_goal = robot.ik(goal, self.scene.orientation, seed=q_end, tol_m=2e-3, max_rounds=8)
        except UnreachableTarget:
            return np.zeros_like(q_end) if self.goal_cache is None else self.goal_cache[1] - q_end
        self.goal_cache = (goal, q_goal)
        return q_goal - q_end

    def _check_stopped(self, t: float) -> None:
        vals = np.array(self.values)
        seen = vals[~np.isnan(vals[:, 0])]
        if self.stopped_at is None and seen.shape[0] >= STOP_FRAMES and self.estimate is not None \
                and self.estimate.phase_now >= 0.9:
            last = seen[-STOP_FRAMES:]
            if np.max(np.linalg.norm(last - last.mean(axis=0), axis=1)) < STOP_SPREAD_M:
                self.stopped_at = t

    # --- what the episode asks -----------------------------------------------------------

    def command(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        return self.ref(t)

    def wants_frames(self, t: float) -> bool:
        return self.stopped_at is None and t < 8.0

    def in_place(self, t: float) -> bool:
        """At the end of the planned trajectory, once the hand has stopped or its estimated
        motion has ended (phase 1) — no need to wait for stationary frames."""
        est, onset = self.estimate, self.detector.onset_s
        if est is None or onset is None:
            return False
        return (self.stopped_at is not None or est.phase_now >= 1.0) and t >= onset + est.duration_s


@dataclass
class WaitThenReach:
    """Baseline: wait until the hand has stopped, then reach the perceived hand by IK.

    Parameters
    ----------
    goal_offset : array, shape (3,)
        The demonstrations' mean glove → grasp-point offset (m).
    duration_s : float
        Duration of the reach (s): the demonstrations' mean.
    """

    goal_offset: np.ndarray
    duration_s: float
    records: list[FrameRecord] = field(default_factory=list)

    def start(self, scene, kind: HandoverKind, q0: np.ndarray) -> None:  # noqa: ANN001 - HandoverScene
        self.scene, self.kind, self.q0 = scene, kind, np.asarray(q0, float)
        self.ref = _Tracker(self.q0)
        self.detector = OnsetDetector()
        self.seen: list[np.ndarray] = []
        self.records = []
        self.stopped_at: float | None = None

    def on_frame(self, t: float, glove: np.ndarray | None) -> None:
        self.records.append(FrameRecord(t=t, observed=glove is not None))
        if not self.detector.update(t, glove) or glove is None:
            return
        self.seen.append(np.asarray(glove, float))
        if len(self.seen) < STOP_FRAMES + 1:
            return
        last = np.array(self.seen[-STOP_FRAMES:])
        if np.max(np.linalg.norm(last - last.mean(axis=0), axis=1)) >= STOP_SPREAD_M:
            return
        self.stopped_at = t
        robot, orn = self.scene.robot, self.scene.orientation
        goal = last.mean(axis=0) + self.goal_offset
        start, _ = robot.fk(self.q0)
        n = max(int(self.duration_s * 30), 6)
        qs = [self.q0]
        for pt in self.kind.approach_path(start, goal, n)[1:]:
            try:
                qs.append(robot.ik(pt, orn, seed=qs[-1], tol_m=3e-3, max_rounds=8))
            except UnreachableTarget:
                qs.append(qs[-1])
        self.ref.set(t + np.linspace(0.0, self.duration_s, n), np.array(qs))

    def command(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        return self.ref(t)

    def wants_frames(self, t: float) -> bool:
        return self.stopped_at is None and t < 8.0

    def in_place(self, t: float) -> bool:
        return self.stopped_at is not None and t >= self.ref.t[-1] + 0.05


def glove_perceiver(record_ms: list[float] | None = None):  # noqa: ANN201 - a callable
    """``perceive(frame)`` for the episode: :func:`locate_glove`, timing each call into ``record_ms``."""

    def perceive(frame: RGBDFrame) -> np.ndarray:
        tic = time.perf_counter()
        try:
            return locate_glove(frame)
        finally:
            if record_ms is not None:
                record_ms.append(1000 * (time.perf_counter() - tic))

    return perceive


__all__ = ["InteractionController", "ObjectNotFound", "WaitThenReach", "glove_perceiver", "locate_glove",
           "nominal_estimate"]
