"""The collaborative tabletop option domain: ProMP skills and a human partner, run in physics.

The scene (:class:`kinesym.sim.collab_scene.CollabScene`): Baxter, the partner's hand (an
orange glove at a handover point), three pure-coloured objects (``green`` box, ``blue``
cylinder, ``yellow`` hexagonal prism) and two trays (``left_tray``, ``right_tray``).

Options (grounded), each run to termination in PyBullet:

* ``pick_<colour>`` — the taught ``pick`` skill (reach, grasp, lift back to the ready pose);
* ``place_<region>`` — the ``place`` skill: carry the held object into the tray, release;
* ``give_human`` / ``take_from_human`` — the ``give`` / ``take`` handover skills;
* ``human_passes_nearest`` — the partner's option, which the robot only observes
  (:mod:`kinesym.domains.tabletop_human`).

The state vector is the robot's perception (:mod:`kinesym.domains.tabletop_state`):
``<colour>_x, _y, _z, _visible`` per object (chest-camera centroid or the sentinel
``(0, 0, -1)``), ``gripper_opening``, ``gripper_held``, ``hand_x, _y, _z``, ``hand_holding``.
:meth:`Tabletop.available` and :meth:`Tabletop.is_goal` read only that vector.

Layouts (:func:`draw_layout`, seed-deterministic): each object stands either at a random
spot of the near zone (in reach) or on one of two spots on the far side that only the
partner reaches; at least one object starts far. The handover point is fixed (±5 mm), the
trays are fixed: symbols such as "green in the left tray" are places the robot can learn.

Tasks (:data:`TASKS`): ``sort`` — green in the left tray, blue in the right tray, yellow in
the partner's hand (so the far object needs the partner's help); ``serve`` — the named
object (default ``blue``) in the partner's hand.

Skills are loaded from ``skills_dir``, or taught once (deterministically, from
``skill_seed``) into a cache directory (``$KINESYM_CACHE`` or ``~/.cache/kinesym``) that
parallel collection workers then load; each worker builds its own PyBullet DIRECT world.
"""

from __future__ import annotations

import os
import random
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kinesym.domains.base import OptionDomain
from kinesym.domains.tabletop_state import StateEstimator, StateLayout, finger_touch, state_names
from kinesym.errors import DomainError

#: Object colours and their shapes, in state order.
OBJECTS = (("green", "box"), ("blue", "cylinder"), ("yellow", "prism"))
REGIONS = ("left_tray", "right_tray")
HUMAN = "human"
TASKS = ("sort", "serve")
#: Sort targets per colour (a region name or ``"human"``).
SORT_TARGETS = {"green": "left_tray", "blue": "right_tray", "yellow": HUMAN}
#: Far-side start spots (world x, y; m) and their jitter.
FAR_SPOTS = ((0.965, -0.14), (0.965, -0.25))
FAR_JITTER_M = 0.008
HAND_POINT = (0.65, -0.30, 0.04)
HAND_JITTER_M = 0.004
#: An object above this height is not standing on the table (m, world z).
ON_TABLE_MAX_Z = -0.08
SKILL_VERSION = 1


def draw_layout(seed_rng: random.Random, colors: tuple[str, ...] = tuple(c for c, _ in OBJECTS)):
    """A random start: near-zone spots for some objects, far spots for 1 or 2 (one if a single object)."""
    from kinesym.sim.collab_scene import NEAR_X, NEAR_Y, Layout, ObjectLayout

    shapes = dict(OBJECTS)
    n = len(colors)
    n_far = 1 if n < 3 or seed_rng.random() < 0.7 else 2
    far = seed_rng.sample(range(n), n_far)
    spots = seed_rng.sample(range(len(FAR_SPOTS)), n_far)
    placed: list[np.ndarray] = []
    objects = []
    for k, color in enumerate(colors):
        if k in far:
            sx, sy = FAR_SPOTS[spots[far.index(k)]]
            xy = np.array([sx + seed_rng.uniform(-1, 1) * FAR_JITTER_M, sy + seed_rng.uniform(-1, 1) * FAR_JITTER_M])
        else:
            for _ in range(200):
                xy = np.array([seed_rng.uniform(*NEAR_X), seed_rng.uniform(*NEAR_Y)])
                if all(np.linalg.norm(xy - q) >= 0.08 for q in placed):
                    break
        placed.append(xy)
        objects.append(ObjectLayout(color, shapes[color], float(xy[0]), float(xy[1]), seed_rng.uniform(-0.5, 0.5)))
    hand = tuple(h + seed_rng.uniform(-1, 1) * HAND_JITTER_M for h in HAND_POINT)
    return Layout(tuple(objects), hand=hand)


