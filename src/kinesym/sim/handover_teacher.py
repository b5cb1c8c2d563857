"""Kinesthetic teaching of handovers: the teacher guides the arm in step with the human.

A teacher holding Baxter's arm watches the partner and moves the arm so it arrives at the
handover point together with the hand. Scripted here: once the glove is seen to start moving
(:class:`OnsetDetector`, the same rule the robot uses at run time), the teacher carries the
grasp point from :data:`~kinesym.sim.handover_sim.ROBOT_START` to the goal for the hand's final
position (ground truth: the teacher sees where the hand stops) along a curved path timed by
one minimum-jerk profile that ends when the hand arrives (the kind's
:meth:`~kinesym.sim.exchange.HandoverKind.approach_path`: ``take`` comes down onto the object
from :data:`~kinesym.sim.exchange.APPROACH_M` above it).

A demonstration is the *perceived* glove trajectory (world frame, chest camera) and the
*measured* arm joints at the camera frames from the detected onset to the hand's arrival,
``t`` in seconds from the onset: rows ``[glove x, y, z, q1..qJ]`` (:func:`demo_arrays`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kinesym.errors import DemonstrationError, UnreachableTarget
from kinesym.sim.exchange import HandoverKind
from kinesym.sim.hand_motion import HandMotion
from kinesym.sim.handover_judge import EpisodeLog

#: Glove displacement (m) from its first perceived position that marks the motion's onset.
ONSET_M = 0.02


class OnsetDetector:
    """Detects the start of the hand's motion from perceived glove positions.

    The reference is the median of the first :attr:`n_ref` observations; the onset is where
    the glove's distance from it crosses ``threshold_m``, interpolated linearly between the
    last frame below and the first frame above (so it is not quantized to the frame period).
    """

    def __init__(self, threshold_m: float = ONSET_M, n_ref: int = 2) -> None:
        self.threshold_m, self.n_ref = float(threshold_m), int(n_ref)
        self.ref: list[np.ndarray] = []
        self.onset_s: float | None = None
        self._last: tuple[float, float] | None = None

    def update(self, t: float, glove: np.ndarray | None) -> bool:
        """Feed one frame; True once the onset has been detected."""
        if self.onset_s is not None:
            return True
        if glove is None:
            return False
        if len(self.ref) < self.n_ref:
            self.ref.append(np.asarray(glove, float))
            return False
        d = float(np.linalg.norm(glove - np.median(self.ref, axis=0)))
        if d > self.threshold_m:
            # sub-frame: interpolate the crossing between this frame and the previous one
            t_prev, d_prev = self._last if self._last is not None else (t, 0.0)
            w = (self.threshold_m - d_prev) / max(d - d_prev, 1e-9)
            self.onset_s = float(t_prev + np.clip(w, 0.0, 1.0) * (t - t_prev))
            return True
        self._last = (float(t), d)
        return False


@dataclass
class TeacherController:
    """The teacher as a :class:`~kinesym.sim.handover_sim.Controller` (knows the human's motion).

    Parameters
    ----------
    motion : HandMotion
        The partner's motion in this episode.
    ik_hz : float
        IK samples per second along the path.
    """

    motion: HandMotion
    ik_hz: float = 30.0

    def start(self, scene, kind: HandoverKind, q0: np.ndarray) -> None:  # noqa: ANN001 - HandoverScene
        self.scene, self.kind, self.q0 = scene, kind, np.asarray(q0, float)
        self.goal = scene.robot_target(kind, self.motion.target)
        self.detector = OnsetDetector()
        self.t_ref: np.ndarray | None = None
        self.q_ref: np.ndarray | None = None

    def on_frame(self, t: float, glove: np.ndarray | None) -> None:
        if self.t_ref is not None or not self.detector.update(t, glove):
            return
        t_end = max(self.motion.arrival_s, t + 0.3)
        n = max(int((t_end - t) * self.ik_hz), 6)
        robot, orn = self.scene.robot, self.scene.orientation
        start, _ = robot.fk(self.q0)
        pts = self.kind.approach_path(start, self.goal, n)
        qs = [self.q0]
        for pt in pts[1:]:
            qs.append(robot.ik(pt, orn, seed=qs[-1], tol_m=2e-3))
        self.t_ref, self.q_ref = np.linspace(t, t_end, n), np.array(qs)

    def command(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        if self.t_ref is None:
            return self.q0, np.zeros_like(self.q0)
        q = np.array([np.interp(t, self.t_ref, self.q_ref[:, j]) for j in range(self.q_ref.shape[1])])
        if t >= self.t_ref[-1] or t < self.t_ref[0]:
            return q, np.zeros_like(q)
        k = min(int(np.searchsorted(self.t_ref, t)), len(self.t_ref) - 1)
        qd = (self.q_ref[k] - self.q_ref[k - 1]) / (self.t_ref[k] - self.t_ref[k - 1])
        return q, qd

    def wants_frames(self, t: float) -> bool:
        return t <= self.motion.arrival_s + 0.1

    def in_place(self, t: float) -> bool:
        return self.t_ref is not None and t >= self.t_ref[-1] + 0.1


def demo_arrays(log: EpisodeLog, onset_s: float) -> tuple[np.ndarray, np.ndarray]:
    """A demonstration from an episode log: times (T,) from the onset and rows (T, 3 + J).

    A first row at the (sub-frame) onset — the glove interpolated between the frames around it,
    the arm still at its start — then the frames up to the first one at or after the hand's
    arrival (stamped at the arrival, where the hand has stopped); frames without a perceived
    glove are dropped.

    Raises
    ------
    DemonstrationError
        Fewer than 5 usable frames.
    """
    arrival = log.motion.arrival_s
    times, rows = [], []
    prev = None
    for t, glove, q in log.frames:
        if t < onset_s - 1e-9:
            prev = (t, glove, q) if glove is not None else prev
            continue
        if not times and prev is not None and glove is not None:
            # the onset row: the glove interpolated to the onset, the arm still where it started
            w = (onset_s - prev[0]) / max(t - prev[0], 1e-9)
            times.append(onset_s)
            rows.append(np.concatenate([prev[1] + w * (glove - prev[1]), prev[2]]))
        last = t >= arrival - 1e-9
        if glove is not None:
            times.append(arrival if last else t)
            rows.append(np.concatenate([glove, q]))
        if last:
            break
    if len(times) < 5 or times[-1] < arrival - 0.2:
        raise DemonstrationError(f"handover demonstration has {len(times)} usable frames up to {times[-1] if times else 0:.2f} s")
    return np.array(times) - onset_s, np.array(rows)


def demonstrate(scene, direction: str, motions: Sequence[HandMotion], perceive, *, config=None,  # noqa: ANN001
                progress=None) -> list[tuple[np.ndarray, np.ndarray, EpisodeLog]]:
    """Run the teacher on each motion; keep the episodes that succeeded as demonstrations.

    Returns ``(t, rows, log)`` per kept demonstration; failures (unreachable, not perceived, a
    failed exchange) are skipped.
    """
    demos = []
    for i, motion in enumerate(motions):
        ctrl = TeacherController(motion)
        try:
            log = scene.run(direction, motion, ctrl, perceive, config=config)
            if log.success and ctrl.detector.onset_s is not None:
                t, rows = demo_arrays(log, ctrl.detector.onset_s)
                demos.append((t, rows, log))
        except (UnreachableTarget, DemonstrationError):
            pass
        if progress is not None:
            progress(i + 1, len(motions))
    return demos
