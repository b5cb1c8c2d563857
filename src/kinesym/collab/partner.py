"""The partner's policy: what the person across the table does, on their own, seeded.

A :class:`PartnerPolicy` is ticked by the scene (:class:`~kinesym.sim.collab_partner.CollabPartner`)
and starts the partner's primitives (:mod:`kinesym.sim.partner_motion`). The robot's planner
never calls it: the robot can only *ask* (``request_<colour>``, heard through the partner's
inbox), and it can hold an object out. What follows is the partner's choice, by profile:

``helpful``
    works toward the same goal on its own side: an object whose tray is on the partner's side
    (``partner_tray``) goes there; takes what the robot holds out; when asked for an object it
    reaches and the robot does not, it passes it: stands it on a free spot in the robot's reach.
``busy``
    does unrelated motions of its own (waves to points beside the body, pauses). It answers a
    request — or an object held out — after 1–4 s, or not at all with probability 0.2.
``erratic``
    like ``helpful``, but about one placement in five goes wrong: into the wrong tray (a
    robot-side object into the partner's tray, or the partner's object onto the robot's side),
    or it takes the object back out of the tray afterwards.

The partner is a simulated person, so it sees the table as it is (it reads the simulator);
only the robot is restricted to its sensors. Requests and answers are logged
(:class:`RequestRecord`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from kinesym.errors import InvalidParameterError
from kinesym.sim.collab_layout import OBJECT_HEIGHT_M
from kinesym.sim.world import TABLE_TOP_Z

PROFILES = ("helpful", "busy", "erratic")
#: The partner reaches table points within this radius of its right shoulder's floor projection (m)
#: and not nearer the robot than :data:`MIN_X` (measured with the human model's IK at table height).
REACH_RADIUS_M = 0.62
MIN_X = 0.66
#: Where the partner stands a passed object for the robot (world x, y ranges, m): inside the middle of
#: the arm's demonstrated zone, whose far edge (x 0.69-0.72) the pick misses more often, and in the
#: person's reach (the hand sets it down from its far side, ~8 cm nearer the person; the object lands
#: 1-2 cm further towards the robot, dragged behind the hand).
PASS_X, PASS_Y = (0.64, 0.67), (-0.36, -0.17)
#: A spot the partner stands an object on keeps this far from every other object's centre (m).
FREE_M = 0.09
#: Where an erratic partner stands an object it took back out of a tray (world x, y ranges, m).
TAKE_BACK_X, TAKE_BACK_Y = (0.86, 0.98), (-0.32, -0.12)
#: The robot holds an object out when it is this high above the table (its bottom, m) within the partner's reach.
OFFER_MIN_LIFT_M = 0.10
#: ... and holds it still (slower than STILL_M_S, m/s) for STILL_S seconds: it is presented, not passing by.
STILL_M_S, STILL_S = 0.02, 0.2
#: busy: answer delay range (s) and probability of not answering at all.
BUSY_DELAY_S = (1.0, 4.0)
BUSY_IGNORE_P = 0.2
#: erratic: probability that a placement goes wrong.
ERRATIC_P = 0.2
#: The partner decides at most this often while idle (s).
DECIDE_EVERY_S = 0.25


@dataclass
class RequestRecord:
    """One request of the robot and the partner's answer.

    Attributes
    ----------
    color : str
    t_heard : float
        World time of the signal (s).
    answer : str
        ``"pending"``, ``"ignored"`` (busy chose not to), ``"passed"`` (stood in the robot's
        reach), ``"placed"`` (put in its tray on the partner's side), ``"unreachable"``
        (the partner cannot reach it) or ``"failed"``.
    t_answer : float or None
        When the partner started acting on it (s).
    """

    color: str
    t_heard: float
    answer: str = "pending"
    t_answer: float | None = None

    def to_dict(self, t0: float = 0.0) -> dict:
        """The report's row, times counted from ``t0`` (the episode's start, s)."""
        return {"color": self.color, "t_heard": round(self.t_heard - t0, 3), "answer": self.answer,
                "t_answer": None if self.t_answer is None else round(self.t_answer - t0, 3)}


def partner_reaches(xy: np.ndarray, shoulder_xy: np.ndarray) -> bool:
    """Whether a table point ``xy`` is within the partner's reach (see :data:`REACH_RADIUS_M`)."""
    xy = np.asarray(xy, float)[:2]
    return bool(xy[0] >= MIN_X and np.linalg.norm(xy - shoulder_xy) <= REACH_RADIUS_M)


