"""Synthetic reach-to-grasp demonstrations with a known, nonlinear object → joints relation.

For tests and benchmarks where no simulator should run. Each demo places an object on a table
(centroid in a box, yaw in [0, pi)), derives its two grasp points at ``± half_width`` along
the yaw axis, and moves 7 "joints" from a common start to a goal that is a smooth nonlinear
function of the object (sines/products of centroid and yaw) along a minimum-jerk profile
``s(z) = 10 z^3 - 15 z^4 + 6 z^5`` plus a lift bump ``4 z (1 - z)`` and per-demo variability
(goal offset, bump height, sensor noise). Durations and lengths vary per demo.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from kinesym.errors import InvalidParameterError
from kinesym.types import Demonstration

N_JOINTS = 7


def object_state(centroid: np.ndarray, yaw: float, half_width: float = 0.03) -> np.ndarray:
    """The 9-D object state ``[c, g1, g2]`` for a centroid (m) and grasp-axis yaw (rad), shape (9,)."""
    axis = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    c = np.asarray(centroid, dtype=float)
    return np.concatenate([c, c + half_width * axis, c - half_width * axis])


def goal_joints(state9: np.ndarray) -> np.ndarray:
    """Joint goal (rad), shape (7,): a fixed smooth nonlinear map of the object state."""
    c = state9[:3]
    axis = state9[3:6] - state9[6:9]
    yaw = np.arctan2(axis[1], axis[0])
    x, y = (c[0] - 0.65) / 0.15, (c[1] + 0.1) / 0.2
    return np.array([
        0.3 + 0.6 * y + 0.15 * np.sin(2.0 * x),
        -0.4 + 0.5 * x - 0.2 * x * y,
        0.1 + 0.3 * np.sin(1.5 * y) + 0.1 * x,
        1.2 - 0.4 * x + 0.15 * y**2,
        0.2 * np.cos(2.0 * yaw) + 0.3 * y,
        0.6 + 0.3 * x + 0.1 * np.sin(3.0 * y),
        0.5 * np.sin(2.0 * yaw) + 0.2 * x * y,
    ])


def reach_demos(
    n_demos: int = 18,
    steps: tuple[int, int] = (80, 130),
    *,
    seed: int = 0,
    noise_std: float = 2e-3,
    variability: float = 0.04,
    region: tuple[tuple[float, float], tuple[float, float]] = ((0.5, 0.8), (-0.3, 0.1)),
    goal: Callable[[np.ndarray], np.ndarray] = goal_joints,
) -> list[Demonstration]:
    """Generate ragged reach-to-grasp demonstrations (module docstring).

    Parameters
    ----------
    n_demos : int
    steps : (int, int)
        Inclusive range of the number of time steps per demo.
    seed : int
    noise_std : float
        Sensor noise std on joints (rad) and object state (m).
    variability : float
        Std of the per-demo, object-independent goal offset (rad): the "human" variability.
    region : ((x_lo, x_hi), (y_lo, y_hi))
        Box of the object centroids (m).
    goal : callable
        Object state (9,) -> joint goal (7,) (rad); default :func:`goal_joints`.

    Returns
    -------
    list of Demonstration
        ``t`` in seconds (durations 2–4 s), constant ``object_state`` (9,), ``joints`` (T, 7),
        ``meta`` with the centroid and yaw.
    """
    if n_demos < 1 or steps[0] < 3 or steps[1] < steps[0]:
        raise InvalidParameterError(f"need n_demos >= 1 and 3 <= steps[0] <= steps[1], got {n_demos}, {steps}")
    rng = np.random.default_rng(seed)
    start = np.array([0.0, -0.6, 0.0, 1.6, 0.0, 0.8, 0.0])
    bump = np.array([0.05, -0.25, 0.05, 0.3, 0.0, -0.15, 0.0])
    demos = []
    for _ in range(n_demos):
        centroid = np.array([rng.uniform(*region[0]), rng.uniform(*region[1]), -0.1 + rng.normal(0, 0.005)])
        yaw = float(rng.uniform(0.0, np.pi))
        state = object_state(centroid, yaw)
        target = goal(state) + rng.normal(0.0, variability, N_JOINTS)
        n = int(rng.integers(steps[0], steps[1] + 1))
        duration = float(rng.uniform(2.0, 4.0))
        z = np.linspace(0.0, 1.0, n)
        s = 10 * z**3 - 15 * z**4 + 6 * z**5
        height = 1.0 + rng.normal(0.0, 0.2)
        q = start + s[:, None] * (target - start) + height * (4 * z * (1 - z))[:, None] * bump
        q = q + rng.normal(0.0, noise_std, q.shape)
        observed = state + rng.normal(0.0, noise_std, 9)
        demos.append(
            Demonstration(
                t=z * duration,
                object_state=observed,
                joints=q,
                meta={"centroid": centroid.tolist(), "yaw": yaw, "duration": duration},
            )
        )
    return demos
