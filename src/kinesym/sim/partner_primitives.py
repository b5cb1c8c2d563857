"""The partner's motion primitives at the collaborative table: what each one is and where it goes.

Five primitives of the partner's right hand (palm point, world frame, m), each one
:class:`~kinesym.sim.hand_motion.HandMotion` — a curved minimum-jerk path at a speed factor in
0.6–1.6× its nominal duration, after a pause (Flash & Hogan 1985):

========  =====================================  =====================================  ===========
name      starts                                  ends                                    target kind
========  =====================================  =====================================  ===========
reach     at rest (hand by the hip)               beside an object on the partner's side  ``object``
place     at a picked object, holding it          above a tray, the object set down       ``tray``
offer     at a picked object, holding it          in the handover zone (partner's choice) none
take      at rest                                 at the object the robot holds out       ``handover``
idle      at rest                                 somewhere unrelated (chest, face, side) none
========  =====================================  =====================================  ===========

A :class:`PartnerTable` is one scene's geometry drawn from a seed: three objects on the
partner's side (:data:`~kinesym.sim.collab_layout.FAR_X` × ``FAR_Y``), two trays in the zone
both the robot and the partner reach, and the point where the robot holds an object out (in
:data:`~kinesym.sim.handover_sim.HANDOVER_BOX`). Tray and object positions vary from scene to
scene, so a model learned from watched motions learns how a primitive's path depends on where
its target is, not one fixed table. :meth:`PartnerTable.targets` lists the candidate targets per
kind (:class:`TableTargets`) — what a recogniser is told, never the primitive's choice.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from kinesym.errors import InvalidParameterError
from kinesym.sim.collab_layout import FAR_X, FAR_Y, OBJECT_COLORS, OBJECT_HEIGHT_M
from kinesym.sim.hand_motion import SPEED_RANGE, HandMotion
from kinesym.sim.handover_sim import HANDOVER_BOX
from kinesym.sim.world import TABLE_TOP_Z

#: The primitives, in a fixed order (model files and reports use it).
PRIMITIVES = ("reach", "place", "offer", "take", "idle")
#: The kind of target each primitive goes to (None: the path does not depend on a known target).
TARGET_KIND: dict[str, str | None] = {"reach": "object", "place": "tray", "offer": None, "take": "handover",
                                      "idle": None}
#: Target name reported for a primitive without a target kind.
NO_TARGET = {"offer": "robot", "idle": "none"}
#: Nominal duration of each primitive at speed factor 1 (s).
NOMINAL_S = {"reach": 1.2, "place": 1.3, "offer": 1.4, "take": 1.4, "idle": 1.1}
#: Upward bow of each primitive's path (m): carrying lifts the object clear of the table.
LIFT_M = {"reach": (0.03, 0.09), "place": (0.08, 0.14), "offer": (0.05, 0.10), "take": (0.02, 0.07),
          "idle": (0.0, 0.06)}
#: Palm point relative to the object it holds or grasps (m): on the partner's side of it.
PALM_FROM_OBJECT = np.array([0.05, 0.0, 0.0])
#: Centre height of a standing object (world z, m).
OBJECT_Z = TABLE_TOP_Z + OBJECT_HEIGHT_M / 2
#: Where trays are drawn (world x, y boxes, m): inside the robot's reach and the partner's.
TRAY_BOXES = {"left_tray": ((0.72, 0.80), (-0.06, 0.08)), "right_tray": ((0.74, 0.82), (-0.40, -0.28))}
#: Unrelated motions end here (world box, m): at the partner's chest, face or to the side.
IDLE_BOX = (np.array([1.02, -0.30, -0.05]), np.array([1.16, 0.25, 0.30]))
#: The partner's palm at rest at the default stance (m; ``Human(world).rest_hand``, measured).
DEFAULT_REST = (1.222, -0.04, -0.256)
#: Objects on the partner's side stand at least this far apart (m).
MIN_SPACING_M = 0.08


@dataclass(frozen=True)
class TableTargets:
    """Candidate targets per target kind, as a recogniser is told them (world, m).

    Attributes
    ----------
    objects : dict of str to ndarray (3,)
        Objects the partner may reach for, by colour (their centres).
    trays : dict of str to ndarray (3,)
        Where an object put in each tray stands (centre of the object when placed).
    handover : dict of str to ndarray (3,)
        The object the robot holds out, by name (``"robot"``); empty if it holds none out.
    """

    objects: Mapping[str, np.ndarray] = field(default_factory=dict)
    trays: Mapping[str, np.ndarray] = field(default_factory=dict)
    handover: Mapping[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for kind in ("objects", "trays", "handover"):
            checked = {}
            for name, xyz in dict(getattr(self, kind)).items():
                try:
                    arr = np.asarray(xyz, dtype=float)
                except (TypeError, ValueError):
                    arr = np.full(0, np.nan)
                if arr.shape != (3,) or not np.all(np.isfinite(arr)):
                    raise InvalidParameterError(f"TableTargets.{kind}[{name!r}] must be 3 finite numbers (m), got {xyz!r}")
                checked[str(name)] = arr
            object.__setattr__(self, kind, checked)

    def of_kind(self, kind: str) -> dict[str, np.ndarray]:
        """Targets of ``kind`` (``"object"``, ``"tray"`` or ``"handover"``), by name."""
        table = {"object": self.objects, "tray": self.trays, "handover": self.handover}
        if kind not in table:
            raise InvalidParameterError(f"target kind must be one of {sorted(table)}, got {kind!r}")
        return dict(table[kind])

    def to_dict(self) -> dict:
        return {k: {n: v.tolist() for n, v in getattr(self, k).items()} for k in ("objects", "trays", "handover")}


@dataclass(frozen=True)
class PartnerTable:
    """One scene's geometry: objects on the partner's side, trays, the robot's handover point (world, m).

    Attributes
    ----------
    objects : dict of str to ndarray (3,)
        Object centres by colour (standing on the table).
    trays : dict of str to ndarray (3,)
        Placement points (object centre when put down) by tray name.
    handover : ndarray (3,)
        Centre of the object the robot holds out.
    """

    objects: dict[str, np.ndarray]
    trays: dict[str, np.ndarray]
    handover: np.ndarray

    @classmethod
    def sample(cls, seed: int | np.random.Generator, reachable: Callable[[np.ndarray], bool] | None = None,
               *, n_objects: int = 3) -> PartnerTable:
        """Draw a table: ``n_objects`` (1–3) objects on the partner's side, both trays, a handover point.

        ``reachable(palm_xyz) -> bool`` (e.g. :meth:`Human.reachable`) rejects points the
        partner's hand cannot reach (up to 200 draws each).
        """
        if not 1 <= n_objects <= 3:
            raise InvalidParameterError(f"n_objects must be 1..3, got {n_objects!r}")
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        ok = reachable or (lambda _xyz: True)

        def draw(lo: np.ndarray, hi: np.ndarray, palm: np.ndarray, apart: list[np.ndarray]) -> np.ndarray:
            for _ in range(200):
                xyz = rng.uniform(lo, hi)
                if all(np.linalg.norm(xyz[:2] - q[:2]) >= MIN_SPACING_M for q in apart) and ok(xyz + palm):
                    return xyz
            raise InvalidParameterError(f"no reachable point in the box {lo.tolist()}..{hi.tolist()}")

        colors = [OBJECT_COLORS[i] for i in rng.permutation(len(OBJECT_COLORS))[:n_objects]]
        objects: dict[str, np.ndarray] = {}
        lo, hi = np.array([FAR_X[0], FAR_Y[0], OBJECT_Z]), np.array([FAR_X[1], FAR_Y[1], OBJECT_Z])
        for color in colors:
            objects[color] = draw(lo, hi, PALM_FROM_OBJECT, list(objects.values()))
        trays = {name: draw(np.array([xr[0], yr[0], OBJECT_Z]), np.array([xr[1], yr[1], OBJECT_Z]),
                            PALM_FROM_OBJECT, [])
                 for name, (xr, yr) in TRAY_BOXES.items()}
        handover = draw(HANDOVER_BOX[0], HANDOVER_BOX[1], PALM_FROM_OBJECT, [])
        return cls(objects, trays, handover)

    def targets(self, *, holding: str | None = None, perceived: Mapping[str, np.ndarray] | None = None) -> TableTargets:
        """The candidate targets: objects on the table not in the hand, trays, the robot's point.

        ``perceived`` (colour -> centre) replaces the objects' positions by what the camera saw;
        a colour it does not list is not a candidate (unseen), one not on the table is ignored.
        """
        seen = self.objects if perceived is None else perceived
        objects = {c: np.asarray(v, float) for c, v in seen.items() if c != holding and c in self.objects}
        return TableTargets(objects=objects, trays=dict(self.trays), handover={NO_TARGET["offer"]: self.handover})


@dataclass(frozen=True, eq=False)
class PrimitiveMotion:
    """One primitive the partner performs: what, towards which target, and the hand's path.

    Attributes
    ----------
    primitive : str
        One of :data:`PRIMITIVES`.
    target : str
        The target's name (object colour, tray name, ``"robot"``, ``"none"``).
    target_xyz : ndarray (3,) or None
        The target's position (None for ``offer`` and ``idle``).
    holding : str or None
        Colour of the object carried during the motion (``place``, ``offer``).
    motion : HandMotion
        The palm's path (start, end, speed factor, pause).
    """

    primitive: str
    target: str
    target_xyz: np.ndarray | None
    holding: str | None
    motion: HandMotion

    def to_dict(self) -> dict:
        return {"primitive": self.primitive, "target": self.target, "holding": self.holding,
                "target_xyz": None if self.target_xyz is None else np.asarray(self.target_xyz).tolist(),
                "motion": self.motion.to_dict()}


def sample_primitive(
    seed: int | np.random.Generator,
    primitive: str,
    table: PartnerTable,
    rest: np.ndarray,
    *,
    reachable: Callable[[np.ndarray], bool] | None = None,
    speed_range: tuple[float, float] = SPEED_RANGE,
    delay_range: tuple[float, float] = (0.15, 0.6),
    start_jitter_m: float = 0.03,
) -> PrimitiveMotion:
    """A random instance of ``primitive`` at ``table``: target, start, curvature, speed, pause.

    Parameters
    ----------
    seed : int or numpy Generator
    primitive : str
        One of :data:`PRIMITIVES`.
    table : PartnerTable
    rest : array, shape (3,)
        The partner's palm at rest (m); ``reach``, ``take`` and ``idle`` start near it.
    reachable : callable, optional
        ``reachable(palm_xyz) -> bool``; an ``idle`` end point is redrawn until it holds.
    speed_range, delay_range : (float, float)
        Speed factor (within 0.6–1.6) and pause before moving (s).
    start_jitter_m : float
        Uniform jitter of the rest position (m).
    """
    if primitive not in PRIMITIVES:
        raise InvalidParameterError(f"primitive must be one of {PRIMITIVES}, got {primitive!r}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    rest = np.asarray(rest, dtype=float)
    colors = sorted(table.objects)
    holding, target_xyz = None, None
    if primitive in ("place", "offer"):
        holding = colors[int(rng.integers(len(colors)))]
        start = table.objects[holding] + PALM_FROM_OBJECT + [0.0, 0.0, 0.01]
    else:
        start = rest + rng.uniform(-start_jitter_m, start_jitter_m, 3)
    if primitive == "reach":
        target = colors[int(rng.integers(len(colors)))]
        target_xyz = table.objects[target]
        end = target_xyz + PALM_FROM_OBJECT
    elif primitive == "place":
        target = sorted(table.trays)[int(rng.integers(len(table.trays)))]
        target_xyz = table.trays[target]
        end = target_xyz + PALM_FROM_OBJECT + [0.0, 0.0, 0.01]
    elif primitive == "take":
        target, target_xyz = NO_TARGET["offer"], table.handover
        end = target_xyz + PALM_FROM_OBJECT + [0.0, 0.0, -0.02]
    elif primitive == "offer":
        target = NO_TARGET["offer"]
        end = rng.uniform(*HANDOVER_BOX)
    else:
        target = NO_TARGET["idle"]
        ok = reachable or (lambda _xyz: True)
        end = next((e for e in (rng.uniform(*IDLE_BOX) for _ in range(200)) if ok(e)), IDLE_BOX[1])
    d = end - start
    side = np.cross(d, [0.0, 0.0, 1.0])
    side = side / max(float(np.linalg.norm(side)), 1e-9)
    via = np.array([0.0, 0.0, rng.uniform(*LIFT_M[primitive])]) + side * rng.uniform(-0.04, 0.04)
    motion = HandMotion(start=start, target=end, speed_factor=float(rng.uniform(*speed_range)),
                        delay_s=float(rng.uniform(*delay_range)), via=via, nominal_s=NOMINAL_S[primitive])
    return PrimitiveMotion(primitive, target, None if target_xyz is None else np.array(target_xyz, float),
                           holding, motion)


__all__ = ["DEFAULT_REST", "NO_TARGET", "PRIMITIVES", "TARGET_KIND", "PartnerTable", "PrimitiveMotion", "TableTargets",
           "sample_primitive"]
