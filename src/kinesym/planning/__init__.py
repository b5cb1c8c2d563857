"""kinesym.planning: plan on a propositional (P)PDDL-style model and execute the plans.

Works on :class:`~kinesym.types.PlanningProblem` only (never on symbol-learning internals):

>>> from kinesym.planning import plan, make_controller, evaluate
>>> result = plan(problem, "vi")            # or "fd" (Fast Downward), "pyperplan"
>>> result.plan, result.success_probability
>>> report = evaluate(domain, make_controller(problem, "vi"), abstract, trials=50, seed=0)

Modules: ``determinize`` (all-outcomes determinization, eq.-(1) costs), ``space``
(reachable abstract states), ``value_iteration`` (max goal probability, then reward),
``classical`` (Fast Downward via unified-planning, pyperplan), ``planner`` (facade and
closed-loop controllers), ``execute`` (episodes in option simulators), ``pddl_text``
(PPDDL/PDDL writers), ``planfile`` (Fast Downward plan files), ``problem_io`` (problem.json).
"""

from kinesym.planning.execute import Episode, ExecutionReport, evaluate, run_episode
from kinesym.planning.planner import (
    PLANNERS,
    OpenLoopController,
    PlanResult,
    PolicyController,
    ReplanningController,
    make_controller,
    plan,
    plan_success_probability,
)

__all__ = [
    "PLANNERS",
    "Episode",
    "ExecutionReport",
    "OpenLoopController",
    "PlanResult",
    "PolicyController",
    "ReplanningController",
    "evaluate",
    "make_controller",
    "plan",
    "plan_success_probability",
    "run_episode",
]