class PartnerPolicy:
    """A seeded partner profile (module docstring).

    Parameters
    ----------
    profile : {"helpful", "busy", "erratic"}
    targets : dict of str to str
        The task's tray per object colour (the shared goal).
    seed : int
    """

    def __init__(self, profile: str, targets: dict[str, str], seed: int = 0) -> None:
        if profile not in PROFILES:
            raise InvalidParameterError(f"partner must be one of {', '.join(PROFILES)}, got {profile!r}")
        self.name = profile
        self.targets = dict(targets)
        self.reset(seed)

    def reset(self, seed: int) -> None:
        """A new episode: fresh random stream and empty logs."""
        self.rng = np.random.default_rng([int(seed), 23, PROFILES.index(self.name)])
        self.requests: list[RequestRecord] = []
        self._due: dict[int, float] = {}  # request index -> time to act on it
        self._dest: tuple[str, str, np.ndarray] | None = None  # (kind, tray or "", spot) of the held object
        self._take_back: str | None = None
        self._offers: dict[int, float | None] = {}  # body -> when to take it (None = never)
        self._next_decision = 0.0
        self._still_since: dict[int, float] = {}

    # --- the partner's view of the table (a person sees it) ----------------------------

    @staticmethod
    def _pos(scene, body: int) -> np.ndarray:
        return np.array(p.getBasePositionAndOrientation(body, physicsClientId=scene.world.client)[0])

    def _on_table(self, scene, body: int) -> bool:
        return bool(self._pos(scene, body)[2] < TABLE_TOP_Z + OBJECT_HEIGHT_M)

    def _in_tray(self, scene, body: int, tray: str) -> bool:
        region = {**scene.regions, **scene.partner_regions}.get(tray)
        return region is not None and self._on_table(scene, body) and region.contains(self._pos(scene, body)[:2])

    def _held_out_by_robot(self, scene, partner, t: float) -> int | None:
        """An object the robot holds still, high over the table, where the partner can take it."""
        robot = scene.world.robot
        for c in scene.colors:
            body = scene.body(c)
            pos = self._pos(scene, body)
            speed = float(np.linalg.norm(p.getBaseVelocity(body, physicsClientId=scene.world.client)[0]))
            links = {cp[3] for cp in p.getContactPoints(bodyA=robot.body, bodyB=body, physicsClientId=scene.world.client)}
            left, right = robot.finger_link_sets
            if pos[2] < TABLE_TOP_Z + OBJECT_HEIGHT_M / 2 + OFFER_MIN_LIFT_M or speed > STILL_M_S \
                    or not (links & left and links & right):
                self._still_since.pop(body, None)
                continue
            since = self._still_since.setdefault(body, t)
            if t - since >= STILL_S and partner.human.reachable(partner.arm.side_point(body), tol_m=0.02):
                return body
        return None

    @staticmethod
    def _shoulder(partner) -> np.ndarray:
        return np.array([partner.human.position[0], partner.human.rest_hand[1]])

    def _free_spot(self, scene, x_range, y_range, exclude: int | None) -> np.ndarray:
        """A random spot in the ranges at least :data:`FREE_M` from every other object; when none
        is, the candidate farthest from them (never a spot on top of a neighbour)."""
        others = [self._pos(scene, scene.body(c))[:2] for c in scene.colors if scene.body(c) != exclude]
        best, clearance = np.array([np.mean(x_range), np.mean(y_range)]), -1.0
        for _ in range(100):
            cand = np.array([self.rng.uniform(*x_range), self.rng.uniform(*y_range)])
            gap = min((float(np.linalg.norm(cand - o)) for o in others), default=np.inf)
            if gap >= FREE_M:
                return cand
            if gap > clearance:
                best, clearance = cand, gap
        return best

    def _tray_spot(self, scene, tray: str, exclude: int | None) -> np.ndarray:
        r = {**scene.regions, **scene.partner_regions}[tray]
        half = np.asarray(r.extent) / 2 - 0.035
        return self._free_spot(scene, (r.centre[0] - half[0], r.centre[0] + half[0]),
                               (r.centre[1] - half[1], r.centre[1] + half[1]), exclude)

    # --- deciding ----------------------------------------------------------------------

    def tick(self, scene, partner, t: float) -> None:
        """Hear new signals; when the arm is free, choose and start the next primitive."""
        for sig in partner.inbox:
            self._hear(sig, t)
        partner.inbox.clear()
        if partner.arm.busy or t < self._next_decision:
            return
        self._next_decision = t + DECIDE_EVERY_S
        self._decide(scene, partner, t)

    def _hear(self, sig, t: float) -> None:
        if sig.kind != "request":
            return
        rec = RequestRecord(sig.color, sig.t)
        self.requests.append(rec)
        delay = self._answer_delay()
        if delay is None:
            rec.answer = "ignored"
        else:
            self._due[len(self.requests) - 1] = t + delay

    def _answer_delay(self) -> float | None:
        if self.name != "busy":
            return 0.0
        if self.rng.random() < BUSY_IGNORE_P:
            return None
        return float(self.rng.uniform(*BUSY_DELAY_S))

    def _decide(self, scene, partner, t: float) -> None:
        arm, human = partner.arm, partner.human
        if partner.offering:  # holding an object out for the robot: the hand stays until the robot takes it
            return
        if human.holding is not None:
            self._put_down(scene, partner)
            return
        offered = self._held_out_by_robot(scene, partner, t)
        if offered is not None:
            if offered not in self._offers:
                delay = self._answer_delay()
                self._offers[offered] = None if delay is None else t + delay
            due = self._offers[offered]
            if due is not None and t >= due:
                color = next(c for c in scene.colors if scene.body(c) == offered)
                self._dest = self._destination(scene, color, offered)
                robot = scene.world.robot
                arm.start("take", color, arm.take(offered, lambda: not all(_finger_touch(scene, robot, offered)), 3.0))
                return
        else:
            self._offers.clear()
        for i, due in sorted(self._due.items()):
            if t >= due:
                del self._due[i]
                if self._answer(scene, partner, self.requests[i], t):
                    return
        if self._take_back is not None:
            body = scene.body(self._take_back)
            self._take_back = None
            if partner_reaches(self._pos(scene, body), self._shoulder(partner)):
                spot = self._free_spot(scene, TAKE_BACK_X, TAKE_BACK_Y, body)
                self._dest = ("spot", "", spot)
                arm.start("reach", self._color(scene, body), arm.reach(body))
                return
        if self.name != "busy":
            for color, tray in self.targets.items():
                if color not in scene.colors:
                    continue
                body = scene.body(color)
                if tray in scene.partner_regions and not self._in_tray(scene, body, tray) and self._on_table(scene, body) \
                        and partner_reaches(self._pos(scene, body), self._shoulder(partner)):
                    self._dest = self._destination(scene, color, body)
                    arm.start("reach", color, arm.reach(body))
                    return
        self._idle(scene, partner)

    def _answer(self, scene, partner, rec: RequestRecord, t: float) -> bool:
        if rec.color not in scene.colors:
            rec.answer = "failed"
            return False
        body = scene.body(rec.color)
        pos = self._pos(scene, body)
        if not (self._on_table(scene, body) and partner_reaches(pos, self._shoulder(partner))):
            rec.answer = "unreachable"
            return False
        rec.t_answer = t
        self._dest = self._destination(scene, rec.color, body)
        rec.answer = "placed" if self._dest[0] == "tray" and self._dest[1] in scene.partner_regions else "passed"
        partner.arm.start("reach", rec.color, partner.arm.reach(body))
        return True

    def _destination(self, scene, color: str, body: int) -> tuple[str, str, np.ndarray]:
        """Where the partner means to put ``color``: its tray if on the partner's side, else the robot's reach."""
        tray = self.targets.get(color, "")
        mine = tray in scene.partner_regions
        wrong = self.name == "erratic" and self.rng.random() < ERRATIC_P
        if wrong and self.rng.random() < 0.5:
            self._take_back = color if mine else None
            wrong = not mine
        if wrong:
            mine = not mine
            tray = next(iter(scene.partner_regions)) if mine else ""
        if mine:
            return ("tray", tray, self._tray_spot(scene, tray, body))
        return ("pass", "", self._free_spot(scene, PASS_X, PASS_Y, body))

    def _put_down(self, scene, partner) -> None:
        body = partner.human.holding
        color = self._color(scene, body)
        if self._dest is None:
            self._dest = self._destination(scene, color, body)
        kind, tray, spot = self._dest
        self._dest = None
        partner.arm.start("place", tray or ("robot" if kind == "pass" else "table"),
                          partner.arm.place(spot, TABLE_TOP_Z, OBJECT_HEIGHT_M / 2))

    def _idle(self, scene, partner) -> None:
        arm = partner.arm
        if self.name == "busy":
            side = np.array([partner.human.position[0] - 0.05, partner.human.rest_hand[1], 0.0])
            wave = side + np.array([self.rng.uniform(-0.05, 0.05), self.rng.uniform(0.05, 0.3), self.rng.uniform(0.05, 0.4)])
            arm.start("idle", "", arm.idle(float(self.rng.uniform(0.2, 1.0)), wave_to=wave))
        elif np.linalg.norm(partner.human.hand_position() - arm.rest) > 0.03:
            arm.start("rest", "", arm.go_rest())

    @staticmethod
    def _color(scene, body: int) -> str:
        return next((c for c in scene.colors if scene.body(c) == body), "")


def _finger_touch(scene, robot, body: int) -> tuple[bool, bool]:
    """What the person feels: whether each of the robot's fingers still touches the object."""
    links = {cp[3] for cp in p.getContactPoints(bodyA=robot.body, bodyB=body, physicsClientId=scene.world.client)}
    left, right = robot.finger_link_sets
    return bool(links & left), bool(links & right)


__all__ = ["PROFILES", "PartnerPolicy", "RequestRecord", "partner_reaches"]
