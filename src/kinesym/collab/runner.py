"""The tabletop's option runner: availability, exploration, execution and the outcome log.

:class:`OptionRunner` holds the grounded :mod:`option objects <kinesym.collab.options>` of
one domain. It answers which options can start in a perceived state, weighs them for data
collection, runs one in the scene and keeps the episode's outcome log: one record per
executed option (``option``, ``success``, ``reason``, option-specific entries such as
``passed``, and ``seconds`` of simulated time). Every outcome record is written here.

Exploration (data collection only): a "curious" robot. An option already run ``n`` times
from the same perceived state in this episode has weight ``1 / (1 + n)^2``, and none after
:data:`MAX_RETRIES`: a pick that keeps failing on the same object is not retried over and
over (uniform choice spent most samples that way); when nothing new is left to try the
episode ends and a new layout starts.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kinesym.collab.options import SkillsSource, TabletopOption
from kinesym.collab.state import StateLayout

#: Exploration tries an option at most this often from one perceived state per episode.
MAX_RETRIES = 2


@dataclass(frozen=True)
class OptionOutcome:
    """One executed option of an episode, as the physics judged it.

    Attributes
    ----------
    option : str
        The option's name (``pick_green``, ``place_left_tray``, ...).
    success : bool
    reason : str
        ``""`` on success, else why not.
    seconds : float
        Simulated time it took (s, rounded to ms).
    extra : dict
        Option-specific entries (a pass option's ``passed`` colour).
    """

    option: str
    success: bool
    reason: str
    seconds: float
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The episode log's JSON record: ``option``, ``success``, ``reason``, the extras, ``seconds``."""
        return {"option": self.option, "success": self.success, "reason": self.reason, **self.extra,
                "seconds": self.seconds}


class OptionRunner:
    """Availability, exploration weights and execution of a fixed list of options.

    Parameters
    ----------
    options : sequence of TabletopOption
        In the domain's option order.
    layout : StateLayout
        The state vector's layout.
    """

    def __init__(self, options: Sequence[TabletopOption], layout: StateLayout) -> None:
        self.options = tuple(options)
        self.layout = layout
        #: Physical outcome of each option of the episode (``option``, ``success``, ``reason``, ``seconds``).
        self.outcomes: list[OptionOutcome] = []
        self._tried: dict[tuple[bytes, int], int] = {}

    @property
    def names(self) -> tuple[str, ...]:
        """The options' names, in order."""
        return tuple(o.name for o in self.options)

    def reset(self) -> None:
        """Start a new episode: an empty outcome log, nothing tried yet."""
        self.outcomes = []
        self._tried = {}

    def available(self, s: np.ndarray) -> np.ndarray:
        """Initiation labels, bool (n_options,), of the perceived state ``s``."""
        return np.array([o.available(self.layout, s) for o in self.options], dtype=bool)

    def exploration_weights(self, s: np.ndarray, available: np.ndarray) -> list[float]:
        """Data-collection weights (module docstring): fewer the more often tried from ``s``."""
        key = np.asarray(s, float).tobytes()
        tried = [self._tried.get((key, k), 0) for k in range(len(self.options))]
        return [1.0 / (1 + n) ** 2 if a and n < MAX_RETRIES else 0.0 for n, a in zip(tried, available, strict=True)]

    def run(self, k: int, s: np.ndarray, scene: Any, skills: SkillsSource,
            rng: random.Random) -> tuple[int, float, dict[str, Any]]:
        """Run option ``k`` from the perceived state ``s`` in ``scene``.

        Returns
        -------
        steps : int
            Whole physics steps the option took.
        seconds : float
            ``steps`` times the physics step (s).
        info : dict
            The option's outcome (``success``, ``reason``, ...).
        """
        key = (np.asarray(s, float).tobytes(), k)
        self._tried[key] = self._tried.get(key, 0) + 1
        t0, clock0 = scene.world.time_s, scene.partner.clock
        info = self.options[k].run(scene, skills, rng)
        # whole physics steps, so the reward does not depend on the float sum of a reused world's clock
        steps = int(round((scene.world.time_s - t0) / scene.world.dt))
        info.setdefault("t_start", round(clock0, 3))  # on the episode's clock (the partner's timeline too)
        return steps, steps * scene.world.dt, info

    def log(self, k: int, info: dict[str, Any], seconds: float) -> None:
        """Append option ``k``'s outcome to the episode's log."""
        extra = {key: v for key, v in info.items() if key not in ("success", "reason")}
        self.outcomes.append(OptionOutcome(self.options[k].name, info["success"], info["reason"], round(seconds, 3),
                                           extra))
