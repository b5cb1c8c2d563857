"""The end-to-end experiment of the paper's §III, in simulation: teach, learn, reproduce, judge.

1. The scripted teacher makes ``n_demos`` reach-to-grasp demonstrations for placements spread
   over the demonstrated region (half standing, half lying, random yaw), each perceived on the
   chest camera; the object state and the measured joints form the 16-D y_t.
2. A ProMP is fitted to the demonstrations.
3. For ``n_trials`` novel placements — half inside the demonstrated region, half in a band up
   to ``margin_m`` outside it, both orientations — the robot renders, perceives, conditions
   the ProMP, executes the reach (pure ProMP, and with the IK correction if enabled), closes,
   lifts and holds; physics judges the grasp.

The human variant does the same with a coloured marker as the person's hand floating above
the table; the ProMP is conditioned on the perceived hand position only and success is the
grasp point ending within ``hand_tolerance_m`` of it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from kinesym.errors import InvalidParameterError
from kinesym.sim.world import ObjectSpec, Placement

#: ``progress(stage, done, total)`` — stage is ``"demos"`` or ``"trials"``.
Progress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class DemoConfig:
    """Settings of ``kinesym demo``.

    Attributes
    ----------
    n_demos, n_trials : int
    seed : int
    width, height : int
        Chest-camera frame size (pixels).
    target : str
        ``"object"`` (reach to grasp) or ``"human"`` (reach to a hand marker).
    correction : bool
        Also execute the reach with the final IK correction (both are reported).
    spec : ObjectSpec
        The object to grasp.
    x_range, y_range : (float, float)
        Demonstrated region of object centres (m, world frame).
    z_range : (float, float)
        Demonstrated heights of the hand marker (human target only, m).
    yaw_deg : float
        Demonstrated yaws are uniform in ±yaw_deg; trials use ±(yaw_deg + 10).
    margin_m : float
        Trials reach this far outside the demonstrated region.
    n_basis : int
        ProMP basis functions per DOF.
    hand_tolerance_m : float
        Success radius of the human reach.
    hand_color : str
    depth_noise : float
        Kinect-like depth noise, σ = depth_noise · z² (m); 0.0015 is ~1.5 mm at 1 m.
    """

    n_demos: int = 18
    n_trials: int = 24
    seed: int = 0
    width: int = 640
    height: int = 480
    target: str = "object"
    correction: bool = True
    spec: ObjectSpec = field(default_factory=ObjectSpec)
    x_range: tuple[float, float] = (0.56, 0.72)
    y_range: tuple[float, float] = (-0.38, -0.18)
    z_range: tuple[float, float] = (-0.05, 0.15)
    yaw_deg: float = 50.0
    margin_m: float = 0.05
    n_basis: int = 12
    hand_tolerance_m: float = 0.02
    hand_color: str = "yellow"
    depth_noise: float = 0.0015

    def __post_init__(self) -> None:
        for name in ("n_demos", "n_trials", "seed", "width", "height", "n_basis"):
            if not isinstance(getattr(self, name), int | np.integer) or isinstance(getattr(self, name), bool):
                raise InvalidParameterError(f"{name} must be an integer, got {getattr(self, name)!r}")
        if self.seed < 0:
            raise InvalidParameterError(f"seed must be >= 0, got {self.seed}")
        if not isinstance(self.spec, ObjectSpec):
            raise InvalidParameterError(f"spec must be an ObjectSpec, got {type(self.spec).__name__}")
        for name in ("x_range", "y_range", "z_range"):
            lo, hi = getattr(self, name)
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise InvalidParameterError(f"{name} must be (low, high) with low < high, got {getattr(self, name)}")
        if self.target not in ("object", "human"):
            raise InvalidParameterError(f"target must be 'object' or 'human', got {self.target!r}")
        if self.n_demos < 3:
            raise InvalidParameterError(f"n_demos must be >= 3 to fit a ProMP, got {self.n_demos}")
        if self.n_trials < 1:
            raise InvalidParameterError(f"n_trials must be >= 1, got {self.n_trials}")
        if not (16 <= self.width <= 2048 and 16 <= self.height <= 2048):
            raise InvalidParameterError(f"frame size must be within 16..2048 pixels, got {self.width}x{self.height}")
        if not 0.0 <= self.margin_m <= 0.1:
            raise InvalidParameterError(f"margin_m must be in [0, 0.1], got {self.margin_m}")

    def to_dict(self) -> dict:
        return asdict(self)


def _stratified(n: int, lo: float, hi: float, rng: np.random.Generator) -> np.ndarray:
    """``n`` values covering [lo, hi] one per stratum, in random order (Latin hypercube)."""
    return lo + (rng.permutation(n) + rng.uniform(size=n)) / n * (hi - lo)


def demo_placements(cfg: DemoConfig) -> list[Placement]:
    """Demonstrated placements: stratified over the region, alternating orientation."""
    rng = np.random.default_rng(cfg.seed)
    xs = _stratified(cfg.n_demos, *cfg.x_range, rng)
    ys = _stratified(cfg.n_demos, *cfg.y_range, rng)
    yaws = np.radians(rng.uniform(-cfg.yaw_deg, cfg.yaw_deg, cfg.n_demos))
    return [Placement(float(x), float(y), float(a), ("vertical", "horizontal")[i % 2])
            for i, (x, y, a) in enumerate(zip(xs, ys, yaws, strict=True))]


def _outside_point(cfg: DemoConfig, rng: np.random.Generator, dims: int) -> np.ndarray:
    """A point in the band up to ``margin_m`` outside the demonstrated box (rejection sampling)."""
    ranges = [cfg.x_range, cfg.y_range, cfg.z_range][:dims]
    lo = np.array([r[0] for r in ranges]) - cfg.margin_m
    hi = np.array([r[1] for r in ranges]) + cfg.margin_m
    while True:
        pt = rng.uniform(lo, hi)
        inside = all(r[0] <= v <= r[1] for v, r in zip(pt, ranges, strict=True))
        if not inside:
            return pt


def trial_placements(cfg: DemoConfig) -> list[tuple[Placement, str]]:
    """Novel placements: half inside the region, half up to ``margin_m`` outside; both orientations.

    Returns (placement, ``"inside"`` | ``"outside"``) pairs. Seeded apart from the demos.
    """
    rng = np.random.default_rng(cfg.seed + 7919)
    n_in = cfg.n_trials // 2
    out: list[tuple[Placement, str]] = []
    xs, ys = _stratified(max(n_in, 1), *cfg.x_range, rng), _stratified(max(n_in, 1), *cfg.y_range, rng)
    for i in range(cfg.n_trials):
        yaw = float(np.radians(rng.uniform(-cfg.yaw_deg - 10, cfg.yaw_deg + 10)))
        orientation = ("vertical", "horizontal")[i % 2]
        if i < n_in:
            out.append((Placement(float(xs[i]), float(ys[i]), yaw, orientation), "inside"))
        else:
            x, y = _outside_point(cfg, rng, 2)
            out.append((Placement(float(x), float(y), yaw, orientation), "outside"))
    return out


def hand_positions(cfg: DemoConfig, n: int, *, novel: bool) -> list[tuple[np.ndarray, str]]:
    """Marker positions for the human variant: stratified demos, or half inside / half outside."""
    rng = np.random.default_rng(cfg.seed + (7919 if novel else 0))
    ranges = [cfg.x_range, cfg.y_range, cfg.z_range]
    grid = np.stack([_stratified(n, *r, rng) for r in ranges], axis=1)
    if not novel:
        return [(g, "demo") for g in grid]
    n_in = n // 2
    return [(grid[i], "inside") if i < n_in else (_outside_point(cfg, rng, 3), "outside") for i in range(n)]
