"""The ``kinesym handover`` experiment: teach, fit the Interaction ProMP, run trials and baselines.

Per direction (``give``, ``take``): the teacher demonstrates ``n_demos`` handovers to seeded
hand motions (speed factors 0.7–1.4, handover points in
:data:`~kinesym.sim.handover_sim.HANDOVER_BOX`); one ProMP is fitted on the rows ``[glove xyz,
q1..q7]``. Then ``n_trials`` *unseen* motions (other seeds: new start and handover points,
curvatures, pauses, speeds 0.6–1.6) are each run three times from the same start: with the
Interaction ProMP and phase estimation (the reported mode), and with the two baselines
``no_phase_estimation`` and ``wait_then_reach``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kinesym.errors import InvalidParameterError, UnreachableTarget
from kinesym.pipeline.handover import InteractionController, WaitThenReach, glove_perceiver
from kinesym.promp import ProMP
from kinesym.sim.hand_motion import HandMotion, sample_hand_motion
from kinesym.sim.handover_judge import EpisodeLog
from kinesym.sim.handover_sim import (
    DIRECTIONS,
    HAND_START,
    HANDOVER_BOX,
    EpisodeConfig,
    HandoverScene,
)
from kinesym.sim.handover_teacher import demonstrate

MODES = ("interaction_promp", "no_phase_estimation", "wait_then_reach")
#: Observed fraction from which the phase error is reported.
PHASE_FROM = 0.3

Progress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class HandoverConfig:
    """Settings of ``kinesym handover``."""

    seed: int = 0
    n_demos: int = 18
    n_trials: int = 24
    directions: tuple[str, ...] = DIRECTIONS
    width: int = 160
    height: int = 120
    frame_hz: float = 15.0
    n_basis: int = 8
    demo_speeds: tuple[float, float] = (0.7, 1.4)
    trial_speeds: tuple[float, float] = (0.6, 1.6)
    baselines: bool = True
    #: Fade the IK solution of the goal the posterior predicts into the end of the Interaction ProMP's
    #: trajectory (``reach_mode`` ``"interaction_promp+ik_goal"``); False runs the conditioned ProMP alone
    #: (``"interaction_promp"``). Both baselines' modes are unchanged by it.
    goal_correction: bool = True

    def __post_init__(self) -> None:
        for name in ("seed", "n_demos", "n_trials", "width", "height", "n_basis"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer):
                raise InvalidParameterError(f"{name} must be an integer, got {v!r}")
        if self.seed < 0:
            raise InvalidParameterError(f"seed must be >= 0, got {self.seed}")
        if self.n_demos < 4:
            raise InvalidParameterError(f"n_demos must be >= 4 to fit the Interaction ProMP, got {self.n_demos}")
        if self.n_trials < 1:
            raise InvalidParameterError(f"n_trials must be >= 1, got {self.n_trials}")
        if not self.directions or any(d not in DIRECTIONS for d in self.directions):
            raise InvalidParameterError(f"directions must be a subset of {DIRECTIONS}, got {self.directions}")
        if not 15.0 <= self.frame_hz <= 60.0:
            raise InvalidParameterError(f"frame_hz must be in [15, 60] (camera frames per simulated second), "
                                        f"got {self.frame_hz}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def motions(cfg: HandoverConfig, direction: str, n: int, *, unseen: bool) -> list[HandMotion]:
    """Seeded hand motions: demonstrations, or unseen trial motions (disjoint seeds, wider speeds)."""
    base = np.random.SeedSequence([cfg.seed, DIRECTIONS.index(direction), 1 if unseen else 0])
    speeds = cfg.trial_speeds if unseen else cfg.demo_speeds
    return [sample_hand_motion(np.random.default_rng(s), start=HAND_START, target_box=HANDOVER_BOX,
                               speed_range=speeds) for s in base.spawn(n)]


@dataclass
class HandoverModel:
    """The Interaction ProMP of one direction and the facts learned with it."""

    direction: str
    promp: ProMP
    goal_offset: np.ndarray
    n_demos: int
    demo_logs: list[EpisodeLog] = field(default_factory=list, repr=False)


def teach(scene: HandoverScene, cfg: HandoverConfig, direction: str, progress: Progress | None = None) -> HandoverModel:
    """Demonstrate ``cfg.n_demos`` handovers and fit the ProMP over ``[glove xyz, q1..q7]``.

    Raises
    ------
    UnreachableTarget
        Fewer than 4 demonstrations succeeded.
    """
    ecfg = EpisodeConfig(frame_hz=cfg.frame_hz)
    demos = demonstrate(scene, direction, motions(cfg, direction, cfg.n_demos, unseen=False), glove_perceiver(),
                        config=ecfg, progress=(lambda i, n: progress(f"demos {direction}", i, n)) if progress else None)
    if len(demos) < 4:
        raise UnreachableTarget(f"only {len(demos)} of {cfg.n_demos} {direction} demonstrations succeeded; need >= 4")
    times = [t for t, _, _ in demos]
    rows = [r for _, r, _ in demos]
    promp = ProMP(cfg.n_basis).fit(rows, times=times)
    offsets = [scene.robot.fk(r[-1, 3:])[0] - r[-1, :3] for r in rows]
    return HandoverModel(direction, promp, np.mean(offsets, axis=0), len(demos), [log for _, _, log in demos])


@dataclass(frozen=True)
class TrialResult:
    """One trial of one mode (the report's trial row plus what the figures need)."""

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


def phase_track(ctrl: Any, motion: HandMotion) -> list[tuple[float, float]]:
    """(true phase, estimated phase) per frame after the detected onset; the true phase runs
    from the detected onset to the hand's arrival, as the demonstrations were cut."""
    onset = getattr(getattr(ctrl, "detector", None), "onset_s", None)
    if onset is None:
        return []
    span = max(motion.arrival_s - onset, 1e-6)
    return [(float(np.clip((r.t - onset) / span, 0.0, 1.0)), float(r.phase)) for r in ctrl.records
            if r.phase is not None]


def phase_error(track: list[tuple[float, float]]) -> float | None:
    """Median |estimated − true phase| over frames with >= :data:`PHASE_FROM` of the motion observed."""
    errs = [abs(e - z) for z, e in track if PHASE_FROM <= z < 1.0]
    return float(np.median(errs)) if errs else None


def controller_for(mode: str, model: HandoverModel, *, goal_correction: bool = True) -> Any:
    if mode == "interaction_promp":
        return InteractionController(model.promp, model.goal_offset, phase_estimation=True,
                                     correction=goal_correction)
    if mode == "no_phase_estimation":
        return InteractionController(model.promp, model.goal_offset, phase_estimation=False,
                                     correction=goal_correction)
    if mode == "wait_then_reach":
        return WaitThenReach(model.goal_offset, float(model.promp.duration_mean_))
    raise InvalidParameterError(f"mode must be one of {MODES}, got {mode!r}")


def run_trial(scene: HandoverScene, cfg: HandoverConfig, model: HandoverModel, motion: HandMotion, mode: str, *,
              record: bool = False) -> tuple[TrialResult, EpisodeLog]:
    """Run one motion with one mode; returns the result and the episode log."""
    ctrl = controller_for(mode, model, goal_correction=cfg.goal_correction)
    locate_ms: list[float] = []
    log = scene.run(model.direction, motion, ctrl, glove_perceiver(locate_ms),
                    config=EpisodeConfig(frame_hz=cfg.frame_hz), record=record)
    track = phase_track(ctrl, motion)
    updates = [r.update_ms for r in ctrl.records if r.update_ms is not None]
    return TrialResult(
        direction=model.direction, mode=mode, speed_factor=motion.speed_factor, success=log.success,
        reason=log.reason, phase_error=phase_error(track) if mode != "wait_then_reach" else None,
        handover_s=log.handover_s, human_idle_s=log.human_idle_s, robot_idle_s=log.robot_idle_s,
        min_human_distance_m=log.min_human_distance_m,
        update_ms=float(np.median(updates)) if updates else None,
        locate_ms=float(np.median(locate_ms)) if locate_ms else None, phase_track=tuple(track),
    ), log


def reach_mode(cfg: HandoverConfig) -> str:
    """How the robot's trajectory was made in the headline mode: the conditioned Interaction ProMP alone,
    or with the IK solution of its predicted goal faded into the end (:class:`InteractionController`)."""
    return "interaction_promp+ik_goal" if cfg.goal_correction else "interaction_promp"


def _mean(values: list[float | None]) -> float | None:
    vals = [v for v in values if v is not None and np.isfinite(v)]
    return float(np.mean(vals)) if vals else None


def summarize_mode(results: list[TrialResult]) -> dict[str, Any]:
    """``success_rate``, mean ``human_idle_s`` and mean ``handover_s`` of one mode (failed trials' times
    are those of their exchange, when one happened)."""
    return {"success_rate": float(np.mean([r.success for r in results])) if results else None,
            "human_idle_s": _mean([r.human_idle_s for r in results]),
            "handover_s": _mean([r.handover_s for r in results]),
            "robot_idle_s": _mean([r.robot_idle_s for r in results]),
            "n_trials": len(results)}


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
    "baselines": "the same unseen trials with wait_then_reach (wait until the hand stops, then an IK reach in the "
                 "demonstrations' mean duration) and no_phase_estimation (the Interaction ProMP conditioned at the "
                 "nominal speed's phases)",
}


