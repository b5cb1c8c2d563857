"""End-to-end jobs: perceive → grasp → condition → execute, in the simulated Baxter world.

* :func:`perceive_object` / :func:`perceive_hand` — a chest-camera frame → the paper's 9 dims.
* :func:`plan_reach` / :func:`execute_reach` — conditioned ProMP (+ optional IK correction) →
  executed joint trajectory.
* :class:`DemoConfig`, :class:`Experiment`, :func:`run_demo` — the ``kinesym demo`` experiment.
"""

from kinesym.pipeline.experiment import Experiment, run_demo, summarize
from kinesym.pipeline.job import DemoConfig, demo_placements, hand_positions, trial_placements
from kinesym.pipeline.perceive import perceive_hand, perceive_object
from kinesym.pipeline.reach import ReachPlan, conditioned_joints, execute_reach, plan_reach

__all__ = [
    "DemoConfig",
    "Experiment",
    "ReachPlan",
    "conditioned_joints",
    "demo_placements",
    "execute_reach",
    "hand_positions",
    "perceive_hand",
    "perceive_object",
    "plan_reach",
    "run_demo",
    "summarize",
    "trial_placements",
]
