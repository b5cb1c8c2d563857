"""Execute plans and policies in an option-domain simulator and measure how often they succeed.

The domain is anything with the gymnasium-like option API of :mod:`kinesym.options`
(``reset(seed)``, ``options``, ``available(s)``, ``step(option)``, ``is_goal(s)``); the
abstraction is a function from a real state to the abstract state (the learned symbols that
hold in it, named as in the planning problem). Closed loop: the controller sees the
re-estimated abstract state before every option.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from kinesym.errors import InvalidParameterError
from kinesym.planning.space import State
from kinesym.types import Operator


class OptionDomain(Protocol):
    """The option-simulator interface execution relies on."""

    options: Any

    def reset(self, seed: int) -> np.ndarray: ...
    def available(self, s: np.ndarray) -> Any: ...
    def step(self, option: str) -> tuple[np.ndarray, float, bool, dict]: ...
    def is_goal(self, s: np.ndarray) -> bool: ...


class Controller(Protocol):
    """Chooses the next operator from the current abstract state (None = stop).

    Closed-loop controllers may also offer ``block(state, operator)`` (see :func:`run_episode`).
    """

    replans: int

    def reset(self) -> None: ...
    def act(self, state: State) -> Operator | None: ...


@dataclass(frozen=True)
class Episode:
    """One execution: whether it reached the goal, the options run and why it stopped."""

    seed: int
    success: bool
    options: list[str]
    reward: float
    reason: str
    #: The abstract state observed right after ``reset`` (where the prediction starts).
    start: frozenset[str] = frozenset()


@dataclass(frozen=True)
class ExecutionReport:
    """Success statistics over ``trials`` episodes.

    Attributes
    ----------
    success_rate : float
        Fraction of episodes whose real state satisfied the domain's goal.
    trials : int
    mean_options : float
        Mean number of options run per episode.
    reasons : dict of str to int
        How many episodes stopped for each reason (``"goal"``, ``"option unavailable: x"``, ...).
    """

    success_rate: float
    trials: int
    mean_options: float
    mean_reward: float
    replans: int
    reasons: dict[str, int]
    episodes: list[Episode] = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (episodes reduced to seed, success and length)."""
        return {
            "success_rate": self.success_rate,
            "trials": self.trials,
            "mean_options": self.mean_options,
            "mean_reward": self.mean_reward,
            "replans": self.replans,
            "reasons": self.reasons,
        }


def run_episode(
    domain: OptionDomain,
    controller: Controller,
    abstract: Callable[[np.ndarray], State],
    seed: int,
    max_options: int = 200,
    goal_test: Callable[[np.ndarray], bool] | None = None,
    max_blocks: int = 5,
    max_repeats: int = 4,
) -> Episode:
    """Run one episode from ``domain.reset(seed)`` until the goal, a stop, or ``max_options``.

    ``goal_test(s)`` decides success (default ``domain.is_goal``), e.g. a real-state test of
    a user-chosen goal such as "the light is on". When the chosen option is unavailable in
    the real state, a controller with ``block(state, operator)`` is told and asked again
    (at most ``max_blocks`` times per step); otherwise the episode fails. An operator run
    ``max_repeats`` times in a row from the same abstract state without changing it is
    blocked there too (the model expected a change; retrying a loop wastes the budget).
    """
    is_goal = domain.is_goal if goal_test is None else goal_test
    s = domain.reset(seed)
    controller.reset()
    start = frozenset(abstract(s))
    names = list(domain.options)
    ran: list[str] = []
    total = 0.0
    repeats, last = 0, None
    for _ in range(max_options):
        if is_goal(s):
            return Episode(seed, True, ran, total, "goal", start=start)
        op = controller.act(abstract(s))
        if op is None:
            return Episode(seed, False, ran, total, "no plan from the observed state", start=start)
        if op.option not in names:
            return Episode(
                seed, False, ran, total, f"operator {op.name} names unknown option {op.option}",
                start=start,
            )
        avail = np.asarray(domain.available(s), bool)
        blocks = 0
        while not avail[names.index(op.option)]:
            # the model's precondition is wrong here: tell a closed-loop controller, ask again
            block = getattr(controller, "block", None)
            if block is None or blocks >= max_blocks:
                return Episode(seed, False, ran, total, f"option unavailable: {op.option}", start=start)
            block(abstract(s), op)
            blocks += 1
            op = controller.act(abstract(s))
            if op is None:
                return Episode(seed, False, ran, total, "no plan avoiding unavailable options", start=start)
            if op.option not in names:
                return Episode(seed, False, ran, total, f"operator {op.name} names unknown option", start=start)
        before = abstract(s)
        s, r, done, _ = domain.step(op.option)
        ran.append(op.option)
        total += float(r)
        # an option that keeps leaving the abstract state unchanged, against the model's
        # prediction, is treated like an unavailable one (block it here and replan)
        repeats = repeats + 1 if (abstract(s) == before and last == (before, op.name)) else 0
        last = (before, op.name)
        if repeats + 1 >= max_repeats and hasattr(controller, "block"):
            controller.block(before, op)
            repeats, last = 0, None
        if is_goal(s):
            return Episode(seed, True, ran, total, "goal", start=start)
        if done:
            return Episode(seed, False, ran, total, "episode ended off the goal", start=start)
    ok = bool(is_goal(s))
    return Episode(seed, ok, ran, total, "goal" if ok else "option budget exhausted", start=start)


def evaluate(
    domain: OptionDomain,
    controller: Controller,
    abstract: Callable[[np.ndarray], State],
    trials: int,
    seed: int = 0,
    max_options: int = 200,
    goal_test: Callable[[np.ndarray], bool] | None = None,
) -> ExecutionReport:
    """Success rate of ``controller`` over episodes seeded ``seed, seed + 1, ..., seed + trials − 1``.

    Raises
    ------
    InvalidParameterError
        If ``trials < 1`` or ``max_options < 1``.
    """
    if trials < 1:
        raise InvalidParameterError(f"trials must be >= 1, got {trials}")
    if max_options < 1:
        raise InvalidParameterError(f"max_options must be >= 1, got {max_options}")
    start_replans = controller.replans
    episodes = [
        run_episode(domain, controller, abstract, seed + i, max_options, goal_test)
        for i in range(trials)
    ]
    reasons: dict[str, int] = {}
    for e in episodes:
        reasons[e.reason] = reasons.get(e.reason, 0) + 1
    return ExecutionReport(
        success_rate=sum(e.success for e in episodes) / trials,
        trials=trials,
        mean_options=float(np.mean([len(e.options) for e in episodes])),
        mean_reward=float(np.mean([e.reward for e in episodes])),
        replans=controller.replans - start_replans,
        reasons=reasons,
        episodes=episodes,
    )
