"""One handover system: an object passing between the robot's gripper and the person's hand.

A :class:`HandoverKind` is one direction of the exchange and everything that depends on it:

* where the object sits at the meeting point relative to the palm
  (:attr:`HandoverKind.palm_to_object`: beside the glove when the robot gives, on it when the
  person gives) and how it is first put in the giver's hand (:meth:`HandoverKind.hold_in_giver`);
* the robot's approach path (:meth:`HandoverKind.approach_path`);
* the exchange as it happens, step by step (:meth:`HandoverKind.exchange` returns the
  per-episode :class:`Exchange`): the person reaches in, closes on the object and tugs, and the
  robot opens on the felt tug (:class:`Give`); the robot closes when in place and the person lets
  go once both fingers touch (:class:`Take`);
* the one judge of how an exchange ended (:meth:`HandoverKind.end_failure`).

:data:`GIVE` and :data:`TAKE` are the two kinds; the handover scene
(:class:`~kinesym.sim.handover_sim.HandoverScene`), its judge
(:mod:`~kinesym.sim.handover_judge`) and the collaborative table's give and take skills
(:mod:`kinesym.skills.kinds`) all go through them. The kinds' names (``"give"``, ``"take"``:
the robot's verb) are the keys of models, reports and CLI flags.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar, Protocol

import numpy as np
import pybullet as p

from kinesym.errors import InvalidParameterError
from kinesym.sim.contacts import finger_contacts, fingers_within_limits, hold_failure
from kinesym.sim.human import TOUCH_M, Human
from kinesym.sim.min_jerk import min_jerk
from kinesym.sim.touch import TugSense
from kinesym.sim.world import ObjectSpec

if TYPE_CHECKING:
    from kinesym.sim.robot import Robot

#: Height above the goal from which a take comes straight down onto the object (m).
APPROACH_M = 0.05
#: Bisection range for the object's offset from the palm at the meeting point (m).
_PROBE_RANGE_M = 0.25
#: The probe counts as touching the glove closer than this (m).
_PROBE_TOUCH_M = 0.002


class ExchangeScene(Protocol):
    """What an :class:`Exchange` needs of the scene it runs in (the handover scene)."""

    robot: Robot
    human: Human
    body: int | None

    def reach_in(self, t: float) -> None: ...

    def tug(self, since_s: float) -> None: ...


class ExchangeController(Protocol):
    """The part of a handover controller an exchange asks: whether the arm is in place."""

    def in_place(self, t: float) -> bool: ...


class Exchange:
    """One exchange as it happens (its kind's protocol, with the episode's state).

    The scene calls :meth:`person_acts` every other physics step once the hand has arrived,
    and :meth:`robot_acts` every step until it returns the exchange time.
    """

    def __init__(self, scene: ExchangeScene) -> None:
        self.scene = scene
        #: When the person's hand closed on the object (s; give) and the gripper closed (s; take).
        self.hand_closed_s: float | None = None
        self.close_s: float | None = None

    def person_acts(self, t: float, exchanged: bool) -> None:
        """The person's own part after the hand arrived (nothing by default)."""

    def robot_acts(self, t: float, step: int, controller: ExchangeController) -> float | None:
        """The exchange time once the object changed hands at ``t``, else None."""
        raise NotImplementedError