def run_handover(cfg: HandoverConfig, out: str | Path, progress: Progress | None = None) -> dict[str, Any]:
    """Teach, run all trials and baselines, write ``report.json``, the model, figures and ``index.html``."""
    from threadpoolctl import threadpool_limits

    from kinesym.io import atomic_directory, atomic_write_text, save_json, to_json
    from kinesym.plots import handover as plots
    from kinesym.validate import check_output

    out = Path(out)
    check_output(out, option="--out", kind="dir")
    out.mkdir(parents=True, exist_ok=True)
    tic = time.perf_counter()
    modes = MODES if cfg.baselines else MODES[:1]
    results: list[TrialResult] = []
    models: dict[str, HandoverModel] = {}
    examples, gif = [], None
    with threadpool_limits(1):  # tiny matrices: BLAS threads only contend on a shared machine
        scene = HandoverScene.create(width=cfg.width, height=cfg.height, seed=cfg.seed)
        try:
            for direction in cfg.directions:
                model = models[direction] = teach(scene, cfg, direction, progress)
                trial_motions = motions(cfg, direction, cfg.n_trials, unseen=True)
                for i, motion in enumerate(trial_motions):
                    for mode in modes:
                        record = i == 0 and mode == "interaction_promp" and gif is None
                        res, log = run_trial(scene, cfg, model, motion, mode, record=record)
                        results.append(res)
                        if i == 0 and mode == "interaction_promp":
                            examples.append((direction, log, lambda q: scene.robot.fk(q)[0]))
                            if record and log.images:
                                gif = plots.write_gif(log.images, out / "handover.gif", fps=cfg.frame_hz)
                    if progress:
                        progress(f"trials {direction}", i + 1, cfg.n_trials)
            figures = [plots.plot_phase(results, out / "phase.png", phase_from=PHASE_FROM),
                       plots.plot_trajectories(examples, out / "trajectories.png")]
        finally:
            scene.close()
    with atomic_directory(out / "model") as tmp:
        for direction, model in models.items():
            model.promp.save(tmp / f"{direction}.npz")
        save_json(tmp / "handover.json", "handover-model",
                  {"directions": {d: {"goal_offset": m.goal_offset.tolist(), "n_demos": m.n_demos}
                                  for d, m in models.items()}, "config": cfg.to_dict()})
    report = summarize(cfg, models, results, time.perf_counter() - tic)
    figures.append(plots.plot_fluency(report["by_direction"], out / "fluency.png",
                                      paired={d: report["paired"][d] for d in cfg.directions}))
    atomic_write_text(out / "report.json", to_json(report) + "\n")
    _html(out, report, figures, gif)
    return report


