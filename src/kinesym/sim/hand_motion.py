"""Human-like hand paths for the simulated partner: curved, minimum-jerk, varied, seeded.

A person handing something over moves the hand along a gently curved path with a bell-shaped
speed profile (Flash & Hogan 1985, minimum jerk; the path bows upward and sideways rather than
following the straight line). :class:`HandMotion` is one such reach:

* the path is a quadratic Bézier from ``start`` to ``target`` whose control point is the
  straight line's midpoint moved by ``via`` (up and sideways);
* it is timed by one minimum-jerk profile over the path's arc length,
  ``s(τ) = 10τ³ − 15τ⁴ + 6τ⁵``, lasting ``nominal_s / speed_factor`` seconds;
* it begins after a pause of ``delay_s`` (the person notices, then moves) and the hand then
  waits at the target (the hold at the handover point).

:func:`sample_hand_motion` draws start, target, curvature, speed factor (uniform in
:data:`SPEED_RANGE`) and pause from a seed; the same seed gives the same motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinesym.errors import InvalidParameterError
from kinesym.sim.min_jerk import min_jerk

#: Allowed speed factors relative to the nominal duration.
SPEED_RANGE = (0.6, 1.6)
#: Nominal duration of a handover reach (s) at speed factor 1.
NOMINAL_S = 1.6
_N_PATH = 200


def _vec3(value: object, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"HandMotion.{name} must be 3 numbers (m), got {value!r}") from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"HandMotion.{name} must be 3 finite numbers (m), got {value!r}")
    return arr


@dataclass(frozen=True, eq=False)
class HandMotion:
    """One reach of the human's hand (palm point, world frame).

    Attributes
    ----------
    start, target : array, shape (3,)
        Palm positions at rest and at the handover point (m).
    speed_factor : float
        In :data:`SPEED_RANGE`; the reach lasts ``nominal_s / speed_factor``.
    delay_s : float
        Pause before the hand starts moving (s), >= 0.
    via : array, shape (3,)
        Offset of the Bézier control point from the midpoint of start and target (m).
    nominal_s : float
        Duration at speed factor 1 (s).
    """

    start: np.ndarray
    target: np.ndarray
    speed_factor: float = 1.0
    delay_s: float = 0.3
    via: np.ndarray = (0.0, 0.0, 0.06)  # type: ignore[assignment]
    nominal_s: float = NOMINAL_S

    def __post_init__(self) -> None:
        for name in ("start", "target", "via"):
            object.__setattr__(self, name, _vec3(getattr(self, name), name))
        try:
            speed, delay, nominal = float(self.speed_factor), float(self.delay_s), float(self.nominal_s)
        except (TypeError, ValueError):
            raise InvalidParameterError("HandMotion: speed_factor, delay_s and nominal_s must be numbers") from None
        if not (np.isfinite(speed) and SPEED_RANGE[0] - 1e-9 <= speed <= SPEED_RANGE[1] + 1e-9):
            raise InvalidParameterError(f"HandMotion.speed_factor must be in {SPEED_RANGE}, got {self.speed_factor!r}")
        if not (np.isfinite(delay) and 0.0 <= delay <= 5.0):
            raise InvalidParameterError(f"HandMotion.delay_s must be in [0, 5] s, got {self.delay_s!r}")
        if not (np.isfinite(nominal) and 0.3 <= nominal <= 10.0):
            raise InvalidParameterError(f"HandMotion.nominal_s must be in [0.3, 10] s, got {self.nominal_s!r}")
        if np.linalg.norm(self.target - self.start) < 0.02:
            raise InvalidParameterError("HandMotion: start and target must be at least 2 cm apart")
        object.__setattr__(self, "speed_factor", speed)
        object.__setattr__(self, "delay_s", delay)
        object.__setattr__(self, "nominal_s", nominal)
        s = np.linspace(0.0, 1.0, _N_PATH)[:, None]
        ctrl = 0.5 * (self.start + self.target) + self.via
        pts = (1 - s) ** 2 * self.start + 2 * (1 - s) * s * ctrl + s**2 * self.target
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        object.__setattr__(self, "_pts", pts)
        object.__setattr__(self, "_arc", arc / arc[-1])
        object.__setattr__(self, "length_m", float(arc[-1]))

    @property
    def duration_s(self) -> float:
        """Duration of the movement itself (s)."""
        return self.nominal_s / self.speed_factor

    @property
    def onset_s(self) -> float:
        """Time the hand starts moving (s after the motion's clock starts)."""
        return self.delay_s

    @property
    def arrival_s(self) -> float:
        """Time the hand reaches the target and stops (s)."""
        return self.delay_s + self.duration_s

    def phase(self, t_s: np.ndarray | float) -> np.ndarray:
        """True phase in [0, 1] of the movement at times ``t_s`` (s)."""
        return np.clip((np.asarray(t_s, dtype=float) - self.delay_s) / self.duration_s, 0.0, 1.0)

    def position(self, t_s: np.ndarray | float) -> np.ndarray:
        """Palm position at times ``t_s`` (s), shape (3,) for a scalar or (n, 3)."""
        s = min_jerk(self.phase(t_s))
        pts, arc = self._pts, self._arc  # type: ignore[attr-defined]
        out = np.stack([np.interp(s, arc, pts[:, k]) for k in range(3)], axis=-1)
        return out

    def velocity(self, t_s: np.ndarray | float, *, dt: float = 1e-3) -> np.ndarray:
        """Palm velocity (m/s) by central differences, shape like :meth:`position`."""
        t = np.asarray(t_s, dtype=float)
        return (self.position(t + dt) - self.position(t - dt)) / (2 * dt)

    def to_dict(self) -> dict:
        return {"start": self.start.tolist(), "target": self.target.tolist(), "speed_factor": self.speed_factor,
                "delay_s": self.delay_s, "via": self.via.tolist(), "nominal_s": self.nominal_s,
                "duration_s": self.duration_s}


def sample_hand_motion(
    seed: int | np.random.Generator,
    *,
    start: np.ndarray,
    target_box: tuple[np.ndarray, np.ndarray],
    start_jitter_m: float = 0.04,
    speed_range: tuple[float, float] = SPEED_RANGE,
    delay_range: tuple[float, float] = (0.15, 0.5),
    lift_range: tuple[float, float] = (0.03, 0.10),
    side_m: float = 0.05,
    nominal_s: float = NOMINAL_S,
) -> HandMotion:
    """A random human-like reach from near ``start`` to a point in ``target_box``.

    Parameters
    ----------
    seed : int or numpy Generator
    start : array, shape (3,)
        Mean rest position of the palm (m); jittered uniformly by ``start_jitter_m``.
    target_box : (lo, hi), arrays of shape (3,)
        Handover points are uniform in this box (m).
    speed_range : (float, float)
        Within :data:`SPEED_RANGE`.
    delay_range : (float, float)
        Pause before moving (s).
    lift_range : (float, float)
        Upward bow of the path (m); sideways bow is uniform in ±``side_m``.
    nominal_s : float
    """
    lo_s, hi_s = (float(v) for v in speed_range)
    if not (SPEED_RANGE[0] - 1e-9 <= lo_s <= hi_s <= SPEED_RANGE[1] + 1e-9):
        raise InvalidParameterError(f"speed_range must lie within {SPEED_RANGE}, got {speed_range}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    lo, hi = (np.asarray(b, dtype=float) for b in target_box)
    if lo.shape != (3,) or hi.shape != (3,) or np.any(hi < lo):
        raise InvalidParameterError(f"target_box must be (lo, hi) 3-vectors with lo <= hi, got {target_box}")
    s0 = np.asarray(start, dtype=float) + rng.uniform(-start_jitter_m, start_jitter_m, 3)
    goal = rng.uniform(lo, hi)
    d = goal - s0
    side = np.cross(d, [0.0, 0.0, 1.0])
    side = side / max(float(np.linalg.norm(side)), 1e-9)
    via = np.array([0.0, 0.0, rng.uniform(*lift_range)]) + side * rng.uniform(-side_m, side_m)
    return HandMotion(start=s0, target=goal, speed_factor=float(rng.uniform(lo_s, hi_s)),
                      delay_s=float(rng.uniform(*delay_range)), via=via, nominal_s=nominal_s)