class HandoverKind:
    """One direction of a handover (module docstring); subclasses :class:`Give` and :class:`Take`."""

    name: ClassVar[str] = ""
    #: Whether the robot holds the object at the start.
    robot_gives: ClassVar[bool] = False
    #: Unit vector (world) from the palm to the object's centre where the two meet.
    palm_to_object: ClassVar[tuple[float, float, float]] = (0.0, 0.0, 1.0)

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"

    def meeting_centre(self, human: Human, probe: int, palm: np.ndarray) -> np.ndarray:
        """The object's centre (3,) just touching the glove along :attr:`palm_to_object`, the palm at
        ``palm`` (bisection on the glove–``probe`` distance; the probe body is moved, not restored)."""
        axis, c = np.asarray(self.palm_to_object, float), human.client
        _, orn = p.getBasePositionAndOrientation(probe, physicsClientId=c)
        lo, hi = 0.0, _PROBE_RANGE_M
        for _ in range(18):
            mid = 0.5 * (lo + hi)
            p.resetBasePositionAndOrientation(probe, (palm + mid * axis).tolist(), orn, physicsClientId=c)
            lo, hi = (mid, hi) if human.distance_to(probe) < _PROBE_TOUCH_M else (lo, mid)
        return np.asarray(palm, float) + hi * axis

    def hold_in_giver(self, robot: Robot, human: Human, body: int, shape: ObjectSpec, grip_below_top_m: float) -> None:
        """Put ``body``, an upright cylinder of ``shape``, in the giver's hand (the robot's: its top
        ``grip_below_top_m`` above the grasp point; the person's: standing on the palm)."""
        raise NotImplementedError

    def approach_path(self, start: np.ndarray, goal: np.ndarray, n: int, *, lift_m: float = 0.04) -> np.ndarray:
        """The robot's grasp-point path (n, 3) from ``start`` to ``goal``, timed by minimum jerk."""
        raise NotImplementedError

    def exchange(self, scene: ExchangeScene) -> Exchange:
        """The per-episode protocol of this kind in ``scene``."""
        raise NotImplementedError

    def end_failure(self, robot: Robot, human: Human, body: int, *, min_height_m: float | None = None,
                    moved_m: float = 0.0, received_earlier: bool = False) -> str:
        """Why the exchange of ``body`` did not end with the receiver holding it and the giver free of it;
        ``""`` when it did. The one judge of a handover's end (physics only: contacts, constraints).

        Parameters
        ----------
        robot, human : the two partners.
        body : int
            The object handed over.
        min_height_m, moved_m : float, optional
            When the robot receives: the least world height of a hold and the height above which
            the object counts as raised (:func:`~kinesym.sim.contacts.hold_failure`).
        received_earlier : bool
            When the person receives: they took it during the exchange and have since moved on
            with it (their own action log says so), so it need not be in the hand now.
        """
        raise NotImplementedError


class _GiveExchange(Exchange):
    def __init__(self, scene: ExchangeScene) -> None:
        super().__init__(scene)
        self.tug = TugSense(scene.robot)
        self.tug_t0: float | None = None

    def person_acts(self, t: float, exchanged: bool) -> None:
        if self.scene.human.holding is None:
            self.scene.reach_in(t)
        elif not exchanged:
            self.tug_t0 = t if self.tug_t0 is None else self.tug_t0
            self.scene.tug(t - self.tug_t0)

    def robot_acts(self, t: float, step: int, controller: ExchangeController) -> float | None:
        human, robot = self.scene.human, self.scene.robot
        if human.holding is None and human.grasp(self.scene.body):
            self.hand_closed_s = t
        # the robot opens when its fingers feel the pull (never on the person's grasp itself)
        if step % 4 == 0 and self.tug():
            robot.command_gripper(robot.finger_limit_m)
            return t
        return None


class Give(HandoverKind):
    """The robot gives: it holds the object out beside the palm and opens on the person's tug."""

    name = "give"
    robot_gives = True
    palm_to_object = (-1.0, 0.0, 0.0)

    def release_sense(self, robot: Robot) -> TugSense:
        """The robot's cue to let go: the held object pulled (:class:`~kinesym.sim.touch.TugSense`)."""
        return TugSense(robot)

    def hold_in_giver(self, robot, human, body, shape, grip_below_top_m):
        grip, _ = robot.grasp_pose()
        centre = grip - np.array([0.0, 0.0, shape.length / 2 - grip_below_top_m])
        p.resetBasePositionAndOrientation(body, centre.tolist(), [0, 0, 0, 1], physicsClientId=robot.client)
        robot.reset_gripper(shape.size[0] + 0.002)
        robot.command_gripper(0.0)

    def approach_path(self, start, goal, n, *, lift_m=0.04):
        # a quadratic Bézier bowed lift_m upward
        s = min_jerk(np.linspace(0.0, 1.0, n))[:, None]
        ctrl = 0.5 * (start + goal) + np.array([0.0, 0.0, lift_m])
        return (1 - s) ** 2 * start + 2 * (1 - s) * s * ctrl + s**2 * goal

    def exchange(self, scene):
        return _GiveExchange(scene)

    def end_failure(self, robot, human, body, *, min_height_m=None, moved_m=0.0, received_earlier=False):
        left, right = finger_contacts(robot, body)
        in_hand = human.holding == body and human.distance_to(body, max_m=0.05) <= TOUCH_M
        if not (in_hand or (received_earlier and human.holding != body)):
            return "human does not hold the object at the end"
        if left or right:
            return "robot did not let go"
        return ""


