"""The partner's own motor primitives: seeded, minimum-jerk, IK-driven hand motions of the human body.

:class:`PartnerArm` moves the right arm of a :class:`~kinesym.sim.human.Human` through one
*primitive* at a time, stepped with the physics (:meth:`PartnerArm.update` once per step):

==========  ===================================================================
primitive   what the hand does
==========  ===================================================================
``reach``   to the object's side, then creeps in until the glove touches it and
            closes (a grasp exists only on touch), then lifts it
``place``   carries the held object over a spot, lowers it onto the table, lets go
``offer``   holds the object out at a handover point; lets go when the robot's two
            fingers squeeze it (the person feels the pull), or gives up
``take``    reaches for an object the robot holds out, closes on touch, tugs it
            towards the body and waits until the robot has let go
``idle``    an unrelated motion (a wave to a point beside the body) or a pause
``rest``    back to the rest position by the hip
==========  ===================================================================

Every move is a :class:`~kinesym.sim.hand_motion.HandMotion` (quadratic Bézier path, one
minimum-jerk profile, Flash & Hogan 1985) with a speed factor drawn in 0.6–1.6 and a pause
before it. Joints are solved by IK at :data:`IK_HZ` along the path and interpolated at every
physics step (the body is driven kinematically: cheap, and the hand goes exactly where the
person means it to).

The partner is a simulated person: it sees the table as it is (it reads the simulator). The
robot never reads this module's state; it sees the partner through its camera.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import pybullet as p

from kinesym.errors import InvalidParameterError, UnreachableTarget
from kinesym.sim.hand_motion import SPEED_RANGE, HandMotion
from kinesym.sim.human import Human

PRIMITIVES = ("reach", "place", "offer", "take", "idle", "rest")
#: Rate of IK solutions along a hand path (Hz); joints are interpolated in between.
IK_HZ = 30.0
#: Speed of the final creep towards an object until the glove touches it (m/s) and its longest duration (s).
CREEP_M_S = 0.15
CREEP_MAX_S = 1.5
#: Horizontal stand-off of the palm from an object's centre before creeping in (m).
STANDOFF_M = 0.07
#: ... and from an object the robot holds out (farther: the hand must not bump it on the way).
TAKE_STANDOFF_M = 0.11
#: Lift of a grasped object and the carrying height of its bottom above the table top (m).
LIFT_M = 0.10
#: Setting an object down: the hand holds still until the object has come to rest over the spot
#: (slower than SETTLE_M_S, m/s, within SETTLE_M of it), at most SETTLE_MAX_S, before it lets go.
SETTLE_M_S, SETTLE_M, SETTLE_MAX_S = 0.01, 0.01, 0.6
#: The palm's centre stays this far above the table top (m).
GLOVE_CLEAR_M = 0.015
#: Nominal duration of a move: a + b * distance (s at speed 1).
NOMINAL_A_S, NOMINAL_B_S_PER_M = 0.5, 1.6


@dataclass
class PartnerAction:
    """One primitive the partner performed (the judge's record, and the recognition's labels).

    Attributes
    ----------
    primitive : str
        One of :data:`PRIMITIVES`.
    target : str
        What it acts on: an object colour, a tray name, ``"robot"`` or ``""``.
    t_start, t_end : float
        Simulated seconds on the world clock; ``t_end`` is None while running.
    success : bool
        Whether the primitive ended as meant (grasped, placed, handed over).
    """

    primitive: str
    target: str
    t_start: float
    t_end: float | None = None
    success: bool = False

    def to_dict(self) -> dict:
        return {"primitive": self.primitive, "target": self.target, "t_start": round(self.t_start, 3),
                "t_end": None if self.t_end is None else round(self.t_end, 3), "success": self.success}


def nominal_duration(distance_m: float) -> float:
    """Duration (s) of a move of ``distance_m`` at speed factor 1 (a longer reach takes longer)."""
    return float(np.clip(NOMINAL_A_S + NOMINAL_B_S_PER_M * distance_m, 0.5, 3.0))


class PartnerArm:
    """Runs the partner's primitives on a :class:`Human`, one physics step at a time.

    Parameters
    ----------
    human : Human
    dt : float
        Physics step (s).
    rng : numpy Generator
        Draws speed factors, pauses and path curvature.
    rest : array, shape (3,), optional
        Where the hand rests between primitives (default: the model's rest position moved
        forward and up, over the table's edge).

    Attributes
    ----------
    actions : list of PartnerAction
        Every primitive started, in order.
    """

    def __init__(self, human: Human, dt: float, rng: np.random.Generator, *, rest: np.ndarray | None = None) -> None:
        self.human, self.dt, self.rng = human, float(dt), rng
        self.rest = np.asarray(rest if rest is not None else human.rest_hand + np.array([-0.12, 0.0, 0.12]), float)
        self.t = 0.0
        self.actions: list[PartnerAction] = []
        self._run: Iterator[None] | None = None

    # --- running ---------------------------------------------------------------------

    @property
    def busy(self) -> bool:
        """Whether a primitive is running."""
        return self._run is not None

    @property
    def current(self) -> PartnerAction | None:
        return self.actions[-1] if self._run is not None and self.actions else None

    def start(self, primitive: str, target: str, body: Iterator[bool]) -> PartnerAction:
        """Start ``body`` (a generator from one of the primitive methods) as ``primitive`` on ``target``."""
        if primitive not in PRIMITIVES:
            raise InvalidParameterError(f"primitive must be one of {PRIMITIVES}, got {primitive!r}")
        if self._run is not None:
            self.stop()
        action = PartnerAction(primitive, target, self.t)
        self.actions.append(action)

        def run() -> Iterator[None]:
            ok = False
            try:
                ok = yield from body
            finally:
                action.t_end, action.success = self.t, bool(ok)
        self._run = run()
        return action

    def stop(self) -> None:
        """Abandon the running primitive where the hand is."""
        if self._run is not None:
            self._run.close()
            self._run = None

    def update(self, t: float) -> None:
        """Advance the running primitive to world time ``t`` (s); call once per physics step."""
        self.t = float(t)
        if self._run is None:
            return
        try:
            next(self._run)
        except StopIteration:
            self._run = None

    # --- the moves -----------------------------------------------------------------------

    def _motion(self, goal: np.ndarray, *, pause_s: float | None = None, lift_m: float | None = None) -> HandMotion:
        start = self.human.hand_position()
        goal = np.asarray(goal, float)
        if np.linalg.norm(goal - start) < 0.021:
            goal = start + np.array([0.0, 0.0, 0.021])
        dist = float(np.linalg.norm(goal - start))
        d = goal - start
        side = np.cross(d, [0.0, 0.0, 1.0])
        side /= max(float(np.linalg.norm(side)), 1e-9)
        lift = self.rng.uniform(0.02, 0.06) if lift_m is None else lift_m
        via = np.array([0.0, 0.0, lift]) + side * self.rng.uniform(-0.03, 0.03)
        pause = self.rng.uniform(0.05, 0.4) if pause_s is None else pause_s
        return HandMotion(start=start, target=goal, speed_factor=float(self.rng.uniform(*SPEED_RANGE)),
                          delay_s=float(pause), via=via, nominal_s=nominal_duration(dist))

    def move(self, goal: np.ndarray, **kw: float) -> Iterator[None]:
        """Move the hand to ``goal`` (world, m) along a human-like path; unreachable goals are approached."""
        motion = self._motion(goal, **kw)
        human = self.human
        t0 = self.t
        q0 = human.q.copy()
        tick = 1.0 / IK_HZ
        k = 0
        q_next, t_next = q0, t0
        while True:
            if self.t >= t_next - 1e-9:
                q0 = q_next
                k += 1
                t_next = t0 + k * tick
                tau = min(t_next - t0, motion.arrival_s)
                try:
                    q_next = human.ik(motion.position(tau), tol_m=0.01)
                except UnreachableTarget:
                    q_next = q0
            w = float(np.clip((self.t - (t_next - tick)) / tick, 0.0, 1.0))
            human._reset(q0 + w * (q_next - q0))
            human.hold()
            human._drag()
            if self.t - t0 >= motion.arrival_s:
                return
            yield

    def wait(self, seconds: float, until: Callable[[], bool] | None = None) -> Iterator[bool]:
        """Hold still for ``seconds`` or until ``until()``; returns whether ``until`` happened."""
        t0 = self.t
        while self.t - t0 < seconds:
            if until is not None and until():
                return True
            yield
        return until is None

    def creep_to(self, body: int) -> Iterator[bool]:
        """Move the palm towards ``body``'s centre until the glove touches it; returns whether it does."""
        human, t0 = self.human, self.t
        while not human.touching(body):
            if self.t - t0 > CREEP_MAX_S:
                return False
            target = np.array(p.getBasePositionAndOrientation(body, physicsClientId=human.client)[0])
            hand = human.hand_position()
            d = target - hand
            dist = float(np.linalg.norm(d))
            if dist > 1e-6:
                try:
                    human.set_hand(hand + min(CREEP_M_S * 2 * self.dt, dist) * d / dist, tol_m=0.01)
                except UnreachableTarget:
                    return False
            yield
            yield
        return True

    # --- the primitives --------------------------------------------------------------------

    def side_point(self, body: int, standoff_m: float = STANDOFF_M) -> np.ndarray:
        """Palm point beside ``body`` on the partner's side, at its centre height (world, m)."""
        pos = np.array(p.getBasePositionAndOrientation(body, physicsClientId=self.human.client)[0])
        to_me = np.array([*self.human.position, pos[2]]) - pos
        to_me[2] = 0.0
        return pos + standoff_m * to_me / max(float(np.linalg.norm(to_me)), 1e-9)

    def reach(self, body: int) -> Iterator[bool]:
        """Reach for ``body`` on the table and pick it up (grasp only on touch)."""
        beside = self.side_point(body)
        yield from self.move(beside + np.array([0.0, 0.0, 0.05]))
        yield from self.move(beside, pause_s=0.0, lift_m=0.0)
        if not (yield from self.creep_to(body)) or not self.human.grasp(body):
            return False
        yield from self.move(self.human.hand_position() + np.array([0.0, 0.0, LIFT_M]), pause_s=0.05, lift_m=0.0)
        return self.human.holding == body

    def place(self, spot_xy: np.ndarray, table_z: float, half_height_m: float) -> Iterator[bool]:
        """Carry the held object over ``spot_xy`` and stand it on the table there; let go."""
        body = self.human.holding
        if body is None:
            return False
        offset = self.human.hand_position() - np.array(p.getBasePositionAndOrientation(body, physicsClientId=self.human.client)[0])
        above = np.array([spot_xy[0], spot_xy[1], table_z + half_height_m + LIFT_M]) + offset
        down = np.array([spot_xy[0], spot_xy[1], table_z + half_height_m + 0.006]) + offset
        self.human.hold_upright()
        yield from self.move(above)
        yield from self.move(down, pause_s=0.0, lift_m=0.0)
        rest = down - offset
        client = self.human.client

        def settled() -> bool:
            pos = np.array(p.getBasePositionAndOrientation(body, physicsClientId=client)[0])
            speed = float(np.linalg.norm(p.getBaseVelocity(body, physicsClientId=client)[0]))
            return speed < SETTLE_M_S and float(np.linalg.norm(pos - rest)) < SETTLE_M

        if not (yield from self.wait(SETTLE_MAX_S, settled)):
            # the glove props the object up (it rests on the palm's edge): lower the hand by the gap,
            # as far as the glove clears the table, and let it settle again
            gap = float(p.getBasePositionAndOrientation(body, physicsClientId=client)[0][2] - rest[2])
            hand = self.human.hand_position()
            drop = min(gap, hand[2] - (table_z + GLOVE_CLEAR_M))
            if drop > 0.0:
                yield from self.move(hand - np.array([0.0, 0.0, drop]), pause_s=0.0, lift_m=0.0)
                yield from self.wait(SETTLE_MAX_S, settled)
        self.human.release()
        yield from self.wait(0.15)
        # draw the glove back off the object's side before lifting it, so it does not drag the object over
        away = np.array([0.05 * np.sign(self.human.position[0] - spot_xy[0]), 0.0, 0.0])
        yield from self.move(self.human.hand_position() + away, pause_s=0.0, lift_m=0.0)
        yield from self.move(self.human.hand_position() + np.array([0.0, 0.0, 0.08]), pause_s=0.0, lift_m=0.0)
        return True

    def offer(self, point: np.ndarray, released: Callable[[], bool], patience_s: float) -> Iterator[bool]:
        """Hold the object out at ``point``; let go once ``released()`` (the robot squeezes it)."""
        if self.human.holding is None:
            return False
        yield from self.move(point)
        if (yield from self.wait(patience_s, released)):
            self.human.release()
            yield from self.wait(0.2)
            return True
        return False

    def take(self, body: int, robot_let_go: Callable[[], bool], patience_s: float) -> Iterator[bool]:
        """Reach for ``body`` held out by the robot, close on touch, tug, wait until the robot lets go."""
        yield from self.move(self.side_point(body, standoff_m=TAKE_STANDOFF_M))
        if not (yield from self.creep_to(body)) or not self.human.grasp(body):
            return False
        tug = self.human.hand_position() + np.array([0.025 * np.sign(self.human.position[0] - 0.8), 0.0, 0.0])
        yield from self.move(tug, pause_s=0.0, lift_m=0.0)
        if (yield from self.wait(patience_s, robot_let_go)):
            return True
        self.human.release()  # the robot kept it: let go rather than pull
        return False

    def idle(self, seconds: float, wave_to: np.ndarray | None = None) -> Iterator[bool]:
        """An unrelated motion to ``wave_to`` and back, or a pause of ``seconds``."""
        if wave_to is not None:
            home = self.human.hand_position()
            yield from self.move(wave_to)
            yield from self.wait(seconds)
            yield from self.move(home)
        else:
            yield from self.wait(seconds)
        return True

    def go_rest(self) -> Iterator[bool]:
        yield from self.move(self.rest)
        return True
