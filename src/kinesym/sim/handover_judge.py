"""The physics judge of a handover and its fluency metrics (Hoffman, IEEE THMS 49(3), 2019).

Success needs all of:

* the exchange happened within the time limit (``exchange_s`` set);
* the object ends *held by the receiver* and *released by the giver*
  (:meth:`~kinesym.sim.exchange.HandoverKind.end_failure`, the judge of every exchange's end: for
  ``give`` the human's grasp constraint exists, the glove touches the object and no finger does;
  for ``take`` both fingers touch it within their joint limits, no human constraint remains and
  the glove no longer touches it);
* it was never dropped: its bottom never went below the table top, and at no sample was it
  free — neither both fingers on it nor the human's constraint — for more than
  :data:`FREE_FALL_S`;
* the robot never touched the human's body (objects are separate bodies, so contact
  *through* the object does not count).

Fluency (objective metrics of Hoffman 2019, §IV): *human idle time* — the hand waits at the
handover point from its arrival until the exchange; *robot idle time* — the arm is still
(commanded joint speed below :data:`IDLE_RAD_S`) between the human's onset and the moment
the exchange action starts; *handover time* — onset to exchange.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pybullet as p

from kinesym.sim.contacts import finger_contacts
from kinesym.sim.exchange import HandoverKind
from kinesym.sim.hand_motion import HandMotion
from kinesym.sim.human import Human
from kinesym.sim.world import TABLE_TOP_Z, World

#: Longest time the object may be held by nobody (s) before it counts as free-falling.
FREE_FALL_S = 0.1
#: Commanded joint speed below which the arm counts as idle (rad/s).
IDLE_RAD_S = 0.02
#: Robot–human distances are measured up to this range (m); farther reads as this value.
DISTANCE_RANGE_M = 0.3


@dataclass(frozen=True)
class Sample:
    """One physics sample of a handover episode.

    Attributes
    ----------
    t : float
        Episode time (s).
    z : float
        The object's centre height (world m).
    by_robot, by_human : bool
        Both fingers touch the object; the human's grasp constraint holds it.
    contacts : int
        Contact points between the robot and the human's body.
    distance_m : float
        Smallest robot–human distance (m; ``inf`` when not measured, capped at
        :data:`DISTANCE_RANGE_M`).
    """

    t: float
    z: float
    by_robot: bool
    by_human: bool
    contacts: int
    distance_m: float


@dataclass
class EpisodeLog:
    """Everything recorded during one episode, then the judgement.

    Times are seconds on the episode clock (0 = the human's motion clock starts).
    """

    direction: str
    motion: HandMotion
    frames: list[tuple[float, np.ndarray | None]] = field(default_factory=list)
    images: list[tuple[float, np.ndarray]] = field(default_factory=list)
    #: Third-person frames (t, rgb) when recorded (:mod:`kinesym.sim.third_person`).
    views: list[tuple[float, np.ndarray]] = field(default_factory=list)
    robot_speed: list[tuple[float, float]] = field(default_factory=list)
    samples: list[Sample] = field(default_factory=list)
    hand_closed_s: float | None = None
    close_s: float | None = None
    exchange_s: float | None = None
    end_s: float = 0.0
    success: bool = False
    reason: str = ""
    handover_s: float | None = None
    human_idle_s: float | None = None
    robot_idle_s: float | None = None
    min_human_distance_m: float = float("inf")
    extra: dict[str, Any] = field(default_factory=dict)

    def sample(self, world: World, robot: Any, human: Human, body: int, t: float, *, distance: bool = True) -> None:
        """Record object height, who holds it, robot–human contacts and (if ``distance``) their distance."""
        z = float(p.getBasePositionAndOrientation(body, physicsClientId=world.client)[0][2])
        by_robot = all(finger_contacts(world.robot, body))
        by_human = human.holding == body
        contacts = human.contacts_with(robot.body)
        dist = human.min_distance(robot.body, max_m=DISTANCE_RANGE_M) if distance else np.inf
        self.samples.append(Sample(t, z, by_robot, by_human, contacts, dist))


def _free_run(times: np.ndarray, free: np.ndarray) -> float:
    """Longest time span of consecutive ``free`` samples (s)."""
    best, start = 0.0, None
    for t, f in zip(times, free, strict=True):
        if f and start is None:
            start = t
        elif not f and start is not None:
            best, start = max(best, t - start), None
    if start is not None:
        best = max(best, times[-1] - start)
    return float(best)


def judge(log: EpisodeLog, kind: HandoverKind, world: World, robot: Any, human: Human, body: int) -> EpisodeLog:
    """Fill ``log``'s judgement and fluency metrics from the recorded physics (module docstring)."""
    from kinesym.sim.handover_sim import HANDOVER_OBJECT

    motion = log.motion
    s = np.array([(row.t, row.z) for row in log.samples]) if log.samples else np.zeros((0, 2))
    held = np.array([row.by_robot or row.by_human for row in log.samples], dtype=bool)
    contacts = np.array([row.contacts for row in log.samples], dtype=int)
    dists = np.array([row.distance_m for row in log.samples], dtype=float)
    log.min_human_distance_m = float(dists.min()) if dists.size else float("inf")
    if log.exchange_s is not None:
        log.handover_s = float(log.exchange_s - motion.onset_s)
        log.human_idle_s = float(max(0.0, log.exchange_s - motion.arrival_s))
        action = log.close_s if log.close_s is not None else log.exchange_s
        sp = np.array(log.robot_speed)
        sel = (sp[:, 0] >= motion.onset_s) & (sp[:, 0] < action)
        log.robot_idle_s = float(np.sum(sp[sel, 1] < IDLE_RAD_S) * world.dt)
    bottom = s[:, 1] - HANDOVER_OBJECT.length / 2 if s.size else np.zeros(0)
    reason = ""
    if contacts.any():
        reason = f"robot touched the human ({int((contacts > 0).sum())} samples)"
    elif bottom.size and bottom.min() < TABLE_TOP_Z - 1e-3:
        reason = "dropped below the table top"
    elif s.size and _free_run(s[:, 0], ~held) > FREE_FALL_S:
        reason = f"free fall ({_free_run(s[:, 0], ~held):.2f} s held by nobody)"
    elif log.exchange_s is None:
        reason = "timeout: no exchange within the time limit"
    else:
        reason = kind.end_failure(robot, human, body)
    log.success, log.reason = not reason, reason
    return log