class _TakeExchange(Exchange):
    def robot_acts(self, t: float, step: int, controller: ExchangeController) -> float | None:
        robot, human = self.scene.robot, self.scene.human
        if self.close_s is None and controller.in_place(t):
            robot.command_gripper(0.0)
            self.close_s = t
        if self.close_s is not None and t - self.close_s > 0.15 and all(finger_contacts(robot, self.scene.body)):
            human.release()
            return t
        return None


class Take(HandoverKind):
    """The robot takes: the person holds the object standing on the palm; the robot comes down onto it,
    closes, and the person lets go once both fingers touch it."""

    name = "take"
    robot_gives = False
    palm_to_object = (0.0, 0.0, 1.0)

    def hold_in_giver(self, robot, human, body, shape, grip_below_top_m):
        robot.reset_gripper()
        p.resetBasePositionAndOrientation(body, (human.hand_position() + [0, 0, 0.1]).tolist(), [0, 0, 0, 1],
                                          physicsClientId=robot.client)
        human.attach(body)

    def approach_path(self, start, goal, n, *, lift_m=0.04):
        # the Bézier to a point APPROACH_M above the goal for the first 80 % of the arc, then straight down
        s = min_jerk(np.linspace(0.0, 1.0, n))[:, None]
        pre = goal + np.array([0.0, 0.0, APPROACH_M])
        ctrl = 0.5 * (start + pre) + np.array([0.0, 0.0, lift_m])
        u = np.clip(s / 0.8, 0.0, 1.0)
        bez = (1 - u) ** 2 * start + 2 * (1 - u) * u * ctrl + u**2 * pre
        down = np.clip((s - 0.8) / 0.2, 0.0, 1.0)
        return bez + down * (goal - pre)

    def exchange(self, scene):
        return _TakeExchange(scene)

    def end_failure(self, robot, human, body, *, min_height_m=None, moved_m=0.0, received_earlier=False):
        contacts = finger_contacts(robot, body)
        if min_height_m is not None:
            height = float(p.getBasePositionAndOrientation(body, physicsClientId=robot.client)[0][2])
            reason = hold_failure(robot.spec, robot.finger_positions(), contacts, height_m=height,
                                  min_height_m=min_height_m, moved_m=moved_m, no_contact="robot lost the object")
            if reason:
                return reason
        elif not all(contacts):
            return "robot does not hold the object at the end" if any(contacts) else "robot lost the object"
        elif not fingers_within_limits(robot.spec, robot.finger_positions()):
            return "finger past limit"
        if human.holding is not None or human.distance_to(body, max_m=0.05) <= 0.0:
            return "human did not let go"
        return ""


GIVE, TAKE = Give(), Take()
#: The kinds by name.
HANDOVER_KINDS: dict[str, HandoverKind] = {k.name: k for k in (GIVE, TAKE)}
#: Their names, give first (the order of models, reports and seeds).
DIRECTIONS = tuple(HANDOVER_KINDS)


def handover_kind(kind: str | HandoverKind) -> HandoverKind:
    """The :class:`HandoverKind` named ``kind`` (``"give"`` or ``"take"``), or ``kind`` itself."""
    if isinstance(kind, HandoverKind):
        return kind
    if kind not in HANDOVER_KINDS:
        raise InvalidParameterError(f"direction must be one of {DIRECTIONS}, got {kind!r}")
    return HANDOVER_KINDS[kind]

