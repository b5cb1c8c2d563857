"""Goal grounding for the tabletop's tasks: one conjunct at a time, from option data.

A :class:`~kinesym.collab.tasks.TabletopTask` is a conjunction of one condition per object
("green in the left tray", "yellow in the partner's hand"). Random exploration rarely meets
all of them at once, but each alone often, so each conjunct's symbols are grounded with
:func:`kinesym.symbols.ppddl.ground_goal` from the data's states where it holds against those
where it does not; the goal is their union. :meth:`TaskGoal.ground` has the signature of
:data:`kinesym.symbols.ppddl.GoalGrounder`, so it is handed to
:func:`~kinesym.symbols.ppddl.write_planning_files` by the caller.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from kinesym.collab.state import StateLayout
from kinesym.collab.tasks import HUMAN, TabletopTask, at_target
from kinesym.errors import PlanningError
from kinesym.symbols.ppddl import ground_goal

#: A goal-conjunct symbol must hold in this share of the states where the conjunct holds. Below
#: :func:`kinesym.symbols.ppddl.ground_goal`'s 0.9: a tray can be covered by two symbols (an
#: object standing or fallen over); the goal then names the one most states (the placing) reach.
GOAL_FRACTION = 0.5


@dataclass(frozen=True)
class TaskGoal:
    """The goal of ``task`` over states laid out as ``layout`` describes."""

    task: TabletopTask
    layout: StateLayout

    def ground(self, model: Any, data: Any, max_other: int = 2000) -> tuple[frozenset[str], str]:
        """Goal symbols of the task, grounded conjunct by conjunct from the states of ``data``.

        Each conjunct's candidates are the symbols that constrain the object's position (or
        the hand's holding), holding in at least :data:`GOAL_FRACTION` of the states where it
        holds; at most ``max_other`` other states (a seeded sample) are ruled out.

        Returns
        -------
        goal : frozenset of str
            Model symbol names.
        source : str
            How the goal was grounded (for ``problem.json``).

        Raises
        ------
        PlanningError
            If no state of the data satisfies some conjunct.
        """
        states = np.concatenate([np.asarray(data.s, float), np.asarray(data.s_next, float)])
        rng = np.random.default_rng(0)
        goal: set[str] = set()
        counts = []
        for color, target in self.task.targets.items():
            holds = np.array([at_target(self.layout, x, color, target) for x in states], dtype=bool)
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
