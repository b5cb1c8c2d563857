"""The collaborative tabletop above the skills: the robot's own option domain in rooms of one
job each, and the partner with its recognised primitives.

The option domain:

* :mod:`~kinesym.collab.state` — the state estimator: the state vector from chest-camera
  frames and the gripper's sensors (:class:`StateEstimator`, :class:`StateLayout`);
* :mod:`~kinesym.collab.options` — the options as objects with their own availability and
  run (:class:`PickOption`, :class:`PlaceOption`, :class:`GiveOption`, :class:`RequestOption`);
* :mod:`~kinesym.collab.runner` — the option runner: exploration weights, execution and the
  episode's outcome log (:class:`OptionRunner`);
* :mod:`~kinesym.collab.goals` — goal grounding per conjunct (:class:`TaskGoal`);
* :mod:`~kinesym.collab.cache` — the skill cache (:func:`default_cache`,
  :func:`skills_code_digest`, :func:`cached_skills`, :func:`teach_skills`);
* :mod:`~kinesym.collab.tasks` — layouts, tasks and plain-words symbol readings;
* :mod:`~kinesym.collab.partner` — the partner's own policy (:class:`PartnerPolicy`: ``helpful``,
  ``busy``, ``erratic``), which the robot never commands;
* :mod:`~kinesym.collab.judge` — the episode's physics judge and the partner's record;
* :mod:`~kinesym.collab.tabletop` — :class:`Tabletop`, the option domain that puts them together.

The partner's recognised primitives:

* :mod:`~kinesym.collab.watch` — watched partner motions: the articulated human performs a
  primitive, the chest camera finds the glove (:class:`~kinesym.sim.partner_watch.WatchedMotion`).
* :mod:`~kinesym.collab.recognition` — :class:`PartnerRecognizer`: one ProMP per primitive,
  per-frame phase and speed, the posterior over primitives and targets, the hand 0.5 s ahead.
* :mod:`~kinesym.collab.motion_onset` — where a movement starts (phase 0) and ends in the glove track.
* :mod:`~kinesym.collab.speed_prior` — the speed factor's prior, integrated out of a hypothesis' evidence.
* :mod:`~kinesym.collab.recognition_store` — the recogniser as a directory of JSON + ProMP files.
* :mod:`~kinesym.collab.recognition_eval` — accuracy against the fraction of the motion observed.

This package sits above :mod:`kinesym.skills` and :mod:`kinesym.sim`; the registry that
names the domain ``"tabletop"`` is :mod:`kinesym.pipeline.domains`.
"""

from kinesym.collab.cache import (
    N_DEMOS,
    cached_skills,
    default_cache,
    skills_code_digest,
    teach_skills,
)
from kinesym.collab.goals import GOAL_FRACTION, TaskGoal
from kinesym.collab.options import (
    GiveOption,
    PickOption,
    PlaceOption,
    RequestOption,
    TabletopOption,
    tabletop_options,
)
from kinesym.collab.partner import PROFILES, PartnerPolicy
from kinesym.collab.runner import MAX_RETRIES, OptionRunner
from kinesym.collab.state import SENTINEL, StateEstimator, StateLayout, state_names
from kinesym.collab.tabletop import Tabletop
from kinesym.collab.tasks import (
    HUMAN,
    OBJECTS,
    REGIONS,
    TASKS,
    TabletopTask,
    draw_layout,
    make_task,
    read_symbol,
)

__all__ = [
    "GOAL_FRACTION", "HUMAN", "MAX_RETRIES", "N_DEMOS", "OBJECTS", "REGIONS", "SENTINEL", "TASKS",
    "GiveOption", "OptionRunner", "PROFILES", "PartnerPolicy", "PickOption", "PlaceOption", "RequestOption",
    "StateEstimator", "StateLayout", "TabletopOption", "TabletopTask", "TaskGoal", "Tabletop", "cached_skills",
    "default_cache", "draw_layout", "make_task", "read_symbol", "skills_code_digest", "state_names",
    "teach_skills", "tabletop_options",
]
