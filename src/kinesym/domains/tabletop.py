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

Exploration (data collection only, :meth:`Tabletop.exploration_weights`): a "curious"
robot. An option already run ``n`` times from the same perceived state in this episode
has weight ``1 / (1 + n)^2``, and none after :data:`MAX_RETRIES`: a pick that keeps failing
on the same object is not retried over and over (uniform choice spent most samples that
way); when nothing new is left to try the episode ends and a new layout starts.

Tasks (:data:`TASKS`): ``sort`` — green in the left tray, blue in the right tray, yellow in
the partner's hand (so the far object needs the partner's help); ``serve`` — the named
object (default ``blue``) in the partner's hand.

Skills are loaded from ``skills_dir``, or taught once (deterministically, from
``skill_seed``) into a cache directory (``$KINESYM_CACHE`` or ``~/.cache/kinesym``, keyed
by a digest of the skill code) that parallel collection workers then load; each worker builds its own PyBullet DIRECT world.
"""

from __future__ import annotations

import os
import random
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from kinesym.domains.base import OptionDomain
from kinesym.domains.tabletop_skills import N_DEMOS, teach_skills
from kinesym.domains.tabletop_state import StateEstimator, StateLayout, finger_touch, state_names
from kinesym.domains.tabletop_tasks import (
    HUMAN,
    OBJECTS,
    ON_TABLE_MAX_Z,
    REGIONS,
    at_target,
    draw_layout,
    make_task,
)
from kinesym.errors import DomainError

#: Exploration tries an option at most this often from one perceived state per episode.
MAX_RETRIES = 2
#: A goal-conjunct symbol must hold in this share of the states where the conjunct holds. Below
#: :func:`kinesym.symbols.ppddl.ground_goal`'s 0.9: a tray can be covered by two symbols (an
#: object standing or fallen over); the goal then names the one most states (the placing) reach.
GOAL_FRACTION = 0.5


def default_cache() -> Path:
    """Directory for taught skills: ``$KINESYM_CACHE`` or ``~/.cache/kinesym``."""
    return Path(os.environ.get("KINESYM_CACHE") or Path.home() / ".cache" / "kinesym")


def skills_code_digest() -> str:
    """A short digest of the skill and scene code: a cached library is reused only if it matches."""
    import hashlib

    import kinesym.sim.collab_scene as scene_module
    import kinesym.skills as skills_package

    h = hashlib.sha256()
    files = sorted(Path(skills_package.__file__).parent.glob("*.py")) + [Path(scene_module.__file__)]
    for f in files:
        h.update(f.name.encode() + f.read_bytes())
    return h.hexdigest()[:12]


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
    skill_demos : int
        Demonstrations per skill of that teaching.
    regions : sequence of str
        Trays the robot may place into (one ``place_<region>`` option each); fewer regions
        make a smaller domain (e.g. ``()`` for a pass-pick-give chain).
    """

    name = "tabletop"
    episode_length = 16

    def __init__(self, task: str = "sort", *, colors: tuple[str, ...] | list[str] = ("green", "blue", "yellow"),
                 serve: str = "blue", skills_dir: str | None = None, skill_seed: int = 0,
                 skill_demos: int = N_DEMOS, regions: tuple[str, ...] | list[str] = REGIONS) -> None:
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
        regions = (regions,) if isinstance(regions, str) else tuple(regions)
        unknown = [r for r in regions if r not in REGIONS]
        if unknown:
            raise DomainError(f"unknown region(s) {unknown}; regions are {', '.join(REGIONS)}")
        self.colors, self.regions = colors, regions
        self.task = make_task(task, colors, serve)
        missing = [t for t in self.task.targets.values() if t != HUMAN and t not in regions]
        if missing:
            raise DomainError(f"task {task!r} needs region(s) {missing}, which the domain leaves out")
        self.serve = serve
        self.options = (tuple(f"pick_{c}" for c in colors) + tuple(f"place_{r}" for r in regions)
                        + ("give_human", "take_from_human", "human_passes_nearest"))
        self.state_names = state_names(colors)
        super().__init__()
        self.layout_vars = StateLayout(colors)
        self.estimator = StateEstimator(colors)
        self.skill_seed, self.skill_demos = int(skill_seed), int(skill_demos)
        self._skills_dir = None if skills_dir is None else str(skills_dir)
        self._scene = None
        self._lib = None
        self.layout = None
        #: Physical outcome of each option of the episode (``option``, ``success``, ``reason``, ``seconds``).
        self.outcomes: list[dict[str, Any]] = []
        self._tried: dict[tuple[bytes, int], int] = {}
        #: Called with every perceived frame and a label (the option just run, or ``"start"``).
        self.on_frame: Callable[[Any, str], None] | None = None

    # --- construction -------------------------------------------------------------------
    def config(self) -> dict[str, Any]:
        return {"task": self.task.name, "colors": list(self.colors), "serve": self.serve,
                "skills_dir": self.skills_dir(), "skill_seed": self.skill_seed, "skill_demos": self.skill_demos,
                "regions": list(self.regions)}

    def skills_dir(self) -> str:
        """The skill library's directory (teaching it into the cache first if needed)."""
        if self._skills_dir is None:
            name = f"tabletop-skills-{skills_code_digest()}-seed{self.skill_seed}-n{self.skill_demos}"
            path = default_cache() / name
            if not (path / "skills.json").is_file():
                teach_skills(path, seed=self.skill_seed, n_demos=self.skill_demos)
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
        self._tried = {}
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
        out += [held] * len(self.regions)
        out += [held and hand_seen and not holding, not held and holding, far and not holding]
        return np.array(out, dtype=bool)

    def exploration_weights(self, s: np.ndarray, available: np.ndarray) -> list[float]:
        key = np.asarray(s, float).tobytes()
        tried = [self._tried.get((key, k), 0) for k in range(self.n_options)]
        return [1.0 / (1 + n) ** 2 if a and n < MAX_RETRIES else 0.0 for n, a in zip(tried, available, strict=True)]

    def is_goal(self, s: np.ndarray | None = None) -> bool:
        s = self.state if s is None else self.check_state(s)
        return self.task.judge(self.layout_vars, s)

    def ground_goal(self, model: Any, data: Any, max_other: int = 2000) -> tuple[frozenset[str], str]:
        """Goal symbols of the task, grounded conjunct by conjunct from the states of ``data``.

        The task is a conjunction of one condition per object (:class:`TabletopTask`). Random
        exploration rarely meets all of them at once, but each alone often: every conjunct's
        symbols are grounded with :func:`kinesym.symbols.ppddl.ground_goal` from the data's
        states where it holds against those where it does not, among the symbols that
        constrain the object's position (or the hand's holding), holding in at least
        :data:`GOAL_FRACTION` of them; the goal is their union.

        Raises
        ------
        PlanningError
            If no state of the data satisfies some conjunct.
        """
        from kinesym.errors import PlanningError
        from kinesym.symbols.ppddl import ground_goal

        states = np.concatenate([np.asarray(data.s, float), np.asarray(data.s_next, float)])
        rng = np.random.default_rng(0)
        goal: set[str] = set()
        counts = []
        for color, target in self.task.targets.items():
            holds = np.array([at_target(self.layout_vars, x, color, target) for x in states], dtype=bool)
            if not holds.any():
                raise PlanningError(f"no state of the data has {color} at {target}; collect more samples")
            others = states[~holds]
            if len(others) > max_other:
                others = others[rng.choice(len(others), max_other, replace=False)]
            # the conjunct is about where the object is: its symbols must constrain the object's
            # position (or the partner's hand); visibility alone says nothing about the place
            read = {f"{color}_x", f"{color}_y"} | ({"hand_holding"} if target == HUMAN else set())
            idx = {i for i, n in enumerate(model.state_names) if n in read}
            candidates = [sym.name for sym in model.symbols if idx & set(sym.constrained)]
            goal |= ground_goal(model, states[holds], others, min_fraction=GOAL_FRACTION, achievable=candidates)
            counts.append(f"{color}: {int(holds.sum())}")
        return frozenset(goal), f"grounded per goal conjunct ({', '.join(counts)} states)"

    def _run_option(self, k: int) -> tuple[float, int, dict[str, Any]]:
        name = self.options[k]
        scene = self.scene
        key = (self.state.tobytes(), k)
        self._tried[key] = self._tried.get(key, 0) + 1
        t0 = scene.world.time_s
        info: dict[str, Any] = {}
        if name == "human_passes_nearest":
            from kinesym.domains.tabletop_human import human_passes_nearest

            passed, _ = human_passes_nearest(scene, self._rng)
            info = {"success": passed is not None, "reason": "" if passed else "nothing to pass", "passed": passed}
        else:
            outcome = self._run_skill(name)
            info = {"success": bool(outcome.success), "reason": str(outcome.reason)}
        # whole physics steps, so the reward does not depend on the float sum of a reused world's clock
        steps = int(round((scene.world.time_s - t0) / scene.world.dt))
        seconds = steps * scene.world.dt
        self._state = self.perceive(name)
        self.outcomes.append({"option": name, **info, "seconds": round(seconds, 3)})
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
