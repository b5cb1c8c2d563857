"""Synthetic reaches with two posture families: the elbow swivel switches across the table.

A redundant arm reaches a point in more than one posture. Here the redundant joint (q3, the
elbow swivel) is "out" (+``swivel`` rad) for objects left of the switch line ``y = y_switch``
and "in" (−``swivel`` rad) right of it, with a sharp logistic switch of width
``switch_width`` m; the other joints are the smooth goal of :func:`kinesym.promp.synthetic.goal_joints`.
The object's height is fixed (its z coordinates vary by sensor noise only), so the 9-D object
state holds three noise-only dims. One linear-Gaussian ProMP averages the two families near
the switch; a mixture whose components are the families does not. Demonstrations come from
:func:`kinesym.promp.synthetic.reach_demos` with this goal; no simulator runs.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from kinesym.errors import InvalidParameterError
from kinesym.promp.synthetic import goal_joints, reach_demos
from kinesym.types import Demonstration

FAMILY_REGION = ((0.5, 0.8), (-0.35, 0.15))  #: (x range, y range) of the object centroid, m
SWITCH_Y = -0.1  #: the y (m) where the swivel switches family
SWIVEL_JOINT = 2  #: index of the elbow swivel among the 7 joints


def family_of(state9: np.ndarray) -> int:
    """1 where the swivel is out (left of the switch line), else 0."""
    return int(state9[1] > SWITCH_Y)


def two_family_goal(state9: np.ndarray, *, swivel: float = 0.9, switch_width: float = 0.005) -> np.ndarray:
    """Joint goal (rad), shape (7,): the smooth goal with the swivel set by the family (module docstring)."""
    q = goal_joints(state9)
    side = np.tanh((state9[1] - SWITCH_Y) / switch_width)  # ±1 away from the line, sharp across it
    q[SWIVEL_JOINT] = swivel * side
    return q


def one_family_goal(state9: np.ndarray, *, swivel: float = 0.9) -> np.ndarray:
    """Joint goal (rad), shape (7,): :func:`two_family_goal` with the swivel out everywhere."""
    q = goal_joints(state9)
    q[SWIVEL_JOINT] = swivel
    return q


def two_family_demos(n_demos: int = 36, *, seed: int = 0, families: int = 2, **kwargs: Any) -> list[Demonstration]:
    """Reach-to-grasp demonstrations over :data:`FAMILY_REGION` with :func:`two_family_goal`.

    Parameters
    ----------
    n_demos, seed
    families : {2, 1}
        1 gives the control data: the same reaches with :func:`one_family_goal` (no switch).
    **kwargs
        ``steps`` (default (50, 70)), ``noise_std`` (2e-3), ``variability`` (0.02), as for
        :func:`kinesym.promp.synthetic.reach_demos`.

    Returns
    -------
    list of Demonstration
        9 context dims (the object state; its three z dims are a fixed height plus noise) and
        7 joints; ``meta["family"]`` is the posture family (0 or 1; 1 throughout for one family).
    """
    if families not in (1, 2):
        raise InvalidParameterError(f"families must be 1 or 2, got {families!r}")
    options = {"steps": (50, 70), "noise_std": 2e-3, "variability": 0.02, **kwargs}
    goal = two_family_goal if families == 2 else one_family_goal
    demos = reach_demos(n_demos, seed=seed, region=FAMILY_REGION, goal=goal, **options)
    for demo in demos:
        demo.meta["family"] = int(families == 1 or demo.meta["centroid"][1] > SWITCH_Y)
    return demos


def one_family_demos(n_demos: int = 36, *, seed: int = 0, **kwargs: Any) -> list[Demonstration]:
    """The control of :func:`two_family_demos`: the same region, goal, noise-only heights and
    variability, one posture family (``two_family_demos(..., families=1)``)."""
    return two_family_demos(n_demos, seed=seed, families=1, **kwargs)