@dataclass(frozen=True)
class TabletopTask:
    """A goal over the perceived state: each listed colour at its target (region or ``"human"``)."""

    name: str
    targets: dict[str, str]

    def judge(self, layout: StateLayout, s: np.ndarray) -> bool:
        """Whether every target holds in the perceived state ``s``."""
        return all(at_target(layout, s, c, t) for c, t in self.targets.items())


def at_target(layout: StateLayout, s: np.ndarray, color: str, target: str) -> bool:
    """Whether ``color`` is perceived at ``target`` (a tray: centre inside it, standing; or the hand)."""
    if target == HUMAN:
        return layout.hand_holding(s) and layout.near_hand(s, color)
    from kinesym.sim.collab_scene import REGIONS as SCENE_REGIONS

    pos = layout.position(s, color)
    return layout.visible(s, color) and pos[2] < ON_TABLE_MAX_Z and SCENE_REGIONS[target].contains(pos[:2])


def make_task(name: str, colors: tuple[str, ...], serve: str) -> TabletopTask:
    """The task called ``name`` over ``colors`` (DomainError for unknown names or colours)."""
    if name == "sort":
        return TabletopTask("sort", {c: SORT_TARGETS[c] for c in colors})
    if name == "serve":
        if serve not in colors:
            raise DomainError(f"serve colour {serve!r} is not one of the objects {list(colors)}")
        return TabletopTask("serve", {serve: HUMAN})
    raise DomainError(f"unknown tabletop task {name!r}; tasks are {', '.join(TASKS)}")


def default_cache() -> Path:
    """Directory for taught skills: ``$KINESYM_CACHE`` or ``~/.cache/kinesym``."""
    return Path(os.environ.get("KINESYM_CACHE") or Path.home() / ".cache" / "kinesym")