def summarize(cfg: HandoverConfig, models: dict[str, HandoverModel], results: list[TrialResult],
              seconds: float) -> dict[str, Any]:
    """``report.json``: the contract keys (``n_demos``, ``success_rate``, ``trials``, ``baselines``) and breakdowns."""
    ours = [r for r in results if r.mode == "interaction_promp"]
    by_dir = {d: {m: summarize_mode([r for r in results if r.direction == d and r.mode == m])
                  for m in MODES if any(r.mode == m for r in results)} for d in cfg.directions}
    for d in cfg.directions:
        for m in ("interaction_promp", "no_phase_estimation"):
            if m in by_dir[d]:
                errs = [r.phase_error for r in results if r.direction == d and r.mode == m and r.phase_error is not None]
                by_dir[d][m]["median_phase_error"] = float(np.median(errs)) if errs else None
    updates = [r.update_ms for r in ours if r.update_ms is not None]
    locates = [r.locate_ms for r in ours if r.locate_ms is not None]
    errs = [r.phase_error for r in ours if r.phase_error is not None]
    return {
        "mode": "interaction_promp",
        "reach_mode": reach_mode(cfg),
        "n_demos": int(sum(m.n_demos for m in models.values())),
        "n_demos_by_direction": {d: m.n_demos for d, m in models.items()},
        "success_rate": summarize_mode(ours)["success_rate"],
        "success_rate_by_direction": {d: by_dir[d]["interaction_promp"]["success_rate"] for d in cfg.directions},
        "median_phase_error": float(np.median(errs)) if errs else None,
        "human_idle_s": summarize_mode(ours)["human_idle_s"],
        "handover_s": summarize_mode(ours)["handover_s"],
        "min_human_distance_m": float(min(r.min_human_distance_m for r in ours)) if ours else None,
        "median_update_ms": float(np.median(updates)) if updates else None,
        "median_locate_ms": float(np.median(locates)) if locates else None,
        "trials": [r.to_dict() for r in ours],
        "baselines": {m: summarize_mode([r for r in results if r.mode == m]) for m in MODES[1:]
                      if any(r.mode == m for r in results)},
        "paired": {"all": paired(results), **{d: paired([r for r in results if r.direction == d])
                                               for d in cfg.directions}},
        "baseline_trials": {m: [r.to_dict() for r in results if r.mode == m] for m in MODES[1:]},
        "by_direction": by_dir,
        "seconds": seconds,
        "config": cfg.to_dict(),
        "definitions": DEFINITIONS,
    }


