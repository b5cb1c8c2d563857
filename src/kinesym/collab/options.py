"""The tabletop's options as objects: each knows when it can start and how it runs.

Grounded options of a :class:`~kinesym.collab.tabletop.Tabletop` (in this order):

* :class:`PickOption` ``pick_<colour>`` — the taught ``pick`` skill (reach, grasp, lift back
  to the ready pose); available when the gripper is empty and the object is perceived
  standing in reach and not at the partner's hand;
* :class:`PlaceOption` ``place_<region>`` — the ``place`` skill: carry the held object into
  the tray and release it; available while the gripper holds something;
* :class:`GiveOption` ``give_human`` — the give skill: hold the object out at the handover
  point until the partner's hand takes it (felt as a tug); needs a held object;
* :class:`RequestOption` ``request_<colour>`` — the robot asks the partner for help with an
  object it does not reach and watches what follows (:mod:`kinesym.collab.partner` decides).

The partner is not an option: it acts on its own policy while the options run.

Availability reads only the perceived state vector (:class:`~kinesym.collab.state.StateLayout`);
:meth:`TabletopOption.run` acts in the scene and returns the physical outcome
(``success``, ``reason`` and option-specific entries).
"""

from __future__ import annotations

import random
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from kinesym.collab.state import GLOVE, HOLD_RADIUS_M, StateLayout, perceive_centroid
from kinesym.collab.tasks import ON_TABLE_MAX_Z
from kinesym.robots import RobotSpec
from kinesym.sim.collab_scene import PARTNER_REGIONS
from kinesym.skills.safety import SeparationMonitor

#: The skill library, loaded on first use (a zero-argument callable).
SkillsSource = Callable[[], Any]


def reachable(layout: StateLayout, s: np.ndarray, color: str, robot: RobotSpec) -> bool:
    """Whether ``color`` is perceived standing on the table inside ``robot``'s workspace (its spec's reach box)."""
    pos = layout.position(s, color)
    return (layout.visible(s, color) and pos[2] < ON_TABLE_MAX_Z and robot.in_reach(pos[:2])
            and not layout.near_hand(s, color))


class TabletopOption(ABC):
    """One grounded option of the tabletop.

    Attributes
    ----------
    name : str
        The option's name in the domain (``pick_green``, ``give_human``, ...).
    """

    name: str

    @abstractmethod
    def available(self, layout: StateLayout, s: np.ndarray) -> bool:
        """Whether the option can start in the perceived state ``s``."""

    @abstractmethod
    def run(self, scene: Any, skills: SkillsSource, rng: random.Random) -> dict[str, Any]:
        """Run the option to termination in ``scene``; returns ``success``, ``reason`` and more."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"


class SkillOption(TabletopOption):
    """An option that runs one taught skill of the library with fixed keyword arguments."""

    skill: str = ""

    def __init__(self, name: str, **kwargs: Any) -> None:
        self.name = name
        self.kwargs = kwargs

    def run(self, scene: Any, skills: SkillsSource, rng: random.Random) -> dict[str, Any]:
        """Run the skill under speed and separation monitoring (:class:`~kinesym.skills.safety.SeparationMonitor`)."""
        monitor = SeparationMonitor(scene.render, scene.world.robot)
        outcome = skills().run(self.skill, scene, monitor=monitor, **self.kwargs)
        return {"success": bool(outcome.success), "reason": str(outcome.reason),
                "slowed_s": round(monitor.slowed_s, 3), "stopped_s": round(monitor.stopped_s, 3)}


class PickOption(SkillOption):
    """``pick_<colour>``: reach, grasp and lift the object of ``color``."""

    skill = "pick"

    def __init__(self, color: str, robot: RobotSpec) -> None:
        super().__init__(f"pick_{color}", color=color)
        self.color, self.robot = color, robot

    def available(self, layout: StateLayout, s: np.ndarray) -> bool:
        return not layout.gripper_held(s) and reachable(layout, s, self.color, self.robot)


class PlaceOption(SkillOption):
    """``place_<region>``: put the held object into the tray ``region``."""

    skill = "place"

    def __init__(self, region: str) -> None:
        super().__init__(f"place_{region}", region=region)
        self.region = region

    def available(self, layout: StateLayout, s: np.ndarray) -> bool:
        return layout.gripper_held(s)


class GiveOption(SkillOption):
    """``give_human``: hold the held object out until the partner's hand takes it (a tug)."""

    skill = "give"

    def __init__(self) -> None:
        super().__init__("give_human")

    def available(self, layout: StateLayout, s: np.ndarray) -> bool:
        return layout.gripper_held(s)


#: A request: the longest the robot waits for an answer (s of simulated time), how often it looks (s),
#: and how far the glove must be from the object for the answer to be complete: the hand let go, and
#: the state no longer counts the object as in the partner's hand (m).
WAIT_S = 12.0
LOOK_EVERY_S = 1.0
HAND_CLEAR_M = HOLD_RADIUS_M


def answer_seen(frame: Any, color: str, robot: RobotSpec) -> str:
    """What the camera shows of a requested object: ``"in_reach"`` (of ``robot``), ``"in_partner_tray"`` or ``""``."""
    pos = perceive_centroid(frame, color)
    if pos is None or pos[2] > ON_TABLE_MAX_Z:
        return ""
    glove = perceive_centroid(frame, GLOVE)
    if glove is not None and np.linalg.norm(glove - pos) <= HAND_CLEAR_M:
        return ""
    if robot.in_reach(pos[:2]):
        return "in_reach"
    if any(r.contains(pos[:2]) for r in PARTNER_REGIONS.values()):
        return "in_partner_tray"
    return ""


class RequestOption(TabletopOption):
    """``request_<colour>``: a signal the partner hears (a gesture or a word), then the robot watches.

    Available while the object is perceived standing out of the arm's reach and not in the
    partner's tray. The run gives the signal, holds the arm still and looks every
    :data:`LOOK_EVERY_S` until the camera shows an answer (:func:`answer_seen`) or
    :data:`WAIT_S` have passed. What follows is the partner's choice.
    """

    def __init__(self, color: str, robot: RobotSpec) -> None:
        self.name = f"request_{color}"
        self.color, self.robot = color, robot

    def available(self, layout: StateLayout, s: np.ndarray) -> bool:
        pos = layout.position(s, self.color)
        in_tray = any(r.contains(pos[:2]) for r in PARTNER_REGIONS.values())
        return (layout.visible(s, self.color) and pos[2] < ON_TABLE_MAX_Z and not in_tray
                and not reachable(layout, s, self.color, self.robot))

    def run(self, scene: Any, skills: SkillsSource, rng: random.Random) -> dict[str, Any]:
        scene.signal("request", self.color)
        steps = max(1, int(round(LOOK_EVERY_S / scene.world.dt)))
        waited, seen = 0.0, ""
        while waited < WAIT_S and not seen:
            scene.step(steps)
            waited += steps * scene.world.dt
            seen = answer_seen(scene.render(), self.color, self.robot)
        return {"success": bool(seen), "reason": "" if seen else "no answer seen", "seen": seen,
                "waited_s": round(waited, 3)}


def tabletop_options(colors: Sequence[str], regions: Sequence[str], robot: RobotSpec) -> tuple[TabletopOption, ...]:
    """The grounded options for objects ``colors`` and trays ``regions``, in the domain's order (``robot``'s
    reach box decides what it can pick and what it must ask the partner for)."""
    return (tuple(PickOption(c, robot) for c in colors) + tuple(PlaceOption(r) for r in regions) + (GiveOption(),)
            + tuple(RequestOption(c, robot) for c in colors))
