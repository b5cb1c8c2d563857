"""The collaborative tabletop option domain: ProMP skills and a human partner, run in physics.

The scene (:class:`kinesym.sim.collab_scene.CollabScene`): Baxter, the human partner across
the table (its right hand gloved orange), three pure-coloured objects (``green`` box, ``blue``
cylinder, ``yellow`` hexagonal prism), the robot's trays (``left_tray``, ``right_tray``) and the
partner's ``partner_tray``. The partner acts on its own seeded policy (``partner``:
``helpful``, ``busy`` or ``erratic``, :mod:`kinesym.collab.partner`) while the robot's options
run; the robot can ask (``request_<colour>``) and hand objects over, never command it.

:class:`Tabletop` puts the rooms of :mod:`kinesym.collab` together:

* the options, objects with their own availability and run (:mod:`kinesym.collab.options`),
  executed and logged by the :class:`~kinesym.collab.runner.OptionRunner`;
* the state vector, the robot's perception (:class:`~kinesym.collab.state.StateEstimator`):
  ``<colour>_x, _y, _z, _visible`` per object (chest-camera centroid or the sentinel
  ``(0, 0, -1)``), ``gripper_opening``, ``gripper_held``, ``hand_x, _y, _z``,
  ``hand_holding``; :meth:`Tabletop.available` and :meth:`Tabletop.is_goal` read only it;
* the layouts and tasks (:mod:`kinesym.collab.tasks`): each object stands either at a
  random spot of the near zone (in reach) or on one of two spots on the far side that only
  the partner reaches; at least one object starts far. The handover point is fixed
  (±5 mm), the trays are fixed: symbols such as "green in the left tray" are places the
  robot can learn. ``sort`` — every object in its tray: green in the left tray, blue in the
  right tray, yellow in the partner's tray (a far green or blue needs the partner's help, a
  near yellow a handover); ``serve`` — the named object (default ``blue``) in the partner's tray;
* the goal grounding per conjunct (:class:`~kinesym.collab.goals.TaskGoal`, :attr:`Tabletop.goal`);
* the skill library, loaded from ``skills_dir`` or, when none is given, from the skill cache
  (:func:`kinesym.collab.cache.cached_skills`, taught there once from ``skill_seed``) the
  first time an option needs it. :meth:`Tabletop.config` never teaches; call
  :meth:`Tabletop.skills_dir` first to resolve the cache before parallel collection, so that
  every worker (each builds its own PyBullet DIRECT world) loads the same library.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from typing import Any

import numpy as np

from kinesym.collab.cache import N_DEMOS, cached_skills
from kinesym.collab.goals import GOAL_FRACTION, TaskGoal
from kinesym.collab.options import reachable, tabletop_options
from kinesym.collab.partner import PROFILES, PartnerPolicy
from kinesym.collab.runner import MAX_RETRIES, OptionOutcome, OptionRunner
from kinesym.collab.state import StateEstimator, StateLayout, state_names
from kinesym.collab.tasks import (
    HUMAN,
    OBJECTS,
    PARTNER_TRAY,
    REGIONS,
    SORT_TARGETS,
    draw_layout,
    make_task,
)
from kinesym.errors import DomainError, InvalidParameterError
from kinesym.options import OptionDomain
from kinesym.robots import DEFAULT_ROBOT, get_robot_spec
from kinesym.sim.contacts import finger_contacts
from kinesym.validate import LIMITS, check_count

__all__ = ["GOAL_FRACTION", "MAX_RETRIES", "Tabletop"]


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
        A :class:`kinesym.skills.SkillLibrary` directory; default: the skill cache's.
    skill_seed : int
        Seed of the teaching when no ``skills_dir`` is given.
    skill_demos : int
        Demonstrations per skill of that teaching.
    robot : str
        The robot (a key of :data:`kinesym.robots.ROBOT_SPECS`, default
        :data:`~kinesym.robots.DEFAULT_ROBOT`): its scene, skills, reach and gripper.
    regions : sequence of str
        Trays the robot may place into (one ``place_<region>`` option each); fewer regions
        make a smaller domain (e.g. ``()`` for a pass-pick-give chain).
    partner : {"helpful", "busy", "erratic"}
        The partner's policy profile.
    """

    name = "tabletop"
    episode_length = 16
    #: State variables the partner changes on its own (its glove): not effects of the robot's
    #: options, so the learner holds them (:func:`kinesym.symbols.build.hold_exogenous`).
    exogenous_variables = ("hand_x", "hand_y", "hand_z", "hand_holding")

    def __init__(self, task: str = "sort", *, colors: tuple[str, ...] | list[str] = ("green", "blue", "yellow"),
                 serve: str = "blue", skills_dir: str | None = None, skill_seed: int = 0,
                 skill_demos: int = N_DEMOS, regions: tuple[str, ...] | list[str] = REGIONS,
                 robot: str = DEFAULT_ROBOT, partner: str = "helpful") -> None:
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
        if partner not in PROFILES:
            raise DomainError(f"unknown partner {partner!r}; partners are {', '.join(PROFILES)}")
        self.partner = partner
        missing = [t for t in self.task.targets.values() if t not in (HUMAN, PARTNER_TRAY) and t not in regions]
        if missing:
            raise DomainError(f"task {task!r} needs region(s) {missing}, which the domain leaves out")
        self.serve = serve
        try:
            self.spec = get_robot_spec(robot)
        except InvalidParameterError as exc:
            raise DomainError(str(exc)) from None
        self.robot = self.spec.name
        self.layout_vars = StateLayout(colors)
        self.runner = OptionRunner(tabletop_options(colors, regions, self.spec), self.layout_vars)
        self.options = self.runner.names
        self.state_names = state_names(colors)
        super().__init__()
        self.estimator = StateEstimator(colors, self.spec)
        #: The task's goal, grounded conjunct by conjunct from option data (:meth:`TaskGoal.ground`).
        self.goal = TaskGoal(self.task, self.layout_vars)
        # checked here, before any teaching: a skill library asks for skill_demos demonstrations per skill
        self.skill_seed = check_count("skill_seed", skill_seed, lo=0, hi=2**32 - 1)
        self.skill_demos = check_count("skill_demos", skill_demos, lo=3, hi=LIMITS.max_demos)
        self._skills_dir = None if skills_dir is None else str(skills_dir)
        self._scene = None
        self._lib = None
        self.layout = None
        #: Called with every perceived frame and a label (the option just run, or ``"start"``).
        self.on_frame: Callable[[Any, str], None] | None = None

    # --- construction -------------------------------------------------------------------
    def config(self) -> dict[str, Any]:
        """Keyword arguments that rebuild this domain; ``skills_dir`` is None until it is resolved."""
        return {"task": self.task.name, "colors": list(self.colors), "serve": self.serve,
                "skills_dir": self._skills_dir, "skill_seed": self.skill_seed, "skill_demos": self.skill_demos,
                "regions": list(self.regions), "robot": self.robot, "partner": self.partner}

    def skills_dir(self) -> str:
        """The skill library's directory: the given one, or the skill cache's (taught there if missing)."""
        if self._skills_dir is None:
            self._skills_dir = str(cached_skills(self.skill_seed, self.skill_demos, robot=self.robot))
        return self._skills_dir

    @property
    def outcomes(self) -> list[OptionOutcome]:
        """Physical outcome of each option of the episode (``option``, ``success``, ``reason``, ``seconds``)."""
        return self.runner.outcomes

    @property
    def scene(self):
        """The :class:`CollabScene` (built on first use)."""
        if self._scene is None:
            from kinesym.sim.collab_scene import CollabScene

            self._scene = CollabScene(draw_layout(random.Random(0), self.colors), robot=self.spec)
            targets = {c: SORT_TARGETS[c] for c in self.colors} | self.task.targets
            self._scene.partner.policy = PartnerPolicy(self.partner, targets)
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
        touch = finger_contacts(robot)  # touch sensing: each finger on anything but the robot itself
        frame = scene.render()
        if self.on_frame is not None:
            self.on_frame(frame, label)
        return self.estimator.estimate(frame, robot.finger_positions(), touch)

    # --- interface ----------------------------------------------------------------------
    def _reset(self) -> np.ndarray:
        self.layout = draw_layout(self._rng, self.colors)
        self.scene.reset(self.layout)
        self.estimator.reset()
        self.runner.reset()
        return self.perceive("start")

    def reachable(self, s: np.ndarray, color: str) -> bool:
        """Whether ``color`` is perceived standing on the table inside the arm's workspace."""
        return reachable(self.layout_vars, s, color, self.spec)

    def available(self, s: np.ndarray | None = None) -> np.ndarray:
        s = self.state if s is None else self.check_state(s)
        return self.runner.available(s)

    def exploration_weights(self, s: np.ndarray, available: np.ndarray) -> list[float]:
        return self.runner.exploration_weights(s, available)

    def is_goal(self, s: np.ndarray | None = None) -> bool:
        s = self.state if s is None else self.check_state(s)
        return self.task.judge(self.layout_vars, s)

    def ground_goal(self, model: Any, data: Any, max_other: int = 2000) -> tuple[frozenset[str], str]:
        """Goal symbols of the task, grounded per conjunct from ``data`` (:meth:`TaskGoal.ground`)."""
        return self.goal.ground(model, data, max_other)

    def _run_option(self, k: int) -> tuple[float, int, dict[str, Any]]:
        steps, seconds, info = self.runner.run(k, self.state, self.scene, lambda: self.skills, self._rng)
        self._state = self.perceive(self.options[k])
        self.runner.log(k, info, seconds)
        return -seconds, steps, {**info, "seconds": seconds}