def paired(results: list[TrialResult]) -> dict[str, Any]:
    """Mean fluency per mode over the motions *every* mode handed over successfully.

    The unpaired means of a baseline leave out its timeouts and keep its premature exchanges
    that then dropped the object; on the same successful motions the times compare like with like.
    """
    keys = sorted({(r.direction, r.speed_factor) for r in results})
    by = {(r.direction, r.speed_factor, r.mode): r for r in results}
    modes = [m for m in MODES if any(r.mode == m for r in results)]
    both = [k for k in keys if all(by.get((*k, m)) is not None and by[(*k, m)].success for m in modes)]
    return {"n_trials": len(both),
            **{m: {key: _mean([getattr(by[(*k, m)], key) for k in both])
                   for key in ("handover_s", "human_idle_s", "robot_idle_s")} for m in modes}}


def _html(out: Path, report: dict[str, Any], figures: list[Path], gif: Path | None) -> None:
    """``index.html`` through :func:`kinesym.report.write_html_report`."""
    from kinesym.report import write_html_report

    def pct(v: float | None) -> str:
        return "-" if v is None else f"{100 * v:.0f} %"

    base = report["baselines"]
    headline = [(f"success ({report['reach_mode']})", pct(report["success_rate"]), DEFINITIONS["success"]),
                *[(f"success {d}", pct(v), "") for d, v in report["success_rate_by_direction"].items()],
                ("median phase error", report["median_phase_error"], DEFINITIONS["phase_error"]),
                ("mean human idle (s)", report["human_idle_s"], DEFINITIONS["human_idle_s"]),
                ("mean handover (s)", report["handover_s"], DEFINITIONS["handover_s"]),
                ("min robot-human distance (m)", report["min_human_distance_m"], DEFINITIONS["min_human_distance_m"])]
    for name, b in base.items():
        headline.append((f"{name}: success / human idle / handover", f"{pct(b['success_rate'])} / "
                         f"{b['human_idle_s']} / {b['handover_s']}", DEFINITIONS["baselines"]))
    pa = report["paired"]["all"]
    if pa["n_trials"]:
        headline.append(("paired handover s (" + " / ".join(m for m in MODES if m in pa) + ")",
                         " / ".join(f"{pa[m]['handover_s']:.2f}" for m in MODES if m in pa),
                         f"{DEFINITIONS['paired']} ({pa['n_trials']} motions)"))
    write_html_report(out, title="kinesym handover", headline=headline, figures=figures, trials=report["trials"],
                      video=gif, extra={"config": report["config"], "seconds": report["seconds"]})
