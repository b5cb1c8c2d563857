"""Fluency of a human-robot team from one timeline of who was doing what, and when.

Hoffman's objective fluency metrics (G. Hoffman, "Evaluating Fluency in Human–Robot
Collaboration", IEEE Transactions on Human-Machine Systems 49(3), 2019, §IV), computed
from the activity intervals of the two agents over the task's span ``[t0, t_end]``:

* **human idle time** — the time the human is not acting: ``T − |H|``;
* **robot idle time** — the time the robot is not acting: ``T − |R|``;
* **concurrent activity** — the share of the task in which both act: ``|H ∩ R| / T``;
* **functional delay** — the time between the end of one agent's activity and the start
  of the *other* agent's next one while neither acts (the one waits for the other to hand
  on): the sum of the gaps of ``H ∪ R`` whose closing activity belongs to the other agent
  than the opening one;
* **team completion time** — ``T = t_end − t0``.

``|X|`` is the total length of the union of an agent's intervals (overlapping intervals of
one agent count once). Identities the tests check: ``T − |H ∪ R|`` is the time both are
idle, and ``|H ∪ R| = |H| + |R| − |H ∩ R|``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from kinesym.errors import InvalidParameterError

HUMAN, ROBOT = "human", "robot"
ACTORS = (HUMAN, ROBOT)


@dataclass(frozen=True)
class Activity:
    """One agent acting over ``[start_s, end_s]`` (seconds on the episode's clock).

    Attributes
    ----------
    actor : {"human", "robot"}
    start_s, end_s : float
    label : str
        What it did (an option, a partner primitive, a request, ...).
    """

    actor: str
    start_s: float
    end_s: float
    label: str = ""

    def __post_init__(self) -> None:
        if self.actor not in ACTORS:
            raise InvalidParameterError(f"actor must be one of {ACTORS}, got {self.actor!r}")
        if not (np.isfinite(self.start_s) and np.isfinite(self.end_s)) or self.end_s < self.start_s:
            raise InvalidParameterError(
                f"an activity needs finite start <= end, got [{self.start_s}, {self.end_s}]"
            )


@dataclass(frozen=True)
class FluencyMetrics:
    """Hoffman's (2019) objective fluency metrics of one episode (or their medians).

    Attributes
    ----------
    human_idle_s, robot_idle_s : float
        Seconds each agent was not acting.
    concurrent_activity : float
        Share of the team time in which both acted, in [0, 1].
    functional_delay_s : float
        Seconds spent handing on between the agents with neither acting.
    team_time_s : float
        Team completion time.
    """

    human_idle_s: float
    robot_idle_s: float
    concurrent_activity: float
    functional_delay_s: float
    team_time_s: float

    def to_dict(self) -> dict[str, float]:
        """The report's ``fluency`` object (these five keys)."""
        return {
            "human_idle_s": self.human_idle_s,
            "robot_idle_s": self.robot_idle_s,
            "concurrent_activity": self.concurrent_activity,
            "functional_delay_s": self.functional_delay_s,
            "team_time_s": self.team_time_s,
        }


def union(intervals: Iterable[tuple[float, float]]) -> list[tuple[float, float]]:
    """Sorted, disjoint intervals covering the same time as ``intervals``."""
    out: list[list[float]] = []
    for a, b in sorted(intervals):
        if out and a <= out[-1][1]:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return [(a, b) for a, b in out]


def length(intervals: Iterable[tuple[float, float]]) -> float:
    """Total time covered by ``intervals`` (overlaps counted once)."""
    return float(sum(b - a for a, b in union(intervals)))


def intersection(
    first: Sequence[tuple[float, float]], second: Sequence[tuple[float, float]]
) -> float:
    """Time covered by both interval sets."""
    total, i, j = 0.0, 0, 0
    a, b = union(first), union(second)
    while i < len(a) and j < len(b):
        lo, hi = max(a[i][0], b[j][0]), min(a[i][1], b[j][1])
        total += max(0.0, hi - lo)
        if a[i][1] < b[j][1]:
            i += 1
        else:
            j += 1
    return float(total)


def _clip(activities: Sequence[Activity], t0: float, t_end: float) -> list[Activity]:
    return [Activity(x.actor, max(x.start_s, t0), min(x.end_s, t_end), x.label)
            for x in activities if x.end_s > t0 and x.start_s < t_end]


def functional_delay(activities: Sequence[Activity]) -> float:
    """Seconds of the gaps of the joint activity that hand on from one agent to the other.

    A gap is a stretch where neither agent acts, between the joint activity's pieces; it
    counts when the activity that ends it is the other agent's than the one that opened it
    (a robot finishing, the human starting after a pause). An agent's own pause between two
    of its actions is its idle time, not a functional delay.
    """
    events = sorted(activities, key=lambda x: (x.start_s, x.end_s))
    delay, last_end, last_actor = 0.0, None, None
    for x in events:
        if last_end is not None and x.start_s > last_end:
            if x.actor != last_actor:
                delay += x.start_s - last_end
            last_end, last_actor = x.end_s, x.actor
        elif last_end is None or x.end_s >= last_end:
            last_end, last_actor = x.end_s, x.actor
    return float(delay)


def fluency(
    activities: Sequence[Activity], t0: float = 0.0, t_end: float | None = None
) -> FluencyMetrics:
    """Hoffman's metrics (module docstring) of one episode's timeline.

    Parameters
    ----------
    activities : sequence of Activity
    t0 : float
        Task start (default 0).
    t_end : float, optional
        Task end (default: the last activity's end). Activities are clipped to ``[t0, t_end]``.

    Raises
    ------
    InvalidParameterError
        If ``t_end < t0``.
    """
    if t_end is None:
        t_end = max((x.end_s for x in activities), default=t0)
    if not (np.isfinite(t0) and np.isfinite(t_end)) or t_end < t0:
        raise InvalidParameterError(f"task span must be finite with t0 <= t_end, got [{t0}, {t_end}]")
    acts = _clip(activities, t0, t_end)
    team = float(t_end - t0)
    human = [(x.start_s, x.end_s) for x in acts if x.actor == HUMAN]
    robot = [(x.start_s, x.end_s) for x in acts if x.actor == ROBOT]
    both = intersection(human, robot)
    return FluencyMetrics(
        human_idle_s=team - length(human),
        robot_idle_s=team - length(robot),
        concurrent_activity=both / team if team > 0 else 0.0,
        functional_delay_s=functional_delay(acts),
        team_time_s=team,
    )


def median_fluency(episodes: Sequence[FluencyMetrics]) -> FluencyMetrics:
    """Per-metric medians over episodes (the report's summary).

    Raises
    ------
    InvalidParameterError
        If ``episodes`` is empty.
    """
    if not episodes:
        raise InvalidParameterError("median_fluency needs at least one episode")
    keys = FluencyMetrics.__dataclass_fields__
    return FluencyMetrics(**{k: float(np.median([getattr(e, k) for e in episodes])) for k in keys})
