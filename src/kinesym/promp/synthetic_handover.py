"""Synthetic human–robot handover demonstrations for phase-estimation tests and benchmarks.

Each demonstration stacks the human hand (3-D, m) and 7 robot "joints" (rad): the hand moves on
a curved minimum-jerk path ``p(z) = p0 + s(z) (g - p0) + b sin(pi s(z)) n`` (``s(z) = 10 z^3 -
15 z^4 + 6 z^5``) from a varied start ``p0`` to a varied handover point ``g``, with a sideways
bow ``b`` along a fixed normal ``n``; the robot moves over the same phase from a fixed start to a
goal that is a smooth nonlinear function of ``g``. Each demo runs at a speed factor (duration =
``nominal_s / speed``) and is sampled at ``rate_hz``. No simulator is involved; everything is
seed-deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinesym.errors import InvalidParameterError

HAND_DIMS = (0, 1, 2)  #: the observed (human) dims of the stacked state
N_ROBOT = 7
DIM_NAMES = ("hand_x", "hand_y", "hand_z", *(f"q{i + 1}" for i in range(N_ROBOT)))
_NORMAL = np.array([0.0, 0.6, 0.8])
_Q_START = np.array([0.0, -0.6, 0.0, 1.6, 0.0, 0.8, 0.0])


@dataclass(frozen=True)
class HandoverMotion:
    """One synthetic handover.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Seconds since the start.
    states : ndarray, shape (T, 10)
        ``[hand_xyz, q1..q7]``.
    speed : float
        Speed factor relative to ``nominal_s``.
    duration_s : float
    """

    t: np.ndarray
    states: np.ndarray
    speed: float
    duration_s: float

    @property
    def phases(self) -> np.ndarray:
        """True phase of every sample, shape (T,)."""
        return self.t / self.duration_s


def _robot_goal(g: np.ndarray) -> np.ndarray:
    x, y, z = (g[0] - 0.65) / 0.1, (g[1] + 0.05) / 0.15, (g[2] - 0.25) / 0.1
    return np.array([
        0.4 + 0.5 * y + 0.1 * np.sin(2 * x), -0.3 + 0.3 * x - 0.2 * z, 0.1 + 0.2 * np.sin(y),
        1.1 - 0.3 * x + 0.1 * y * z, 0.2 * z, 0.6 + 0.2 * x - 0.1 * z, 0.1 * x * y,
    ])


def handover_motion(
    rng: np.random.Generator,
    speed: float,
    *,
    nominal_s: float = 1.5,
    rate_hz: float = 30.0,
    noise_std: float = 2e-3,
) -> HandoverMotion:
    """Draw one handover at ``speed`` (module docstring); ``noise_std`` is sensor noise (m, rad)."""
    if not (np.isfinite(speed) and speed > 0 and nominal_s > 0 and rate_hz > 0):
        raise InvalidParameterError(f"need speed, nominal_s, rate_hz > 0, got {speed}, {nominal_s}, {rate_hz}")
    p0 = np.array([0.95, 0.35, 0.05]) + rng.normal(0.0, 0.02, 3)
    g = np.array([rng.uniform(0.55, 0.75), rng.uniform(-0.2, 0.1), rng.uniform(0.15, 0.35)])
    bow = rng.normal(0.06, 0.02)
    duration = nominal_s / speed
    t = np.linspace(0.0, duration, max(3, int(round(duration * rate_hz)) + 1))
    z = t / duration
    s = 10 * z**3 - 15 * z**4 + 6 * z**5
    hand = p0 + s[:, None] * (g - p0) + bow * np.sin(np.pi * s)[:, None] * _NORMAL
    goal = _robot_goal(g) + rng.normal(0.0, 0.02, N_ROBOT)
    q = _Q_START + s[:, None] * (goal - _Q_START)
    states = np.concatenate([hand, q], axis=1) + rng.normal(0.0, noise_std, (t.shape[0], 3 + N_ROBOT))
    return HandoverMotion(t=t, states=states, speed=float(speed), duration_s=float(duration))


def handover_demos(
    n_demos: int = 18,
    *,
    seed: int = 0,
    speed_range: tuple[float, float] = (0.85, 1.2),
    nominal_s: float = 1.5,
    rate_hz: float = 30.0,
) -> list[HandoverMotion]:
    """``n_demos`` demonstrations with speeds drawn uniformly in ``speed_range``."""
    if n_demos < 1:
        raise InvalidParameterError(f"n_demos must be >= 1, got {n_demos}")
    rng = np.random.default_rng(seed)
    return [
        handover_motion(rng, float(rng.uniform(*speed_range)), nominal_s=nominal_s, rate_hz=rate_hz)
        for _ in range(n_demos)
    ]
