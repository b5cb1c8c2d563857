"""The ``kinesym demo`` report as a dataclass: headline of the executed reach mode, per-mode figures.

:func:`summarize` turns the trials (:class:`~kinesym.pipeline.results.TrialResult`) into a
:class:`DemoReport`; its :meth:`~DemoReport.to_dict` is the payload of ``report.json`` (keys in
a fixed order; ``success_rate_promp_ik`` / ``median_grasp_error_m_promp_ik`` only when the IK
correction ran, the ``median_midpoint_error_m`` pair only when a task measured midpoints).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from kinesym.pipeline.recognition import recognition_summary
from kinesym.pipeline.results import MODE_KEYS, TrialResult

if TYPE_CHECKING:
    from kinesym.pipeline.job import DemoConfig
    from kinesym.pipeline.motion import MotionModelInfo
    from kinesym.types import Demonstration

#: What the report's numbers mean (written into report.json).
DEFINITIONS = {
    "reach_mode": "what was executed and judged: 'promp' = the conditioned ProMP's mean joint trajectory alone "
                  "(clipped to the joint limits; no IK anywhere in the reach), 'promp+ik' = the same with the IK "
                  "solution of the perceived grasp pose faded in over the second half (--ik-correction)",
    "success_rate": "fraction of trials whose executed reach (reach_mode) succeeded; trials[].success is the same "
                    "judgement per trial",
    "success": "physics judge: object lifted >= 5 cm and held 1 s, both fingers touching it and within their "
               "joint limits (human target: grasp point within hand_tolerance_m of the perceived hand)",
    "grasp_error_m": "distance from the hand's grasp point (between the fingertips) at the end of the reach to the "
                     "grasp target derived from the perception (perceived grasp points + centroid, "
                     "kinesym.sim.grasp_pose_from_points; for the human target: the perceived hand centroid)",
    "midpoint_error_m": "distance to the raw midpoint of the two perceived grasp points; these are points of the "
                        "visible surface, ~2 cm in front of / above the object's centre, so this is not a miss",
    "pure_promp": "figures of the reach mode 'promp' (always executed; the headline unless reach_mode is 'promp+ik')",
    "corrected": "figures of the reach mode 'promp+ik' (executed only with --ik-correction)",
    "region": "paper workspace: inside the demonstrated region or in the band up to margin_m outside it; "
              "table workspace: 'between' neighbouring demonstrated positions or 'anywhere' on it",
    "recognition": "boxes: medians over the trials of the perceived closing direction's yaw error against the "
                   "true box (modulo its symmetry) for the colour-mask grasp (mask_) and, with --recognize, for the "
                   "pose found by correspondence grouping of the box model (recognized_, also its full rotation "
                   "error up to the box's symmetries and its centre error), all on the same frames",
    "model": "the motion model the reaches were conditioned on (a ProMP or a mixture of ProMPs) and why",
    "context": "the perceived numbers the motion model is conditioned on (kinesym.pipeline.context)",
    "context_loo_median_end_error_m": "per candidate context: median leave-one-out distance of the forward "
                                      "kinematics of the conditioned final joints from the held-out demonstration's "
                                      "grasp target; the smallest is used",
}


def _median(values: list[float | None]) -> float | None:
    finite = [v for v in values if v is not None and np.isfinite(v)]
    return float(np.median(finite)) if finite else None


def _rate_of(flags: list[bool]) -> float | None:
    return float(np.mean(flags)) if flags else None


def _rate(results: list[TrialResult], key: str | None = None) -> float | None:
    """Success rate of ``results``: of the executed mode, or of mode ``key`` (trials where it ran)."""
    if key is None:
        return _rate_of([r.success for r in results])
    ran = [r.modes[key].success if key in r.modes else False for r in results]
    return float(np.mean(ran)) if ran else None


def _span(rows: list[TrialResult]) -> dict[str, float] | None:
    if not rows:
        return None
    xy = np.array([r.position[:2] for r in rows])
    return {"x_m": float(np.ptp(xy[:, 0])), "y_m": float(np.ptp(xy[:, 1]))}


@dataclass(frozen=True)
class ModeFigures:
    """Success rate and median errors (m) of one reach mode over the trials where it ran."""

    success_rate: float | None
    median_grasp_error_m: float | None


@dataclass(frozen=True)
class MidpointErrors:
    """Median distance (m) to the raw midpoint of the perceived grasp points: executed mode, pure ProMP."""

    median_m: float | None
    median_pure_promp_m: float | None


@dataclass(frozen=True)
class TeacherSummary:
    """How the scripted teacher did: its own grasps' success and its median reach error (m)."""

    grasp_success_rate: float | None
    median_reach_error_m: float | None

    def to_dict(self) -> dict[str, Any]:
        return {"grasp_success_rate": self.grasp_success_rate, "median_reach_error_m": self.median_reach_error_m}


