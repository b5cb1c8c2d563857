"""The four skills' behaviour: context from perception, the teacher's script, gate and physics judge.

Each skill starts and ends with the gripper near the ready pose (high, out of the chest
camera's view), so any skill can follow any other:

========  =========================================================  =======================
skill     the teacher's motion (and the skill's, learned)             context (conditioned)
========  =========================================================  =======================
pick      reach down onto the object, close, lift 12 cm, back home    object's 9 dims (camera)
                                                                      + φ, r of its grasp
place     carry to a free spot of a region, open, rise, back home     spot (3) + φ, r +
                                                                      hand start (3)
give      hold the object out at the handover point, wait until the   handover point (3) +
          partner's hand takes it (felt as a tug), open, rise, home   φ, r + hand start (3)
take      reach down onto the object in the partner's hand, close     object's 9 dims (camera)
          (the partner lets go), rise, back home                      + φ, r of its grasp
========  =========================================================  =======================

Judges read the physics only (contacts, positions, the partner's grasp), never the plan (give and
take end as every handover does: :meth:`kinesym.sim.exchange.HandoverKind.end_failure`); they
are the only readers of ground truth (:meth:`SkillKind.judge_start`, :meth:`SkillKind.judge`).
Everything a skill decides — its target, its gate, and the robot's belief of what it carries
(:meth:`SkillKind.finish`) — comes from the camera, the joints and the fingers' touch and force
(:mod:`kinesym.sim.touch`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from kinesym.errors import InvalidParameterError, KinesymError
from kinesym.sim.collab_scene import (
    HAND_X,
    HAND_Y,
    HAND_Z,
    NEAR_X,
    NEAR_Y,
    OBJECT_HEIGHT_M,
    OBJECT_SHAPES,
    Carry,
    CollabScene,
)
from kinesym.sim.contacts import hold_failure
from kinesym.sim.exchange import GIVE, TAKE
from kinesym.sim.touch import finger_touch, holds_something
from kinesym.sim.world import TABLE_TOP_Z
from kinesym.skills.motion import Grip, Move
from kinesym.skills.percepts import (
    check_color,
    free_spot,
    perceive_glove,
    perceive_object_pose,
    perceived_centroids,
)
from kinesym.skills.teaching import (
    DURATIONS,
    approach_move,
    demo_layout,
    design_point,
    home_move,
    vertical_move,
)
from kinesym.types import RGBDFrame

OBJECT_DIMS = ("obj_c_x", "obj_c_y", "obj_c_z", "obj_g1_x", "obj_g1_y", "obj_g1_z", "obj_g2_x", "obj_g2_y", "obj_g2_z")
HAND_DIMS = ("hand_x", "hand_y", "hand_z")
POLAR_DIMS = ("target_phi", "target_r")
#: Height of a placed object's base above the table when the gripper opens (m).
RELEASE_DROP_M = 0.012
#: An object whose perceived centroid is this close to the glove's stands on the partner's hand (m).
HELD_RADIUS_M = 0.16
#: Lift and rise after acting (m).
LIFT_M = 0.12



@dataclass(frozen=True, eq=False)
class Target:
    """What perception says a skill should act on.

    Attributes
    ----------
    context : ndarray, shape (c,)
        The values the ProMP is conditioned on.
    position : ndarray, shape (3,)
        Grasp-point target of the teacher (world, m).
    yaw : float
        Gripper yaw at the target (rad).
    color : str
        The object acted on (picked, placed, given or taken).
    region : str or None
        Where a place puts it (place only).
    grasp_height_m : float or None
        Perceived grasp point above the object's base (m; pick and take: what the robot then carries).
    rest_z : float or None
        The object's true centre height before the skill (world m; pick and take) — for the
        physics judge only, never an input of the motion (set by :meth:`SkillKind.judge_start`).
    t_start : float or None
        World time the motion started (s; give) — for the judge only.
    """

    context: np.ndarray
    position: np.ndarray
    yaw: float
    color: str
    region: str | None = None
    grasp_height_m: float | None = None
    rest_z: float | None = None
    t_start: float | None = None


class NotStarted(KinesymError):
    """A skill cannot start in this state (nothing held, target out of reach, not seen)."""


def polar_features(scene: CollabScene, target: np.ndarray) -> np.ndarray:
    """Azimuth φ (rad) and radius r (m) of a world target about the arm's first (vertical) joint axis
    (the robot spec's ``shoulder_xy``).

    The shoulder's yaw follows φ and the other joints mostly r, so these two perceived
    features make the joints far more linear in the context than Cartesian coordinates
    alone: on 12 pick demonstrations the ProMP's grasp-point error on new layouts fell
    from 7.8 mm median (12.8 max) with the 9 object dims to 4.8 mm (6.1 max).
    """
    d = np.asarray(target, float)[:2] - np.asarray(scene.world.spec.shoulder_xy, float)
    return np.array([np.arctan2(d[1], d[0]), np.hypot(d[0], d[1])])


def _hand_start(scene: CollabScene) -> np.ndarray:
    return scene.world.robot.grasp_pose()[0]


def _reach_act_rise(scene: CollabScene, target: Target, speed: float, rng: np.random.Generator,
                    *grips: Grip) -> list[Move | Grip]:
    """The teacher's script of every skill: approach the target, the gripper's ``grips`` there, rise
    :data:`LIFT_M` straight up, back home (durations scaled by ``speed``)."""
    a = approach_move(_hand_start(scene), target.position, target.yaw, speed, rng)
    up = target.position + np.array([0.0, 0.0, LIFT_M])
    return [a, *grips, vertical_move(target.position, LIFT_M, target.yaw, DURATIONS["lift"] * speed),
            home_move(scene, up, speed, rng)]


class SkillKind:
    """Base of the four behaviours; subclasses set ``name``, ``context_names`` and the hooks."""

    name = ""
    context_names: tuple[str, ...] = ()
    #: Whether the gripper is open when the skill starts (pick, take) or holds an object (place, give).
    start_open = True
    #: Longest wait at the gate (s) before the motion goes on without it.
    max_wait_s = 1.5

    def check_args(self, args: dict[str, Any]) -> dict[str, Any]:
        if args:
            raise InvalidParameterError(f"skill {self.name!r} takes no arguments, got {sorted(args)}")
        return {}

    def target(self, scene: CollabScene, frame: RGBDFrame, args: dict[str, Any]) -> Target:
        raise NotImplementedError

    def script(self, scene: CollabScene, target: Target, speed: float, rng: np.random.Generator) -> list[Move | Grip]:
        raise NotImplementedError

    def setup_demo(self, scene: CollabScene, seed: int, index: int, teach_pick) -> dict[str, Any]:
        """Build a scene for demonstration ``index``; returns the skill's arguments."""
        raise NotImplementedError

    def gate(self, scene: CollabScene, target: Target):
        return None

    def judge_start(self, scene: CollabScene, target: Target) -> Target:
        """``target`` with what the judge records before the motion (ground truth, judge-only fields)."""
        return target

    def judge(self, scene: CollabScene, target: Target, aborted: str) -> str:
        raise NotImplementedError

    def finish(self, scene: CollabScene, target: Target, reason: str) -> None:
        """Update the robot's belief of what it carries, from its own finger sensors (never ``reason``)."""


def _held_ok(scene: CollabScene, color: str, min_z: float) -> str:
    """``""`` if the robot holds ``color`` above ``min_z`` (world z, m) with both fingers within the robot
    spec's limits, else why not (:func:`~kinesym.sim.contacts.hold_failure`)."""
    robot = scene.world.robot
    return hold_failure(robot.spec, robot.finger_positions(), scene.finger_contacts(color),
                        height_m=float(scene.object_position(color)[2]), min_height_m=min_z,
                        moved_m=TABLE_TOP_Z + OBJECT_HEIGHT_M / 2 + 0.01, no_contact="slipped")


class Pick(SkillKind):
    """Reach, grasp and lift a perceived object standing on the table."""

    name = "pick"
    context_names = (*OBJECT_DIMS, *POLAR_DIMS)

    def check_args(self, args: dict[str, Any]) -> dict[str, Any]:
        if set(args) != {"color"}:
            raise InvalidParameterError(f"pick takes color=..., got {sorted(args)}")
        return {"color": check_color(args["color"])}

    def target(self, scene, frame, args):
        color = args["color"]
        scene.body(color)  # a colour the scene has no object of is bad input
        if scene.carry is not None:
            raise NotStarted("gripper not empty")
        o = perceive_object_pose(frame, color, robot=scene.spec)
        if not scene.in_reach(o.grasp_target[:2]) or o.centroid[2] > TABLE_TOP_Z + OBJECT_HEIGHT_M + 0.03:
            raise NotStarted("target out of reach")
        return Target(np.concatenate([o.state9, polar_features(scene, o.grasp_target)]), o.grasp_target, o.yaw,
                      color, grasp_height_m=float(o.grasp_target[2] - o.bottom_z))

    def judge_start(self, scene, target):
        return replace(target, rest_z=float(scene.object_position(target.color)[2]))

    def script(self, scene, target, speed, rng):
        return _reach_act_rise(scene, target, speed, rng, Grip(0.0, DURATIONS["close"] * speed))

    def setup_demo(self, scene, seed, index, teach_pick):
        xy = design_point(index, (NEAR_X[0] - 0.01, NEAR_Y[0] - 0.01), (NEAR_X[1] + 0.01, NEAR_Y[1] + 0.01))
        layout, color = demo_layout(seed, index, target_xy=xy, shape=OBJECT_SHAPES[index % len(OBJECT_SHAPES)])
        scene.reset(layout)
        return {"color": color}

    def judge(self, scene, target, aborted):
        return _held_ok(scene, target.color, target.rest_z + 0.05)

    def finish(self, scene, target, reason):
        _believe_held(scene, target)


class Place(SkillKind):
    """Carry the held object to a free spot of a named region and release it there."""

    name = "place"
    context_names = ("spot_x", "spot_y", "spot_z", *POLAR_DIMS, *HAND_DIMS)
    start_open = False

    def check_args(self, args):
        if "region" not in args or set(args) - {"region", "spot"}:
            raise InvalidParameterError(f"place takes region=... and an optional spot=(x, y), got {sorted(args)}")
        return dict(args)

    def target(self, scene, frame, args):
        region = scene.region(args["region"])
        if scene.carry is None:
            raise NotStarted("nothing held")
        if args.get("spot") is not None:
            spot = np.asarray(args["spot"], float)
            if spot.shape != (2,) or not region.contains(spot):
                raise InvalidParameterError(f"spot {args['spot']!r} is not an (x, y) inside {region.name}")
        else:
            others = perceived_centroids(frame, tuple(c for c in scene.colors if c != scene.carry.color))
            spot = free_spot(region, [c for c in others.values() if c[2] < TABLE_TOP_Z + OBJECT_HEIGHT_M + 0.03])
        pos = np.array([spot[0], spot[1], TABLE_TOP_Z + scene.carry.grasp_height_m + RELEASE_DROP_M])
        hand = _hand_start(scene)
        return Target(np.concatenate([pos, polar_features(scene, pos), hand]), pos, scene.world.ready_yaw,
                      scene.carry.color, region=region.name)

    def script(self, scene, target, speed, rng):
        return _reach_act_rise(scene, target, speed, rng,
                               Grip(scene.world.robot.finger_limit_m, DURATIONS["open"] * speed))

    def setup_demo(self, scene, seed, index, teach_pick):
        teach_pick(seed, None)
        name = scene.region_names[index % len(scene.region_names)]
        centre = np.asarray(scene.region(name).centre)
        spot = centre + design_point(index // len(scene.region_names), (-0.045, -0.045), (0.045, 0.045))
        return {"region": name, "spot": tuple(spot)}

    def judge(self, scene, target, aborted):
        color = target.color
        if any(scene.finger_contacts(color)):
            return "still held"
        where = scene.region_of(color)
        if where == target.region:
            return ""
        return f"landed in {where}" if where else "outside the region"

    def finish(self, scene, target, reason):
        _believe_released(scene)


class Give(SkillKind):
    """Hold the object out at the handover point; let go once the partner's hand has taken it (a tug):
    the :data:`~kinesym.sim.exchange.GIVE` exchange, cue and judge."""

    name = "give"
    context_names = ("handover_x", "handover_y", "handover_z", *POLAR_DIMS, *HAND_DIMS)
    start_open = False
    #: The partner notices, reaches (0.6–1.6x speed), closes and tugs: allow for a slow one.
    max_wait_s = 6.0

    def check_args(self, args):
        if set(args) - {"point"}:
            raise InvalidParameterError(f"give takes an optional point=(x, y, z), got {sorted(args)}")
        return dict(args)

    def target(self, scene, frame, args):
        if scene.carry is None:
            raise NotStarted("nothing held")
        point = np.asarray(args.get("point", scene.layout.hand), float)
        if point.shape != (3,) or not np.all(np.isfinite(point)):
            raise InvalidParameterError(f"give: point must be 3 finite numbers (m), got {args.get('point')!r}")
        hand = _hand_start(scene)
        return Target(np.concatenate([point, polar_features(scene, point), hand]), point, scene.world.ready_yaw,
                      scene.carry.color)

    def script(self, scene, target, speed, rng):
        return _reach_act_rise(scene, target, speed, rng, Grip(0.0, DURATIONS["wait"] * speed),
                               Grip(scene.world.robot.finger_limit_m, DURATIONS["open"] * speed))

    def setup_demo(self, scene, seed, index, teach_pick):
        teach_pick(seed, design_point(index, (HAND_X[0], HAND_Y[0], HAND_Z[0]), (HAND_X[1], HAND_Y[1], HAND_Z[1])))
        return {}

    def gate(self, scene, target):
        return GIVE.release_sense(scene.world.robot)

    def judge_start(self, scene, target):
        return replace(target, t_start=float(scene.partner.clock))

    def judge(self, scene, target, aborted):
        color = target.color
        # the partner may already have gone on with it (to its tray): its own log says it took it
        took = any(a.primitive == "take" and a.target == color and a.success and a.t_start >= target.t_start
                   for a in scene.partner.actions)
        return GIVE.end_failure(scene.world.robot, scene.partner.human, scene.body(color), received_earlier=took)

    def finish(self, scene, target, reason):
        _believe_released(scene)


class Take(SkillKind):
    """Reach the object held by the partner's hand and grasp it; the partner lets go (the
    :data:`~kinesym.sim.exchange.TAKE` exchange and judge)."""

    name = "take"
    context_names = (*OBJECT_DIMS, *POLAR_DIMS)

    def check_args(self, args):
        if set(args) - {"color"}:
            raise InvalidParameterError(f"take takes an optional color=..., got {sorted(args)}")
        return {"color": check_color(args["color"])} if "color" in args else {}

    def target(self, scene, frame, args):
        if scene.carry is not None:
            raise NotStarted("gripper not empty")
        if "color" in args:
            scene.body(args["color"])
        point = perceive_glove(frame)
        color = args.get("color") or self._offered(scene, frame, point)
        o = perceive_object_pose(frame, color, robot=scene.spec, table_z=None)
        if np.linalg.norm(o.centroid - point) > HELD_RADIUS_M:
            raise NotStarted(f"the {color} object is not in the hand")
        return Target(np.concatenate([o.state9, polar_features(scene, o.grasp_target)]), o.grasp_target, o.yaw,
                      color, grasp_height_m=float(o.grasp_target[2] - o.bottom_z))

    def judge_start(self, scene, target):
        return replace(target, rest_z=float(scene.object_position(target.color)[2]))

    @staticmethod
    def _offered(scene, frame, point) -> str:
        seen = perceived_centroids(frame, scene.colors)
        near = [(float(np.linalg.norm(c - point)), col) for col, c in seen.items()]
        near = [n for n in near if n[0] <= HELD_RADIUS_M]
        if not near:
            raise NotStarted("the hand holds nothing")
        return min(near)[1]

    def script(self, scene, target, speed, rng):
        return _reach_act_rise(scene, target, speed, rng, Grip(0.0, DURATIONS["close"] * speed))

    def setup_demo(self, scene, seed, index, teach_pick):
        hand = design_point(index, (HAND_X[0], HAND_Y[0], HAND_Z[0]), (HAND_X[1], HAND_Y[1], HAND_Z[1]))
        layout, color = demo_layout(seed, index, hand=hand, shape=OBJECT_SHAPES[index % len(OBJECT_SHAPES)])
        scene.reset(layout)
        scene.hold_out(color, hand)
        scene.step(24)
        return {"color": color}

    def judge(self, scene, target, aborted):
        rest = TABLE_TOP_Z + OBJECT_HEIGHT_M / 2
        return TAKE.end_failure(scene.world.robot, scene.partner.human, scene.body(target.color),
                                min_height_m=rest + 0.05, moved_m=rest + 0.01)

    def finish(self, scene, target, reason):
        _believe_held(scene, target)


def _believe_held(scene: CollabScene, target: Target) -> None:
    """The robot believes it carries the object it meant to grasp while its fingers feel one."""
    held = holds_something(scene.world.robot)
    scene.carry = Carry(target.color, target.grasp_height_m) if held else None


def _believe_released(scene: CollabScene) -> None:
    """The robot believes its gripper empty once its fingers feel nothing."""
    if not any(finger_touch(scene.world.robot)):
        scene.carry = None


KINDS: dict[str, SkillKind] = {k.name: k for k in (Pick(), Place(), Give(), Take())}
