"""The monkey Playroom (Singh, Barto & Chentanez 2004; Konidaris et al. 2018, JAIR 61).

Rules (../shared/DOMAINS.md): five objects (light switch, red button, green button, ball,
bell) placed uniformly at random in the unit square at reset, at least
``MIN_SEPARATION`` apart; three effectors (eye, hand, marker) placed at random. The
monkey is fixed (not part of the state).

State (33 values, Konidaris et al.'s): for every effector and object the x and y offsets
``effector - object`` (``eye_light_dx``, ``eye_light_dy``, ..., 30 values), then
``music``, ``light`` and ``cry`` (0/1).

Options (20): ``move_<effector>_<object>`` walks the effector toward the object in steps
of at most 0.05 plus Gaussian noise (σ = 0.005 per axis) until both offsets are at most
``ARRIVE`` = 0.03, so it ends *near* the object; always available. ``interact_<object>``
is available when hand and eye are both on the object (``|dx|, |dy| <= ON`` = 0.05):
the switch toggles the light; while the light is on the green button turns the music on
and the red one off; with the marker on the bell the ball flies to the bell, rings it
and rolls back to its place (our choice: the ball's position never changes, so a ring
that does not make the monkey cry changes nothing in the state); the monkey cries when
the bell rings while the light is off and the music is on. Interactions that change nothing are still available
(they are legal, just useless). Reward: -1 per primitive step; the goal (crying) ends
the episode.

Exploration (data collection only): uniformly random options almost never make the
monkey cry (about once in 10^5 options), so :meth:`Playroom.exploration_weights` is a
"curious monkey": an available interaction is ``INTERACT_WEIGHT`` times as likely as a
move, the hand (eye) is ``FOLLOW_WEIGHT`` times as likely to move to the object the eye
(hand) is on, and the marker moves ``MARKER_WEIGHT`` as often as the others.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kinesym.options import OptionDomain

OBJECTS = ("light", "red", "green", "ball", "bell")
EFFECTORS = ("eye", "hand", "marker")
STEP = 0.05
NOISE = 0.005
ARRIVE = 0.03
ON = 0.05
MIN_SEPARATION = 0.15
MAX_STEPS = 200
INTERACT_WEIGHT = 20.0
FOLLOW_WEIGHT = 3.0
MARKER_WEIGHT = 0.5

_STATE_NAMES = tuple(
    f"{e}_{o}_{axis}" for e in EFFECTORS for o in OBJECTS for axis in ("dx", "dy")
) + ("music", "light", "cry")
MUSIC, LIGHT, CRY = 30, 31, 32


def offset_index(effector: str, obj: str) -> int:
    """Index of ``<effector>_<object>_dx`` in the state vector (``dy`` is the next one)."""
    return 2 * (EFFECTORS.index(effector) * len(OBJECTS) + OBJECTS.index(obj))


def _on(s: np.ndarray, effector: str, obj: str) -> bool:
    i = offset_index(effector, obj)
    return bool(abs(s[i]) <= ON and abs(s[i + 1]) <= ON)


class Playroom(OptionDomain):
    """The monkey Playroom option domain (33-dimensional state, 20 options)."""

    name = "playroom"
    options = tuple(f"move_{e}_{o}" for e in EFFECTORS for o in OBJECTS) + tuple(
        f"interact_{o}" for o in OBJECTS
    )
    state_names = _STATE_NAMES
    episode_length = 400

    def __init__(self) -> None:
        super().__init__()
        self._obj = [[0.0, 0.0] for _ in OBJECTS]
        self._eff = [[0.0, 0.0] for _ in EFFECTORS]
        self._flags = [0.0, 0.0, 0.0]  # music, light, cry

    # --- geometry ---------------------------------------------------------------------
    def _reset(self) -> np.ndarray:
        rng = self._rng
        placed: list[list[float]] = []
        while len(placed) < len(OBJECTS):
            p = [rng.uniform(0.05, 0.95), rng.uniform(0.05, 0.95)]
            if all(math.dist(p, q) >= MIN_SEPARATION for q in placed):
                placed.append(p)
        self._obj = placed
        self._eff = [[rng.random(), rng.random()] for _ in EFFECTORS]
        self._flags = [0.0, 0.0, 0.0]
        return self._vector()

    def _vector(self) -> np.ndarray:
        out = []
        for ex, ey in self._eff:
            for ox, oy in self._obj:
                out.append(ex - ox)
                out.append(ey - oy)
        out.extend(self._flags)
        return np.array(out)

    def object_positions(self) -> np.ndarray:
        """Absolute object positions of the current episode, shape (5, 2) (for drawing)."""
        return np.array(self._obj)

    def effector_positions(self) -> np.ndarray:
        """Absolute effector positions, shape (3, 2) (for drawing)."""
        return np.array(self._eff)

    # --- interface ----------------------------------------------------------------------
    def available(self, s: np.ndarray | None = None) -> np.ndarray:
        s = self.state if s is None else self.check_state(s)
        avail = np.ones(self.n_options, dtype=bool)
        n_move = len(EFFECTORS) * len(OBJECTS)
        for j, obj in enumerate(OBJECTS):
            avail[n_move + j] = _on(s, "hand", obj) and _on(s, "eye", obj)
        if s[CRY] > 0.5:
            avail[:] = False
        return avail

    def is_goal(self, s: np.ndarray | None = None) -> bool:
        s = self.state if s is None else self.check_state(s)
        return bool(s[CRY] > 0.5)

    def exploration_weights(self, s: np.ndarray, available: np.ndarray) -> list[float]:
        n_obj = len(OBJECTS)
        weights = [0.0] * self.n_options
        on = [[_on(s, e, o) for o in OBJECTS] for e in EFFECTORS]
        hand, eye, marker = EFFECTORS.index("hand"), EFFECTORS.index("eye"), EFFECTORS.index("marker")
        for e in range(len(EFFECTORS)):
            other = eye if e == hand else hand
            for o in range(n_obj):
                w = MARKER_WEIGHT if e == marker else 1.0 + (FOLLOW_WEIGHT - 1.0) * on[other][o]
                weights[e * n_obj + o] = w
        for j in range(n_obj):
            weights[len(EFFECTORS) * n_obj + j] = INTERACT_WEIGHT
        return [w if a else 0.0 for w, a in zip(weights, available, strict=True)]

    def _run_option(self, k: int) -> tuple[float, int, dict[str, Any]]:
        n_move = len(EFFECTORS) * len(OBJECTS)
        if k < n_move:
            steps = self._move(k // len(OBJECTS), k % len(OBJECTS))
            info: dict[str, Any] = {}
        else:
            steps, info = 1, self._interact(k - n_move)
        self._state = self._vector()
        reward = 0.0 if self._flags[2] > 0.5 else -float(steps)
        return reward, steps, info

    def _move(self, e: int, o: int) -> int:
        """Walk effector ``e`` to object ``o``; returns the number of primitive steps."""
        rng, pos, (tx, ty) = self._rng, self._eff[e], self._obj[o]
        steps = 0
        while steps < MAX_STEPS:
            dx, dy = tx - pos[0], ty - pos[1]
            if abs(dx) <= ARRIVE and abs(dy) <= ARRIVE and steps > 0:
                break
            dist = math.hypot(dx, dy)
            scale = min(STEP, dist) / dist if dist > 0 else 0.0
            pos[0] = min(1.0, max(0.0, pos[0] + dx * scale + rng.gauss(0.0, NOISE)))
            pos[1] = min(1.0, max(0.0, pos[1] + dy * scale + rng.gauss(0.0, NOISE)))
            steps += 1
        return steps

    def _interact(self, o: int) -> dict[str, Any]:
        obj = OBJECTS[o]
        music, light = self._flags[0], self._flags[1]
        if obj == "light":
            self._flags[1] = 1.0 - light
        elif obj == "green" and light > 0.5:
            self._flags[0] = 1.0
        elif obj == "red" and light > 0.5:
            self._flags[0] = 0.0
        elif obj == "ball":
            mx, my = self._eff[EFFECTORS.index("marker")]
            bx, by = self._obj[OBJECTS.index("bell")]
            if abs(mx - bx) <= ON and abs(my - by) <= ON:
                if light < 0.5 and music > 0.5:
                    self._flags[2] = 1.0
                return {"bell": True}
        return {}
