"""The end-to-end experiment of the paper's §III, in simulation: teach, learn, reproduce, judge.

1. The scripted teacher makes ``n_demos`` reach-to-grasp demonstrations for placements spread
   over the demonstrated region (half standing, half lying, random yaw), each perceived on the
   chest camera; the task's context features of the perceived object and the measured joints
   form y_t (:mod:`kinesym.pipeline.tasks`).
2. A ProMP (or a mixture of ProMPs, ``model``) is fitted to the demonstrations.
3. For ``n_trials`` novel placements the robot renders, perceives, conditions the motion model,
   executes the reach (the conditioned ProMP alone, or with the IK correction when
   ``ik_correction``), closes, lifts and holds; physics judges the grasp.

Two workspaces (``workspace``):

* ``"paper"`` — the paper-sized region (16 × 20 cm, yaw ±50°); trials: half inside it, half in
  a band up to ``margin_m`` outside it.
* ``"table"`` — all of the table the arm reaches top-down (the robot spec's reach box; Baxter's
  right arm: x ∈ [0.45, 0.75] m, y ∈ [−0.65, 0.10] m), any yaw; trials: half ``"between"`` (midpoints of neighbouring
  demonstrated positions, jittered), half ``"anywhere"`` (stratified over the whole region).

The human variant does the same with a coloured marker as the person's hand floating above
the table; the ProMP is conditioned on the perceived hand position only and success is the
grasp point ending within ``hand_tolerance_m`` of it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from kinesym.errors import InvalidParameterError
from kinesym.pipeline.context import CONTEXTS
from kinesym.robots import DEFAULT_ROBOT, ROBOT_SPECS
from kinesym.sim.world import TABLE_X, TABLE_Y, ObjectSpec, Placement

#: Object centres stay this far inside the table's edge (:class:`~kinesym.sim.world.Placement` refuses others).
PLACE_MARGIN_M = 0.05

#: ``progress(stage, done, total)`` — stage is ``"demos"`` or ``"trials"``.
Progress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class Workspace:
    """Where demonstrations and trials are placed.

    Attributes
    ----------
    x_range, y_range : (float, float) or None
        Object centres (m, world frame); None = the robot spec's reach box (``reach_x``, ``reach_y``).
    yaw_deg : float
        Demonstrated yaws are uniform in ±yaw_deg (180 = any yaw).
    n_demos : int
        Default number of demonstrations.
    """

    x_range: tuple[float, float] | None
    y_range: tuple[float, float] | None
    yaw_deg: float
    n_demos: int


#: ``--workspace``: the paper-sized region, or the whole table the robot reaches top-down (its spec's
#: reach box, measured with IK at table height). The table's near edge is at x = 0.44 m, so objects of
#: the ``table`` workspace stand at x >= 0.49 m (DemoConfig clips the range to where they can stand).
WORKSPACES = {
    "paper": Workspace((0.56, 0.72), (-0.38, -0.18), 50.0, 18),
    "table": Workspace(None, None, 180.0, 36),
}
#: ``reach_mode`` values: the conditioned ProMP alone, or with the final IK correction faded in.
REACH_MODES = ("promp", "promp+ik")
#: ``model`` values: one ProMP, a mixture of ProMPs, or the mixture when held-out likelihood prefers it.
MODELS = ("promp", "mixture", "auto")


@dataclass(frozen=True)
class DemoConfig:
    """Settings of ``kinesym demo``.

    Attributes
    ----------
    n_demos : int or None
        Demonstrations; None = the workspace's default (18 paper, 36 table).
    n_trials : int
    seed : int
    width, height : int
        Chest-camera frame size (pixels).
    target : str
        ``"object"`` (reach to grasp) or ``"human"`` (reach to a hand marker).
    ik_correction : bool
        Fade the IK correction of the perceived grasp pose into the end of the reach
        (``reach_mode`` ``"promp+ik"``); the pure ProMP reach is then executed and reported
        too. Default False: the conditioned ProMP alone decides the grasp.
    spec : ObjectSpec
        The object to grasp.
    workspace : str
        ``"paper"`` or ``"table"`` (:data:`WORKSPACES`).
    model : str
        ``"promp"``, ``"mixture"`` or ``"auto"`` (:data:`MODELS`).
    context : str
        What the object reach is conditioned on: ``"auto"`` (chosen by leave-one-out on the
        demonstrations), ``"state9"`` (the paper's 9 camera-frame dims) or a name of
        :data:`kinesym.pipeline.context.CONTEXTS`.
    x_range, y_range : (float, float) or None
        Demonstrated region of object centres (m, world frame); None = the workspace's.
    z_range : (float, float)
        Demonstrated heights of the hand marker (human target only, m).
    yaw_deg : float or None
        Demonstrated yaws are uniform in ±yaw_deg; trials use ±(yaw_deg + 10) (capped at 180);
        None = the workspace's.
    margin_m : float
        Trials reach this far outside the demonstrated region.
    n_basis : int
        ProMP basis functions per DOF. 16: the kinematic end error of held-out demonstrations
        (fit on 36 table demos of seed 0, 40 demos of seed 1, context ``polar2``, prior 0.03) was
        6.5 / 4.4 / 3.6 / 3.8 mm median for 8 / 12 / 16 / 20; on the paper workspace 12–20 were
        within 0.4 mm of each other (~2 mm).
    prior_strength : float
        ``nu_0`` of the ProMP's covariance prior (:class:`~kinesym.promp.ProMP`). The reach uses
        the conditioned *mean*, which a strong prior biases towards the average reach: held-out
        end error (median / 90th percentile, mm; same data, K = 12) for 2 / 0.5 / 0.1 / 0.03:
        table ``polar2`` 6.5/16.6, 5.5/12.7, 4.5/9.2, 4.4/8.5; paper cylinder ``polar_q``
        2.7/5.9, 2.5/5.3, 2.0/5.1, 1.8/5.1.
    hand_tolerance_m : float
        Success radius of the human reach.
    hand_color : str
    depth_noise : float
        Kinect-like depth noise, σ = depth_noise · z² (m); 0.0015 is ~1.5 mm at 1 m.
    robot : str
        The robot, a key of :data:`kinesym.robots.ROBOT_SPECS` (``"baxter"`` or ``"panda"``; default
        :data:`~kinesym.robots.DEFAULT_ROBOT`).
    recognize : bool
        Perceive the box by correspondence grouping of its known model
        (:mod:`kinesym.pipeline.recognition`): its 6-D pose gives the grasp and the ProMP
        context, for the demonstrations and the trials. Needs the object target and a box.
    """

    n_demos: int | None = None
    n_trials: int = 24
    seed: int = 0
    width: int = 640
    height: int = 480
    target: str = "object"
    ik_correction: bool = False
    spec: ObjectSpec = field(default_factory=ObjectSpec)
    workspace: str = "paper"
    model: str = "auto"
    context: str = "auto"
    x_range: tuple[float, float] | None = None
    y_range: tuple[float, float] | None = None
    z_range: tuple[float, float] = (-0.05, 0.15)
    yaw_deg: float | None = None
    margin_m: float = 0.05
    n_basis: int = 16
    prior_strength: float = 0.03
    hand_tolerance_m: float = 0.02
    hand_color: str = "yellow"
    depth_noise: float = 0.0015
    robot: str = DEFAULT_ROBOT
    recognize: bool = False

    def __post_init__(self) -> None:
        if self.robot not in ROBOT_SPECS:
            raise InvalidParameterError(f"robot must be one of {sorted(ROBOT_SPECS)}, got {self.robot!r}")
        if self.workspace not in WORKSPACES:
            raise InvalidParameterError(f"workspace must be one of {sorted(WORKSPACES)}, got {self.workspace!r}")
        if self.model not in MODELS:
            raise InvalidParameterError(f"model must be one of {MODELS}, got {self.model!r}")
        if self.context not in ("auto", "state9", *CONTEXTS):
            raise InvalidParameterError(f"context must be 'auto', 'state9' or one of {sorted(CONTEXTS)}, "
                                        f"got {self.context!r}")
        ws = WORKSPACES[self.workspace]
        for name in ("n_demos", "yaw_deg"):
            if getattr(self, name) is None:
                object.__setattr__(self, name, getattr(ws, name))
        spec = ROBOT_SPECS[self.robot]
        for name, table, reach in (("x_range", TABLE_X, spec.reach_x), ("y_range", TABLE_Y, spec.reach_y)):
            if getattr(self, name) is None:  # the workspace's, where an object can stand (5 cm from the edge)
                lo, hi = getattr(ws, name) or reach
                object.__setattr__(self, name, (max(lo, table[0] + PLACE_MARGIN_M), min(hi, table[1] - PLACE_MARGIN_M)))
        if not (isinstance(self.yaw_deg, int | float | np.number) and 0.0 <= self.yaw_deg <= 180.0):
            raise InvalidParameterError(f"yaw_deg must be in [0, 180], got {self.yaw_deg!r}")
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
        if self.recognize and (self.target != "object" or self.spec.shape != "box"):
            raise InvalidParameterError("recognize needs the object target with a box (--object box)")
        if self.n_trials < 1:
            raise InvalidParameterError(f"n_trials must be >= 1, got {self.n_trials}")
        if not (16 <= self.width <= 2048 and 16 <= self.height <= 2048):
            raise InvalidParameterError(f"frame size must be within 16..2048 pixels, got {self.width}x{self.height}")
        if not (isinstance(self.prior_strength, int | float) and 0.0 < self.prior_strength < 1e6):
            raise InvalidParameterError(f"prior_strength must be a positive number, got {self.prior_strength!r}")
        if not 0.0 <= self.margin_m <= 0.1:
            raise InvalidParameterError(f"margin_m must be in [0, 0.1], got {self.margin_m}")

    @property
    def reach_mode(self) -> str:
        """``"promp+ik"`` with the IK correction, else ``"promp"``."""
        return REACH_MODES[1] if self.ik_correction else REACH_MODES[0]

    def to_dict(self) -> dict:
        return dict(asdict(self), reach_mode=self.reach_mode)


def _stratified(n: int, lo: float, hi: float, rng: np.random.Generator) -> np.ndarray:
    """``n`` values covering [lo, hi] one per stratum, in random order (Latin hypercube)."""
    return lo + (rng.permutation(n) + rng.uniform(size=n)) / n * (hi - lo)


def demo_placements(cfg: DemoConfig) -> list[Placement]:
    """Demonstrated placements: stratified over the region, alternating orientation.

    In the ``table`` workspace the first four are the region's corners, so that the
    demonstrations span all of it (measured, 36 demos, seed 0, 30 trials: without them the
    two far corners (x = 0.75 m) failed, 28/30; with them 29/30). Each corner in both
    orientations (8 corner demos) measured worse: seed 0 29/30 → 29/30, seed 1 28/30 → 26/30.
    """
    rng = np.random.default_rng(cfg.seed)
    xs = _stratified(cfg.n_demos, *cfg.x_range, rng)
    ys = _stratified(cfg.n_demos, *cfg.y_range, rng)
    yaws = np.radians(rng.uniform(-cfg.yaw_deg, cfg.yaw_deg, cfg.n_demos))
    if cfg.workspace == "table":
        corners = [(x, y) for x in cfg.x_range for y in cfg.y_range][: cfg.n_demos]
        xs[: len(corners)], ys[: len(corners)] = zip(*corners, strict=True)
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


def _trial_yaw(cfg: DemoConfig, rng: np.random.Generator) -> float:
    half = min(cfg.yaw_deg + 10.0, 180.0)
    return float(np.radians(rng.uniform(-half, half)))


def trial_placements(cfg: DemoConfig) -> list[tuple[Placement, str]]:
    """Novel placements, both orientations alternating; seeded apart from the demos.

    ``paper`` workspace: half inside the region (``"inside"``), half up to ``margin_m`` outside
    (``"outside"``). ``table`` workspace: half between the demonstrations' positions
    (``"between"``: the midpoint of a demonstrated position and its nearest neighbour,
    jittered by ±1 cm), half over the whole region (``"anywhere"``: its four corners first, so the
    trials span the region, then stratified).

    Returns
    -------
    list of (Placement, region str)
    """
    rng = np.random.default_rng(cfg.seed + 7919)
    n_in = cfg.n_trials // 2
    out: list[tuple[Placement, str]] = []
    if cfg.workspace == "table":
        return _table_trials(cfg, rng)
    xs, ys = _stratified(max(n_in, 1), *cfg.x_range, rng), _stratified(max(n_in, 1), *cfg.y_range, rng)
    for i in range(cfg.n_trials):
        yaw = _trial_yaw(cfg, rng)
        orientation = ("vertical", "horizontal")[i % 2]
        if i < n_in:
            out.append((Placement(float(xs[i]), float(ys[i]), yaw, orientation), "inside"))
        else:
            x, y = _outside_point(cfg, rng, 2)
            out.append((Placement(float(x), float(y), yaw, orientation), "outside"))
    return out


def _table_trials(cfg: DemoConfig, rng: np.random.Generator) -> list[tuple[Placement, str]]:
    demos = np.array([(d.x, d.y) for d in demo_placements(cfg)])
    n_between = cfg.n_trials // 2
    n_any = cfg.n_trials - n_between
    xs, ys = _stratified(max(n_any, 1), *cfg.x_range, rng), _stratified(max(n_any, 1), *cfg.y_range, rng)
    lo, hi = np.array([cfg.x_range[0], cfg.y_range[0]]), np.array([cfg.x_range[1], cfg.y_range[1]])
    out: list[tuple[Placement, str]] = []
    for i, k in enumerate(rng.permutation(len(demos))[:n_between] if n_between else []):
        dist = np.linalg.norm(demos - demos[k], axis=1)
        dist[k] = np.inf
        mid = 0.5 * (demos[k] + demos[int(np.argmin(dist))]) + rng.uniform(-0.01, 0.01, 2)
        x, y = np.clip(mid, lo, hi)
        out.append((Placement(float(x), float(y), _trial_yaw(cfg, rng), ("vertical", "horizontal")[i % 2]), "between"))
    corners = [(x, y) for x in cfg.x_range for y in cfg.y_range]
    for i in range(n_any):
        orientation = ("vertical", "horizontal")[(n_between + i) % 2]
        x, y = corners[i] if i < len(corners) else (xs[i], ys[i])
        out.append((Placement(float(x), float(y), _trial_yaw(cfg, rng), orientation), "anywhere"))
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