class Tabletop(OptionDomain):
    """The collaborative tabletop option domain (module docstring).

    Parameters
    ----------
    task : {"sort", "serve"}
    colors : sequence of str
        Objects of the scene, a non-empty subset of ``green, blue, yellow``.
    serve : str
        Colour to hand over in the ``serve`` task.
    skills_dir : str, optional
        A :class:`kinesym.skills.SkillLibrary` directory; default: taught into the cache.
    skill_seed : int
        Seed of the teaching when no ``skills_dir`` is given.
    """

    name = "tabletop"
    episode_length = 30

    def __init__(self, task: str = "sort", *, colors: tuple[str, ...] | list[str] = ("green", "blue", "yellow"),
                 serve: str = "blue", skills_dir: str | None = None, skill_seed: int = 0) -> None:
        known = dict(OBJECTS)
        if isinstance(colors, str):
            colors = (colors,)
        colors = tuple(colors)
        if not colors:
            raise DomainError("the tabletop needs at least one object (colors is empty)")
        bad = [c for c in colors if c not in known]
        if bad:
            raise DomainError(f"unknown object colour(s) {bad}; colours are {', '.join(known)}")
        if len(set(colors)) != len(colors):
            raise DomainError(f"object colours must be distinct, got {list(colors)}")
        self.colors = colors
        self.task = make_task(task, colors, serve)
        self.serve = serve
        self.options = (tuple(f"pick_{c}" for c in colors) + tuple(f"place_{r}" for r in REGIONS)
                        + ("give_human", "take_from_human", "human_passes_nearest"))
        self.state_names = state_names(colors)
        super().__init__()
        self.layout_vars = StateLayout(colors)
        self.estimator = StateEstimator(colors)
        self.skill_seed = int(skill_seed)
        self._skills_dir = None if skills_dir is None else str(skills_dir)
        self._scene = None
        self._lib = None
        self.layout = None
        #: Physical outcome of each option of the episode (``option``, ``success``, ``reason``, ``seconds``).
        self.outcomes: list[dict[str, Any]] = []
        #: Called with every perceived frame and a label (the option just run, or ``"start"``).
        self.on_frame: Callable[[Any, str], None] | None = None

    # --- construction -------------------------------------------------------------------
    def config(self) -> dict[str, Any]:
        return {"task": self.task.name, "colors": list(self.colors), "serve": self.serve,
                "skills_dir": self.skills_dir(), "skill_seed": self.skill_seed}

    def skills_dir(self) -> str:
        """The skill library's directory (teaching it into the cache first if needed)."""
        if self._skills_dir is None:
            path = default_cache() / f"tabletop-skills-v{SKILL_VERSION}-seed{self.skill_seed}"
            if not (path / "skills.json").is_file():
                from kinesym.domains.tabletop_skills import teach_skills

                teach_skills(path, seed=self.skill_seed)
            self._skills_dir = str(path)
        return self._skills_dir

    @property
    def scene(self):
        """The :class:`CollabScene` (built on first use)."""
        if self._scene is None:
            from kinesym.sim.collab_scene import CollabScene

            self._scene = CollabScene(draw_layout(random.Random(0), self.colors))
        return self._scene

    @property
    def skills(self):
        """The :class:`kinesym.skills.SkillLibrary` (loaded on first use)."""
        if self._lib is None:
            from kinesym.skills import SkillLibrary

            self._lib = SkillLibrary.load(self.skills_dir())
        return self._lib

    def close(self) -> None:
        """Disconnect the physics client (the domain rebuilds it on the next reset)."""
        if self._scene is not None:
            self._scene.world.close()
            self._scene = None

    def __getstate__(self) -> dict[str, Any]:  # picklable: rebuild the world in the worker
        state = self.__dict__.copy()
        state["_scene"] = None
        state["_lib"] = None
        state["on_frame"] = None
        return state

    # --- sensing ------------------------------------------------------------------------
    def perceive(self, label: str = "") -> np.ndarray:
        """The state vector from a fresh chest-camera frame and the gripper's sensors."""
        scene = self.scene
        robot = scene.world.robot
        links = getattr(robot, "finger_link_sets", None) or (
            frozenset({robot.fingers[0], robot.fingers[0] + 1}), frozenset({robot.fingers[1], robot.fingers[1] + 1}))
        touch = finger_touch(scene.world.client, robot.body, links)
        frame = scene.render()
        if self.on_frame is not None:
            self.on_frame(frame, label)
        return self.estimator.estimate(frame, robot.finger_positions(), touch)

    # --- interface ----------------------------------------------------------------------
    def _reset(self) -> np.ndarray:
        self.layout = draw_layout(self._rng, self.colors)
        self.scene.reset(self.layout)
        self.estimator.reset()
        self.outcomes = []
        return self.perceive("start")

    def reachable(self, s: np.ndarray, color: str) -> bool:
        """Whether ``color`` is perceived standing on the table inside the arm's workspace."""
        from kinesym.sim.collab_scene import in_reach

        L = self.layout_vars
        pos = L.position(s, color)
        return L.visible(s, color) and pos[2] < ON_TABLE_MAX_Z and in_reach(pos[:2]) and not L.near_hand(s, color)

    def available(self, s: np.ndarray | None = None) -> np.ndarray:
        from kinesym.sim.collab_scene import REACH_X

        s = self.state if s is None else self.check_state(s)
        L = self.layout_vars
        held, holding = L.gripper_held(s), L.hand_holding(s)
        hand_seen = L.hand_position(s)[2] > -0.9
        far = any(L.visible(s, c) and L.position(s, c)[0] > REACH_X[1] and L.position(s, c)[2] < ON_TABLE_MAX_Z
                  for c in self.colors)
        out = [not held and self.reachable(s, c) for c in self.colors]
        out += [held] * len(REGIONS)
        out += [held and hand_seen and not holding, not held and holding, far and not holding]
        return np.array(out, dtype=bool)

    def is_goal(self, s: np.ndarray | None = None) -> bool:
        s = self.state if s is None else self.check_state(s)
        return self.task.judge(self.layout_vars, s)

    def _run_option(self, k: int) -> tuple[float, int, dict[str, Any]]:
        name = self.options[k]
        scene = self.scene
        t0 = scene.world.time_s
        info: dict[str, Any] = {}
        if name == "human_passes_nearest":
            from kinesym.domains.tabletop_human import human_passes_nearest

            passed, _ = human_passes_nearest(scene, self._rng)
            info = {"success": passed is not None, "reason": "" if passed else "nothing to pass", "passed": passed}
        else:
            outcome = self._run_skill(name)
            info = {"success": bool(outcome.success), "reason": str(outcome.reason)}
        seconds = scene.world.time_s - t0
        self._state = self.perceive(name)
        self.outcomes.append({"option": name, **info, "seconds": round(seconds, 3)})
        steps = int(round(seconds / scene.world.dt))
        return -seconds, steps, {**info, "seconds": seconds}

    def _run_skill(self, name: str):
        lib, scene = self.skills, self.scene
        if name.startswith("pick_"):
            return lib.run("pick", scene, color=name[5:])
        if name.startswith("place_"):
            return lib.run("place", scene, region=name[6:])
        if name == "give_human":
            return lib.run("give", scene)
        return lib.run("take", scene)
