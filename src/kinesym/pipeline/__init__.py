"""The end-to-end jobs, one per command, and the registry of option domains.

* ``kinesym demo`` — perceive → grasp → condition → execute, in the simulated world
  (:mod:`~kinesym.pipeline.job`, :mod:`~kinesym.pipeline.experiment`; the pieces below);
* ``kinesym handover`` — the Interaction ProMP watching a person's hand, online phase
  estimation and blending (:mod:`~kinesym.pipeline.handover_run`: :class:`HandoverConfig`,
  :func:`run_handover`; the controllers in :mod:`~kinesym.pipeline.handover`);
* ``kinesym collab`` — skills → option data → symbols → PPDDL → closed-loop plans on the
  collaborative tabletop (:mod:`~kinesym.pipeline.collab`: :class:`CollabConfig`,
  :func:`run_collab`);
* :mod:`~kinesym.pipeline.domains` — every option domain by name (:data:`DOMAINS`,
  :func:`make_domain`), for the jobs and the CLI.

The ``kinesym demo`` pieces:

* :mod:`~kinesym.pipeline.tasks` — task kinds as objects (:class:`ObjectGraspTask`,
  :class:`HandReachTask`; base :class:`Task`) with perceive / context / target / judge
  methods, and the :class:`TrialResult` dataclass of one trial.
* :func:`perceive_object` / :func:`perceive_hand` — a chest-camera frame → the paper's 9 dims
  (:mod:`kinesym.perception.object_state`, bound to the run's robot).
* :mod:`~kinesym.pipeline.context` — the features of a perceived object the ProMP is conditioned on.
* :func:`plan_reach` / :func:`execute_reach` — conditioned ProMP (+ the opt-in IK correction) →
  executed joint trajectory.
* :class:`DemoConfig`, :class:`Experiment`, :func:`run_demo` — the ``kinesym demo`` experiment;
  :class:`DemoReport` (:mod:`~kinesym.pipeline.demo_report`) its report.json as a dataclass.
"""

from kinesym.pipeline.context import CONTEXTS, ContextFeatures
from kinesym.pipeline.demo_report import DEFINITIONS, DemoReport, summarize
from kinesym.pipeline.experiment import Experiment, run_demo
from kinesym.pipeline.job import (
    MODELS,
    REACH_MODES,
    WORKSPACES,
    DemoConfig,
    Workspace,
    demo_placements,
    hand_positions,
    trial_placements,
)
from kinesym.pipeline.motion import MotionModelInfo, fit_motion_model
from kinesym.pipeline.perceive import perceive_hand, perceive_object
from kinesym.pipeline.reach import ReachPlan, conditioned_joints, execute_reach, plan_reach
from kinesym.pipeline.tasks import (
    MODE_KEYS,
    TASKS,
    HandReachTask,
    ModeResult,
    ObjectGraspTask,
    Percept,
    Scene,
    Task,
    TrialResult,
    make_task,
)

__all__ = [
    "CONTEXTS",
    "DEFINITIONS",
    "MODELS",
    "MODE_KEYS",
    "REACH_MODES",
    "TASKS",
    "WORKSPACES",
    "ContextFeatures",
    "DemoConfig",
    "DemoReport",
    "Experiment",
    "HandReachTask",
    "ModeResult",
    "MotionModelInfo",
    "ObjectGraspTask",
    "Percept",
    "ReachPlan",
    "Scene",
    "Task",
    "TrialResult",
    "Workspace",
    "conditioned_joints",
    "demo_placements",
    "execute_reach",
    "fit_motion_model",
    "hand_positions",
    "make_task",
    "perceive_hand",
    "perceive_object",
    "plan_reach",
    "run_demo",
    "summarize",
    "trial_placements",
]
