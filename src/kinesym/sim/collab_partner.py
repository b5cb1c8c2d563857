"""The human partner at the collaborative table: the body, its primitives, what it hears, and the judge's record.

:class:`CollabPartner` is one :class:`~kinesym.sim.human.Human` standing across the table
from the robot (its default stance), whose right arm runs the primitives of
:class:`~kinesym.sim.partner_motion.PartnerArm`. What the partner *does* is decided by a
policy object set from outside (the collaborative layer; :class:`PartnerPolicy`), ticked by
the scene at :data:`POLICY_HZ`; the robot's planner never calls it. The robot can only
*signal* (:meth:`CollabPartner.hear`, a stand-in for a gesture or a word); the policy reads its
inbox and chooses what follows.

:class:`ContactRecord` is the judge's side: every physics step it counts the PyBullet contact
points between a robot link and a partner link, and marks the steps of an *exchange* (an
object touched by the glove and a robot finger at once, :data:`EXCHANGE_MARGIN_S` either side);
at :data:`DISTANCE_HZ` it measures the smallest robot–partner distance. Only judges read it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pybullet as p

from kinesym.sim.human import Human
from kinesym.sim.partner_motion import PartnerAction, PartnerArm
from kinesym.sim.world import World

#: How often the partner's policy decides (Hz of simulated time).
POLICY_HZ = 30.0
#: Robot–partner distance sampling rate (Hz) and range (m; farther reads as this).
DISTANCE_HZ = 15.0
DISTANCE_RANGE_M = 0.5
#: Holding an object out, the partner lets go once the robot's two fingers have squeezed it this long (s).
LET_GO_AFTER_S = 0.15
#: Contacts within this time of a shared touch of an object belong to that exchange (s).
EXCHANGE_MARGIN_S = 0.5


@dataclass(frozen=True)
class Signal:
    """A signal the robot gives the partner (``kind`` ``"request"``, about object ``color``) at time ``t``."""

    kind: str
    color: str
    t: float


class PartnerPolicy(Protocol):
    """What decides the partner's primitives (the collaborative layer's ``helpful``/``busy``/``erratic``)."""

    name: str

    def tick(self, scene: object, partner: CollabPartner, t: float) -> None: ...


@dataclass
class ContactRecord:
    """Robot–partner contacts and distance over one episode (judge side).

    Attributes
    ----------
    contact_steps : list of (float, int)
        (time, number of contact points) of every step with at least one.
    shared_s : list of float
        Times at which some object touched both the glove and a robot finger.
    min_distance_m : float
        Smallest robot–partner distance sampled (capped at :data:`DISTANCE_RANGE_M`).
    """

    contact_steps: list[tuple[float, int]] = field(default_factory=list)
    shared_s: list[float] = field(default_factory=list)
    min_distance_m: float = DISTANCE_RANGE_M

    def outside_exchange(self) -> int:
        """Contact points at steps farther than :data:`EXCHANGE_MARGIN_S` from every shared touch."""
        shared = np.asarray(self.shared_s, float)
        total = 0
        for t, n in self.contact_steps:
            if shared.size == 0 or np.min(np.abs(shared - t)) > EXCHANGE_MARGIN_S:
                total += n
        return int(total)


class CollabPartner:
    """The partner: a :class:`Human` at its default stance, its arm, its inbox and the contact record.

    Parameters
    ----------
    world : World
    seed : int
        Seeds the arm's speed factors, pauses and paths.
    """

    def __init__(self, world: World, seed: int = 0) -> None:
        self.world = world
        self.human = Human(world)
        self.policy: PartnerPolicy | None = None
        self.reset(seed)

    def reset(self, seed: int) -> None:
        """Arm at rest, nothing held, empty inbox and record (a new episode)."""
        self.human.reset_pose()
        #: The partner's clock counts from the episode's start (s): the report's times are on it.
        self.t0 = 0.0
        self.arm = PartnerArm(self.human, self.world.dt, np.random.default_rng([int(seed), 17]))
        self.arm.t = 0.0
        self.human.set_hand(self.arm.rest, tol_m=0.01)
        self.inbox: list[Signal] = []
        self.heard: list[Signal] = []
        self.record = ContactRecord()
        #: Whether the partner holds an object out for the robot (then it lets go when squeezed).
        self.offering = False
        self._squeezed_s = 0.0
        self._steps = 0
        if self.policy is not None and hasattr(self.policy, "reset"):
            self.policy.reset(seed)

    @property
    def actions(self) -> list[PartnerAction]:
        return self.arm.actions

    def hear(self, kind: str, color: str, t: float) -> Signal:
        """The robot signals ``kind`` about ``color`` (the partner's policy decides what follows)."""
        sig = Signal(kind, color, float(t))
        self.inbox.append(sig)
        self.heard.append(sig)
        return sig

    @property
    def clock(self) -> float:
        """Simulated seconds since the episode's start, counted in whole physics steps.

        The same in a fresh world and in one that ran other episodes before (a float sum of the
        world's time would not be), so the partner decides the same whatever ran before.
        """
        return self._steps * self.world.dt

    def step(self, scene: object, object_bodies: list[int]) -> None:
        """After a physics step: policy (at :data:`POLICY_HZ`), arm, and the judge's record, on :attr:`clock`."""
        self._steps += 1
        t = self.clock
        self.arm.t = t
        every = max(1, int(round(1.0 / (POLICY_HZ * self.world.dt))))
        if self.policy is not None and self._steps % every == 0:
            self.policy.tick(scene, self, t)
        self.arm.update(t)
        self._let_go_when_squeezed()
        self._observe(t, object_bodies)

    def squeezed(self) -> bool:
        """What the person feels: both of the robot's fingers on the object in the hand."""
        held, robot = self.human.holding, self.world.robot
        if held is None:
            return False
        links = {cp[3] for cp in p.getContactPoints(bodyA=robot.body, bodyB=held, physicsClientId=self.world.client)}
        left, right = robot.finger_link_sets
        return bool(links & left and links & right)

    def _let_go_when_squeezed(self) -> None:
        if not self.offering or self.human.holding is None:
            self._squeezed_s = 0.0
            return
        self._squeezed_s = self._squeezed_s + self.world.dt if self.squeezed() else 0.0
        if self._squeezed_s >= LET_GO_AFTER_S:
            self.human.release()
            self.offering, self._squeezed_s = False, 0.0

    def _observe(self, t: float, object_bodies: list[int]) -> None:
        c, robot, body = self.world.client, self.world.robot.body, self.human.body
        n = len(p.getContactPoints(robot, body, physicsClientId=c))
        if n:
            self.record.contact_steps.append((t, n))
        held = self.human.holding
        if held is not None and held in object_bodies:
            fingers = {cp[3] for cp in p.getContactPoints(bodyA=robot, bodyB=held, physicsClientId=c)}
            if fingers & set(self.world.robot.finger_links):
                self.record.shared_s.append(t)
        every = max(1, int(round(1.0 / (DISTANCE_HZ * self.world.dt))))
        if self._steps % every == 0:
            self.record.min_distance_m = min(self.record.min_distance_m,
                                             self.human.min_distance(robot, max_m=DISTANCE_RANGE_M))
