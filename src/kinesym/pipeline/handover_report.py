"""The ``kinesym handover`` report as dataclasses: trials, per-mode summaries, paired fluency.

:class:`HandoverTrial` is one trial of one mode; :func:`summarize` turns the trials into a
:class:`HandoverReport`, whose :meth:`~HandoverReport.to_dict` is ``report.json`` (the contract
keys ``n_demos``, ``success_rate``, ``trials``, ``baselines`` and the breakdowns, in a fixed
order). Readers (the CLI's table, the figures, ``index.html``) use the attributes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from kinesym.pipeline.handover_run import HandoverConfig, HandoverModel

#: The modes a report compares: the headline mode first, then the two baselines.
MODES = ("interaction_promp", "no_phase_estimation", "wait_then_reach")
#: The modes that estimate the phase (their by-direction summaries carry ``median_phase_error``).
PHASE_MODES = MODES[:2]
#: The fluency means a paired comparison reports, in report order.
FLUENCY_KEYS = ("handover_s", "human_idle_s", "robot_idle_s")

DEFINITIONS = {
    "reach_mode": "how the headline mode's robot trajectory was made: 'interaction_promp' = the Interaction ProMP "
                  "conditioned on the glove at its estimated phases, alone; 'interaction_promp+ik_goal' = the same with "
                  "the IK solution of the goal it predicts faded into the second half (the default; "
                  "--no-goal-correction turns it off). The no_phase_estimation baseline uses the same setting",
    "success": "physics judge: exchange within the time limit; object ends held by the receiver (give: the human's "
               "grasp constraint and glove contact, no finger contact; take: both fingers on it within their limits, "
               "no human constraint or glove contact) and released by the giver; never below the table top or held "
               "by nobody for > 0.1 s; no robot-human contact",
    "phase_error": "median |estimated - true phase| over the trial's frames with >= 30 % of the hand's motion "
                   "observed (true phase from the detected onset to the hand's arrival)",
    "handover_s": "from the hand's onset to the exchange (give: the hand closed and the robot opens; take: the human "
                  "lets go)",
    "human_idle_s": "time the hand waits at the handover point before the exchange (Hoffman 2019)",
    "robot_idle_s": "time the arm is still (< 0.02 rad/s) between the hand's onset and the start of the exchange "
                    "action (Hoffman 2019)",
    "min_human_distance_m": "smallest distance between the robot's and the human's collision shapes over the "
                            "trial (the object is a separate body; capped at 0.3 m)",
    "paired": "mean fluency per mode over the motions every mode handed over successfully (like with like)",
    "baselines": "the first baseline_motions unseen trial motions of each direction (config) with wait_then_reach (wait until the hand stops, then an IK reach in the "
                 "demonstrations' mean duration) and no_phase_estimation (the Interaction ProMP conditioned at the "
                 "nominal speed's phases)",
}


@dataclass(frozen=True)
class HandoverTrial:
    """One trial of one mode (the report's trial row plus what the figures need).

    Times are seconds of simulated time, ``None`` where the trial had no exchange;
    ``update_ms`` and ``locate_ms`` are median wall-clock milliseconds per camera frame.
    ``phase_track`` holds ``(true phase, estimated phase)`` per frame after the detected onset.
    """

    direction: str
    mode: str
    speed_factor: float
    success: bool
    reason: str
    phase_error: float | None
    handover_s: float | None
    human_idle_s: float | None
    robot_idle_s: float | None
    min_human_distance_m: float
    update_ms: float | None
    locate_ms: float | None
    phase_track: tuple[tuple[float, float], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """The report's keys for a trial."""
        return {"direction": self.direction, "speed_factor": self.speed_factor, "success": self.success,
                "reason": self.reason, "phase_error": self.phase_error, "handover_s": self.handover_s,
                "human_idle_s": self.human_idle_s, "robot_idle_s": self.robot_idle_s,
                "min_human_distance_m": self.min_human_distance_m}


def _mean(values: list[float | None]) -> float | None:
    vals = [v for v in values if v is not None and np.isfinite(v)]
    return float(np.mean(vals)) if vals else None


def _median(values: list[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return float(np.median(vals)) if vals else None


@dataclass(frozen=True)
class ModeSummary:
    """Success rate and mean fluency of one mode's trials (failed trials' times are those of their
    exchange, when one happened); ``median_phase_error`` only where the mode estimates the phase
    (``has_phase``), as in ``by_direction``."""

    success_rate: float | None
    human_idle_s: float | None
    handover_s: float | None
    robot_idle_s: float | None
    n_trials: int
    median_phase_error: float | None = None
    has_phase: bool = False

    @classmethod
    def of(cls, results: list[HandoverTrial], *, with_phase: bool = False) -> ModeSummary:
        """The summary of ``results``; ``with_phase`` adds the median of their phase errors."""
        return cls(success_rate=float(np.mean([r.success for r in results])) if results else None,
                   human_idle_s=_mean([r.human_idle_s for r in results]),
                   handover_s=_mean([r.handover_s for r in results]),
                   robot_idle_s=_mean([r.robot_idle_s for r in results]),
                   n_trials=len(results),
                   median_phase_error=_median([r.phase_error for r in results]) if with_phase else None,
                   has_phase=with_phase)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"success_rate": self.success_rate, "human_idle_s": self.human_idle_s,
                               "handover_s": self.handover_s, "robot_idle_s": self.robot_idle_s,
                               "n_trials": self.n_trials}
        if self.has_phase:
            out["median_phase_error"] = self.median_phase_error
        return out


@dataclass(frozen=True)
class PairedFluency:
    """Mean fluency per mode over the motions *every* mode handed over successfully.

    Attributes
    ----------
    n_trials : int
        Motions every mode handed over.
    means : dict of str to dict of str to float or None
        ``means[mode][key]`` for ``key`` in :data:`FLUENCY_KEYS` (s).
    """

    n_trials: int
    means: dict[str, dict[str, float | None]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"n_trials": self.n_trials, **{m: dict(v) for m, v in self.means.items()}}


def paired(results: list[HandoverTrial]) -> PairedFluency:
    """Mean fluency per mode over the motions *every* mode handed over successfully.

    The unpaired means of a baseline leave out its timeouts and keep its premature exchanges
    that then dropped the object; on the same successful motions the times compare like with like.
    """
    keys = sorted({(r.direction, r.speed_factor) for r in results})
    by = {(r.direction, r.speed_factor, r.mode): r for r in results}
    modes = [m for m in MODES if any(r.mode == m for r in results)]
    both = [k for k in keys if all(by.get((*k, m)) is not None and by[(*k, m)].success for m in modes)]
    return PairedFluency(len(both), {m: {key: _mean([getattr(by[(*k, m)], key) for k in both])
                                         for key in FLUENCY_KEYS} for m in modes})


def reach_mode(cfg: HandoverConfig) -> str:
    """How the robot's trajectory was made in the headline mode: the conditioned Interaction ProMP alone,
    or with the IK solution of its predicted goal faded into the end (:class:`InteractionController`)."""
    return "interaction_promp+ik_goal" if cfg.goal_correction else "interaction_promp"


@dataclass(frozen=True)
class HandoverReport:
    """``report.json`` of ``kinesym handover`` (:meth:`to_dict`; keys in this order).

    The headline figures (``success_rate``, the fluency means, ``trials``) are those of the
    ``interaction_promp`` mode, run as ``reach_mode`` says; ``baselines`` and
    ``baseline_trials`` hold the other modes, ``paired`` the like-with-like comparison over
    all trials (``"all"``) and per direction, ``by_direction`` every mode per direction.
    """

    mode: str
    reach_mode: str
    robot: str
    n_demos: int
    n_demos_by_direction: dict[str, int]
    success_rate: float | None
    success_rate_by_direction: dict[str, float | None]
    median_phase_error: float | None
    human_idle_s: float | None
    handover_s: float | None
    min_human_distance_m: float | None
    median_update_ms: float | None
    median_locate_ms: float | None
    trials: list[HandoverTrial]
    baselines: dict[str, ModeSummary]
    paired: dict[str, PairedFluency]
    baseline_trials: dict[str, list[HandoverTrial]]
    by_direction: dict[str, dict[str, ModeSummary]]
    seconds: float
    config: dict[str, Any]
    definitions: dict[str, str] = field(default_factory=lambda: DEFINITIONS)

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of ``report.json``."""
        return {
            "mode": self.mode,
            "reach_mode": self.reach_mode,
            "robot": self.robot,
            "n_demos": self.n_demos,
            "n_demos_by_direction": dict(self.n_demos_by_direction),
            "success_rate": self.success_rate,
            "success_rate_by_direction": dict(self.success_rate_by_direction),
            "median_phase_error": self.median_phase_error,
            "human_idle_s": self.human_idle_s,
            "handover_s": self.handover_s,
            "min_human_distance_m": self.min_human_distance_m,
            "median_update_ms": self.median_update_ms,
            "median_locate_ms": self.median_locate_ms,
            "trials": [t.to_dict() for t in self.trials],
            "baselines": {m: s.to_dict() for m, s in self.baselines.items()},
            "paired": {k: p.to_dict() for k, p in self.paired.items()},
            "baseline_trials": {m: [t.to_dict() for t in ts] for m, ts in self.baseline_trials.items()},
            "by_direction": {d: {m: s.to_dict() for m, s in modes.items()} for d, modes in self.by_direction.items()},
            "seconds": self.seconds,
            "config": self.config,
            "definitions": self.definitions,
        }


def summarize(cfg: HandoverConfig, models: dict[str, HandoverModel], results: list[HandoverTrial],
              seconds: float) -> HandoverReport:
    """The report of ``results`` (every mode's trials) for ``cfg`` and the fitted ``models``."""
    ours = [r for r in results if r.mode == "interaction_promp"]
    headline = ModeSummary.of(ours)
    ran = [m for m in MODES if any(r.mode == m for r in results)]
    by_dir = {d: {m: ModeSummary.of([r for r in results if r.direction == d and r.mode == m],
                                    with_phase=m in PHASE_MODES) for m in ran} for d in cfg.directions}
    return HandoverReport(
        mode="interaction_promp",
        reach_mode=reach_mode(cfg),
        robot=cfg.robot,
        n_demos=int(sum(m.n_demos for m in models.values())),
        n_demos_by_direction={d: m.n_demos for d, m in models.items()},
        success_rate=headline.success_rate,
        success_rate_by_direction={d: by_dir[d]["interaction_promp"].success_rate for d in cfg.directions},
        median_phase_error=_median([r.phase_error for r in ours]),
        human_idle_s=headline.human_idle_s,
        handover_s=headline.handover_s,
        min_human_distance_m=float(min(r.min_human_distance_m for r in ours)) if ours else None,
        median_update_ms=_median([r.update_ms for r in ours]),
        median_locate_ms=_median([r.locate_ms for r in ours]),
        trials=ours,
        baselines={m: ModeSummary.of([r for r in results if r.mode == m]) for m in MODES[1:] if m in ran},
        paired={"all": paired(results), **{d: paired([r for r in results if r.direction == d])
                                           for d in cfg.directions}},
        baseline_trials={m: [r for r in results if r.mode == m] for m in MODES[1:]},
        by_direction=by_dir,
        seconds=seconds,
        config=cfg.to_dict(),
    )
