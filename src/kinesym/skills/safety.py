"""Speed and separation monitoring: the arm slows, then stops, when the partner's hand comes close.

The idea of ISO/TS 15066 (speed and separation monitoring): the robot's allowed speed falls
with the separation between the person and the robot, and is zero within a protective
distance. Here the separation is between the arm's links and the partner's hand *as the
robot perceives it*: the glove's centroid in the chest camera (:func:`~kinesym.perception.locate`,
colour and depth), and where the hand is predicted to be over the next :data:`PREDICT_S`
seconds. The prediction is a :class:`HandPredictor`; the default extrapolates the last two
sightings at constant velocity (a recogniser of the partner's motion primitives can take its
place). The arm's link positions come from the robot's own joint encoders.

:func:`speed_scale` is the law: 1 at separations of :data:`SLOW_M` and more, 0 at
:data:`STOP_M` and less, linear in between. :class:`SeparationMonitor` looks through the camera
at a rate that grows as the hand comes near (a far, still hand is looked at once a second) and
returns the scale the executor multiplies the trajectory's clock with
(:func:`kinesym.skills.motion.track`); the arm resumes when the hand moves away.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pybullet as p

from kinesym.errors import FrameError, InvalidParameterError, ObjectNotFound
from kinesym.perception import locate
from kinesym.sim.human import GLOVE_COLOR
from kinesym.types import RGBDFrame

#: Protective distance (m): at this separation or less the arm stands still.
STOP_M = 0.12
#: Separation (m) below which the arm slows down (full speed beyond).
SLOW_M = 0.30
#: Look-ahead of the hand prediction (s).
PREDICT_S = 0.5
#: Camera looks per second when the hand is near (< 2 SLOW_M) and when it is far.
NEAR_HZ, FAR_HZ = 10.0, 1.0
#: A sighting older than this no longer counts (s): the hand may have moved anywhere.
STALE_S = 1.5


def speed_scale(separation_m: float, *, stop_m: float = STOP_M, slow_m: float = SLOW_M) -> float:
    """Allowed fraction of the planned speed at ``separation_m`` (0 at ``stop_m``, 1 at ``slow_m``)."""
    if not 0.0 <= stop_m < slow_m:
        raise InvalidParameterError(f"need 0 <= stop_m < slow_m, got {stop_m}, {slow_m}")
    return float(np.clip((separation_m - stop_m) / (slow_m - stop_m), 0.0, 1.0))


class HandPredictor(Protocol):
    """Where the hand will be: ``predict(times (n,), positions (n, 3), horizons (k,)) -> (k, 3)``."""

    def predict(self, times: np.ndarray, positions: np.ndarray, horizons: np.ndarray) -> np.ndarray: ...


class ConstantVelocity:
    """Extrapolates the last two sightings at constant velocity (the last one alone: stays put)."""

    def predict(self, times: np.ndarray, positions: np.ndarray, horizons: np.ndarray) -> np.ndarray:
        last = positions[-1]
        if len(times) < 2 or times[-1] - times[-2] <= 1e-6:
            return np.repeat(last[None, :], len(horizons), axis=0)
        v = (positions[-1] - positions[-2]) / (times[-1] - times[-2])
        return last[None, :] + np.asarray(horizons, float)[:, None] * v[None, :]


def perceive_hand(frame: RGBDFrame) -> np.ndarray | None:
    """World position (3,) of the glove's centroid in ``frame``, or None if it is not seen."""
    try:
        obs = locate(frame, GLOVE_COLOR, plan=False, min_area_px=6)
    except (ObjectNotFound, FrameError):
        return None
    c = np.asarray(obs.centroid, float)
    if not np.all(np.isfinite(c)):
        return None
    T = np.asarray(frame.T_world_camera, float)
    return T[:3, :3] @ c + T[:3, 3]


def arm_points(robot) -> np.ndarray:  # noqa: ANN001 - a sim Robot
    """World positions (n, 3) of the arm's joint frames and the grasp point, from the robot's own joint state."""
    links = [*robot.arm, robot.grasp_link]
    states = [p.getLinkState(robot.body, j, computeForwardKinematics=True, physicsClientId=robot.client) for j in links]
    return np.array([s[4] for s in states])


@dataclass
class SeparationMonitor:
    """Perceived and predicted hand → the arm's allowed speed fraction (module docstring).

    Parameters
    ----------
    render : callable () -> RGBDFrame
        The chest camera.
    robot : sim Robot
        Its link positions from its joint encoders.
    predictor : HandPredictor
    stop_m, slow_m : float
        The law of :func:`speed_scale`.

    Attributes
    ----------
    slowed_s, stopped_s : float
        Simulated time spent below full speed and standing still.
    min_separation_m : float
        Smallest perceived/predicted separation seen.
    """

    render: Callable[[], RGBDFrame]
    robot: object
    predictor: HandPredictor = field(default_factory=ConstantVelocity)
    stop_m: float = STOP_M
    slow_m: float = SLOW_M
    slowed_s: float = 0.0
    stopped_s: float = 0.0
    min_separation_m: float = float("inf")
    looks: int = 0

    def __post_init__(self) -> None:
        speed_scale(self.stop_m + 1e-3, stop_m=self.stop_m, slow_m=self.slow_m)  # validates the law
        self._times: list[float] = []
        self._seen: list[np.ndarray] = []
        self._next_look = -np.inf
        self._scale = 1.0

    def separation(self, t: float) -> float:
        """Smallest distance (m) from the arm to the hand seen last and predicted over :data:`PREDICT_S`."""
        if not self._seen or t - self._times[-1] > STALE_S:
            return float("inf")
        times, seen = np.array(self._times[-4:]), np.array(self._seen[-4:])
        ahead = self.predictor.predict(times, seen, np.linspace(0.0, PREDICT_S, 6) + (t - times[-1]))
        hand = np.vstack([seen[-1:], ahead])
        arm = arm_points(self.robot)
        return float(np.min(np.linalg.norm(arm[:, None, :] - hand[None, :, :], axis=2)))

    def __call__(self, t: float, dt: float) -> float:
        """The speed fraction for the step at time ``t`` (s) of length ``dt`` (looks when due)."""
        if t >= self._next_look:
            self.looks += 1
            hand = perceive_hand(self.render())
            if hand is not None:
                self._times.append(t)
                self._seen.append(hand)
            sep = self.separation(t)
            self.min_separation_m = min(self.min_separation_m, sep)
            self._scale = speed_scale(sep, stop_m=self.stop_m, slow_m=self.slow_m)
            self._next_look = t + 1.0 / (NEAR_HZ if sep < 2 * self.slow_m else FAR_HZ)
        if self._scale < 1.0:
            self.slowed_s += dt
        if self._scale <= 0.0:
            self.stopped_s += dt
        return self._scale
