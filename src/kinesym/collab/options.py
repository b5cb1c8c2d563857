"""The tabletop's options as objects: each knows when it can start and how it runs.

Grounded options of a :class:`~kinesym.collab.tabletop.Tabletop` (in this order):

* :class:`PickOption` ``pick_<colour>`` — the taught ``pick`` skill (reach, grasp, lift back
  to the ready pose); available when the gripper is empty and the object is perceived
  standing in reach and not at the partner's hand;
* :class:`PlaceOption` ``place_<region>`` — the ``place`` skill: carry the held object into
  the tray and release it; available while the gripper holds something;
* :class:`GiveOption` ``give_human`` / :class:`TakeOption` ``take_from_human`` — the
  handover skills; give needs a held object, a seen glove and an empty hand, take an empty
  gripper and a hand that holds an object;
* :class:`PartnerPassOption` ``human_passes_nearest`` — the partner's option, which the
  robot only observes (:mod:`kinesym.collab.human`); available while an object is perceived
  standing beyond the arm's reach and the hand is empty.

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

from kinesym.collab.human import human_passes_nearest
from kinesym.collab.state import StateLayout
from kinesym.collab.tasks import ON_TABLE_MAX_Z
from kinesym.robots import RobotSpec

#: A perceived glove height above this (m, world z) is a sighting; the sentinel sits at -1.
HAND_SEEN_MIN_Z = -0.9

#: The skill library, loaded on first use (a zero-argument callable).
SkillsSource = Callable[[], Any]


def reachable(layout: StateLayout, s: np.ndarray, color: str, robot: RobotSpec) -> bool:
    """Whether ``color`` is perceived standing on the table inside ``robot``'s workspace (its spec's reach box)."""
    pos = layout.position(s, color)
    return (layout.visible(s, color) and pos[2] < ON_TABLE_MAX_Z and robot.in_reach(pos[:2])
            and not layout.near_hand(s, color))


def far_object_seen(layout: StateLayout, s: np.ndarray, robot: RobotSpec) -> bool:
    """Whether some object is perceived standing beyond ``robot``'s reach box (only the partner reaches it)."""
    return any(layout.visible(s, c) and layout.position(s, c)[0] > robot.reach_x[1]
               and layout.position(s, c)[2] < ON_TABLE_MAX_Z for c in layout.colors)


def hand_seen(layout: StateLayout, s: np.ndarray) -> bool:
    """Whether the partner's glove is perceived (not at the sentinel position)."""
    return bool(layout.hand_position(s)[2] > HAND_SEEN_MIN_Z)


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
        outcome = skills().run(self.skill, scene, **self.kwargs)
        return {"success": bool(outcome.success), "reason": str(outcome.reason)}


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
    """``give_human``: hand the held object to the partner's empty, visible hand."""

    skill = "give"

    def __init__(self) -> None:
        super().__init__("give_human")

    def available(self, layout: StateLayout, s: np.ndarray) -> bool:
        return layout.gripper_held(s) and hand_seen(layout, s) and not layout.hand_holding(s)


class TakeOption(SkillOption):
    """``take_from_human``: take the object the partner's hand holds into the empty gripper."""

    skill = "take"

    def __init__(self) -> None:
        super().__init__("take_from_human")

    def available(self, layout: StateLayout, s: np.ndarray) -> bool:
        return not layout.gripper_held(s) and layout.hand_holding(s)


class PartnerPassOption(TabletopOption):
    """``human_passes_nearest``: the partner passes the far object nearest to them into reach."""

    name = "human_passes_nearest"

    def __init__(self, robot: RobotSpec) -> None:
        self.robot = robot

    def available(self, layout: StateLayout, s: np.ndarray) -> bool:
        return far_object_seen(layout, s, self.robot) and not layout.hand_holding(s)

    def run(self, scene: Any, skills: SkillsSource, rng: random.Random) -> dict[str, Any]:
        passed, _ = human_passes_nearest(scene, rng)
        return {"success": passed is not None, "reason": "" if passed else "nothing to pass", "passed": passed}


def tabletop_options(colors: Sequence[str], regions: Sequence[str], robot: RobotSpec) -> tuple[TabletopOption, ...]:
    """The grounded options for objects ``colors`` and trays ``regions``, in the domain's order (``robot``'s
    reach box decides what it can pick and what only the partner reaches)."""
    return (tuple(PickOption(c, robot) for c in colors) + tuple(PlaceOption(r) for r in regions)
            + (GiveOption(), TakeOption(), PartnerPassOption(robot)))
