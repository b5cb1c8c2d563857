"""A tiny continuous option domain with a known abstract model: a corridor with a key and a door.

State ``s = [x, key, door]``: position ``x`` in [0, 1], ``key`` 1 while the key is held,
``door`` 1 while the door is open. Home is x ≈ 0.35 (where episodes start), the key lies at
x = 0.1, the agent stops in front of the door at 0.55, the goal is x >= 0.85 (behind the
door). Every variable value a precondition needs is also some option's effect (the world
is reversible), so a learner of Konidaris et al.'s kind can ground all of them. Options:

* ``to_home``, ``to_key``, ``to_door`` — walk there (from anywhere in front of the door);
  the key is picked up at the key.
* ``drop``     — put the key back (while holding it).
* ``open``     — in front of the closed door with the key: opens it with probability 0.8.
* ``close``    — in front of the open door: closes it.
* ``to_goal``  — in front of the open door: walk through to x ≈ 0.9.

Walks end within ±0.02 of their target (uniform noise); reward −20 per unit walked, −1
for the other options. The shortest plan is to_key, to_door, open (until it works), to_goal.
"""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.domains.base import OptionDomain
from kinesym.types import Operator, Outcome, PlanningProblem

HOME_X, KEY_X, DOOR_X, GOAL_X = 0.35, 0.1, 0.55, 0.9
WALK_TARGET = {"to_home": HOME_X, "to_key": KEY_X, "to_door": DOOR_X, "to_goal": GOAL_X}


class Corridor(OptionDomain):
    """The corridor option domain, on kinesym's option-domain base class."""

    name = "corridor"
    options = ("to_home", "to_key", "to_door", "drop", "open", "close", "to_goal")
    state_names = ("x", "key", "door")
    episode_length = 10

    def _reset(self) -> np.ndarray:
        self._state = np.array([HOME_X + self._rng.uniform(-0.02, 0.02), 0.0, 0.0])
        return self._state

    def available(self, s: np.ndarray | None = None) -> np.ndarray:
        x, key, door = self.state if s is None else self.check_state(s)
        inside = x < DOOR_X + 0.05
        at_door = abs(x - DOOR_X) <= 0.05
        held, is_open = key > 0.5, door > 0.5
        return np.array(
            [
                inside,
                inside,
                inside,
                inside and held,
                at_door and held and not is_open,
                at_door and is_open,
                at_door and is_open,
            ]
        )

    def is_goal(self, s: np.ndarray | None = None) -> bool:
        x = (self.state if s is None else self.check_state(s))[0]
        return bool(x >= 0.85)

    def _run_option(self, k: int) -> tuple[float, int, dict]:
        s = self._state.copy()
        name = self.options[k]
        reward = -1.0
        if name == "open":
            if self._rng.random() < 0.8:
                s[2] = 1.0
        elif name == "close":
            s[2] = 0.0
        elif name == "drop":
            s[1] = 0.0
        else:
            new_x = WALK_TARGET[name] + self._rng.uniform(-0.02, 0.02)
            reward = -20.0 * abs(new_x - s[0])
            s[0] = new_x
            if name == "to_key":
                s[1] = 1.0
        self._state = s
        return reward, 1, {}


def corridor_abstract(s: np.ndarray) -> frozenset[str]:
    """The hand-built abstraction: one position symbol, one key symbol, one door symbol."""
    x, key, door = s
    pos = (
        "x_goal"
        if x >= 0.85
        else "x_door"
        if abs(x - DOOR_X) <= 0.05
        else "x_key"
        if x < 0.2
        else "x_start"
    )
    return frozenset(
        {pos, "key_yes" if key > 0.5 else "key_no", "door_open" if door > 0.5 else "door_closed"}
    )


def _op(
    name: str, option: str, pre: set[str], *outs: tuple[float, set[str], set[str], float]
) -> Operator:
    return Operator(
        name,
        option,
        frozenset(pre),
        tuple(Outcome(p, frozenset(a), frozenset(d), r) for p, a, d, r in outs),
    )


def corridor_problem() -> PlanningProblem:
    """The corridor's known abstract model, restricted to the operators on the way to the goal.

    ``to_home``, ``drop`` and ``close`` are left out; ``x_start`` is home.
    """
    ops = (
        _op(
            "to_key_0",
            "to_key",
            {"x_start", "key_no"},
            (1.0, {"x_key", "key_yes"}, {"x_start", "key_no"}, -5.0),
        ),
        _op("to_door_0", "to_door", {"x_start"}, (1.0, {"x_door"}, {"x_start"}, -4.0)),
        _op("to_door_1", "to_door", {"x_key"}, (1.0, {"x_door"}, {"x_key"}, -9.0)),
        _op(
            "open_0",
            "open",
            {"x_door", "key_yes", "door_closed"},
            (0.8, {"door_open"}, {"door_closed"}, -1.0),
            (0.2, set(), set(), -1.0),  # the door sticks: nothing changes, try again
        ),
        _op("to_goal_0", "to_goal", {"x_door", "door_open"}, (1.0, {"x_goal"}, {"x_door"}, -7.0)),
    )
    preds = (
        "x_start",
        "x_key",
        "x_door",
        "x_goal",
        "key_no",
        "key_yes",
        "door_closed",
        "door_open",
    )
    return PlanningProblem(
        "corridor",
        preds,
        ops,
        frozenset({"x_start", "key_no", "door_closed"}),
        frozenset({"x_goal"}),
    )


@pytest.fixture
def corridor() -> Corridor:
    return Corridor()


@pytest.fixture
def problem() -> PlanningProblem:
    return corridor_problem()


@pytest.fixture
def abstract():
    return corridor_abstract


@pytest.fixture(scope="session")
def corridor_cls() -> type[Corridor]:
    return Corridor
