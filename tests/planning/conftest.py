"""A tiny continuous option domain with a known abstract model: a corridor with a key and a door.

State ``s = [x, key, door]``: position ``x`` in [0, 1], ``key`` 1 once the key is held,
``door`` 1 once the door is open. The key lies at x = 0.1, the door at x = 0.6 (the agent
stops in front of it, at 0.55), the goal is x >= 0.85 (behind the door). Options:

* ``to_key``   — walk to the key (left of the door only); the key is picked up there.
* ``to_door``  — walk to the door (from anywhere left of it).
* ``open``     — in front of the door with the key: opens it with probability 0.8.
* ``to_goal``  — through the open door to x ≈ 0.9.

Every walk ends within ±0.02 of its target (uniform noise); reward −20 per unit walked,
−1 per ``open``. The shortest plan is to_key, to_door, open (until it works), to_goal.
"""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.domains.base import OptionDomain
from kinesym.types import Operator, Outcome, PlanningProblem

KEY_X, DOOR_X, GOAL_X = 0.1, 0.55, 0.9


class Corridor(OptionDomain):
    """The corridor option domain, on kinesym's option-domain base class."""

    name = "corridor"
    options = ("to_key", "to_door", "open", "to_goal")
    state_names = ("x", "key", "door")
    episode_length = 8

    def _reset(self) -> np.ndarray:
        self._state = np.array([self._rng.uniform(0.3, 0.4), 0.0, 0.0])
        return self._state

    def available(self, s: np.ndarray | None = None) -> np.ndarray:
        x, key, door = self.state if s is None else self.check_state(s)
        at_door = abs(x - DOOR_X) <= 0.05
        return np.array(
            [
                x < DOOR_X - 0.05 and abs(x - KEY_X) > 0.05,
                x < DOOR_X - 0.05,
                at_door and key > 0.5 and door < 0.5,
                at_door and door > 0.5,
            ]
        )

    def is_goal(self, s: np.ndarray | None = None) -> bool:
        x = (self.state if s is None else self.check_state(s))[0]
        return bool(x >= 0.85)

    def _run_option(self, k: int) -> tuple[float, int, dict]:
        s = self._state.copy()
        if self.options[k] == "open":
            reward = -1.0
            if self._rng.random() < 0.8:
                s[2] = 1.0
        else:
            target = (KEY_X, DOOR_X, None, GOAL_X)[k]
            new_x = target + self._rng.uniform(-0.02, 0.02)
            reward = -20.0 * abs(new_x - s[0])
            s[0] = new_x
            if self.options[k] == "to_key":
                s[1] = 1.0
        self._state = s
        return reward, 1, {}


def corridor_abstract(s: np.ndarray) -> frozenset[str]:
    """The hand-built abstraction: one position symbol, one key symbol, one door symbol."""
    x, key, door = s
    if abs(x - KEY_X) <= 0.05:
        pos = "x_key"
    elif abs(x - DOOR_X) <= 0.05:
        pos = "x_door"
    elif x >= 0.85:
        pos = "x_goal"
    else:
        pos = "x_start"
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
    """The corridor's known abstract model (what a perfect learner would produce)."""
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