@dataclass(frozen=True)
class DemoReport:
    """``report.json`` of ``kinesym demo`` (:meth:`to_dict`).

    ``success_rate`` and ``median_grasp_error_m`` are those of ``reach_mode``, the mode that ran;
    ``promp_ik`` holds the IK-corrected mode's figures when it ran, ``midpoint`` the medians of
    the midpoint error (executed mode, pure ProMP) when the task measures it.
    """

    target: str
    workspace: str
    reach_mode: str
    n_demos: int
    n_demos_requested: int
    n_trials: int
    success_rate: float | None
    success_rate_pure_promp: float | None
    correction: bool
    median_grasp_error_m: float | None
    median_grasp_error_m_pure_promp: float | None
    seconds: float
    by_region: dict[str, float | None]
    by_orientation: dict[str, float | None]
    trial_span_m: dict[str, float] | None
    model: MotionModelInfo | None
    context: list[str]
    recognize: bool
    recognition: dict[str, Any] | None
    context_loo_median_end_error_m: dict[str, float] | None
    teacher: TeacherSummary
    config: dict[str, Any]
    trials: list[TrialResult]
    promp_ik: ModeFigures | None = None
    midpoint: MidpointErrors | None = None
    definitions: dict[str, str] = field(default_factory=lambda: DEFINITIONS)

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of ``report.json``."""
        out: dict[str, Any] = {
            "target": self.target,
            "workspace": self.workspace,
            "reach_mode": self.reach_mode,
            "n_demos": self.n_demos,
            "n_demos_requested": self.n_demos_requested,
            "n_trials": self.n_trials,
            "success_rate": self.success_rate,
            "success_rate_pure_promp": self.success_rate_pure_promp,
            "correction": self.correction,
            "median_grasp_error_m": self.median_grasp_error_m,
            "median_grasp_error_m_pure_promp": self.median_grasp_error_m_pure_promp,
            "seconds": self.seconds,
            "by_region": dict(self.by_region),
            "by_orientation": dict(self.by_orientation),
            "trial_span_m": self.trial_span_m,
            "model": self.model.to_dict() if self.model else None,
            "context": list(self.context),
            "recognize": self.recognize,
            "recognition": self.recognition,
            "context_loo_median_end_error_m": self.context_loo_median_end_error_m,
            "teacher": self.teacher.to_dict(),
            "config": self.config,
            "definitions": self.definitions,
            "trials": [r.to_dict() for r in self.trials],
        }
        if self.promp_ik is not None:
            out["success_rate_promp_ik"] = self.promp_ik.success_rate
            out["median_grasp_error_m_promp_ik"] = self.promp_ik.median_grasp_error_m
        if self.midpoint is not None:
            out["median_midpoint_error_m"] = self.midpoint.median_m
            out["median_midpoint_error_m_pure_promp"] = self.midpoint.median_pure_promp_m
        return out


def summarize(cfg: DemoConfig, demos: list[Demonstration], rows: list[TrialResult], seconds: float, *,
              model_info: MotionModelInfo | None = None, context_names: tuple[str, ...] = (),
              context_scores: dict[str, float] | None = None) -> DemoReport:
    """The report: headline figures of the executed reach mode, per-mode figures and breakdowns."""
    pure, corr = MODE_KEYS["promp"], MODE_KEYS["promp+ik"]

    def errors(key: str, name: str = "grasp_error_m") -> list[float | None]:
        return [getattr(r.modes[key], name) for r in rows if key in r.modes]

    executed = MODE_KEYS[cfg.reach_mode]
    midpoints = errors(executed, "midpoint_error_m")
    return DemoReport(
        target=cfg.target,
        workspace=cfg.workspace,
        reach_mode=cfg.reach_mode,
        n_demos=len(demos),
        n_demos_requested=cfg.n_demos,
        n_trials=len(rows),
        success_rate=_rate(rows),
        success_rate_pure_promp=_rate(rows, pure) if rows else None,
        correction=cfg.ik_correction,
        median_grasp_error_m=_median(errors(executed)),
        median_grasp_error_m_pure_promp=_median(errors(pure)),
        seconds=seconds,
        by_region={g: _rate([r for r in rows if r.region == g]) for g in sorted({r.region for r in rows})},
        by_orientation={g: _rate([r for r in rows if r.orientation == g]) for g in sorted({r.orientation for r in rows})},
        trial_span_m=_span(rows),
        model=model_info,
        context=list(context_names),
        recognize=cfg.recognize,
        recognition=recognition_summary([r.perception for r in rows]),
        context_loo_median_end_error_m=context_scores,
        teacher=TeacherSummary(_rate_of([d.meta["grasp"]["success"] for d in demos if "grasp" in d.meta]),
                               _median([d.meta.get("reach_error_m") for d in demos])),
        config=cfg.to_dict(),
        trials=rows,
        promp_ik=ModeFigures(_rate(rows, corr), _median(errors(corr))) if cfg.ik_correction else None,
        midpoint=(MidpointErrors(_median(midpoints), _median(errors(pure, "midpoint_error_m")))
                  if any(m is not None for m in midpoints) else None),
    )
