"""The ``kinesym handover`` experiment: teach, fit the Interaction ProMP, run trials and baselines.

Per direction (``give``, ``take``): the teacher demonstrates ``n_demos`` handovers to seeded
hand motions (speed factors 0.7–1.4, handover points in
:data:`~kinesym.sim.handover_sim.HANDOVER_BOX`); one ProMP is fitted on the rows ``[glove xyz,
q1..qJ]``. Then ``n_trials`` *unseen* motions (other seeds: new start and handover points,
curvatures, pauses, speeds 0.6–1.6) are each run three times from the same start: with the
Interaction ProMP and phase estimation (the reported mode) and, on the first
``baseline_motions`` of them, with the two baselines ``no_phase_estimation`` and
``wait_then_reach``.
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
from kinesym.pipeline.handover_report import (
    DEFINITIONS,
    MODES,
    HandoverReport,
    HandoverTrial,
    summarize,
)
from kinesym.promp import ProMP
from kinesym.robots import DEFAULT_ROBOT, get_robot_spec
from kinesym.sim.exchange import DIRECTIONS
from kinesym.sim.hand_motion import HandMotion, sample_hand_motion
from kinesym.sim.handover_judge import EpisodeLog
from kinesym.sim.handover_sim import (
    HAND_START,
    HANDOVER_BOX,
    EpisodeConfig,
    HandoverScene,
)
from kinesym.sim.handover_teacher import demonstrate
from kinesym.sim.third_person import VIEW_HZ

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
    #: The baselines run on the first this many trial motions of each direction (all of them if fewer);
    #: the headline mode runs on every motion.
    baseline_motions: int = 12
    #: Fade the IK solution of the goal the posterior predicts into the end of the Interaction ProMP's
    #: trajectory (``reach_mode`` ``"interaction_promp+ik_goal"``); False runs the conditioned ProMP alone
    #: (``"interaction_promp"``). Both baselines' modes are unchanged by it.
    goal_correction: bool = True
    #: The robot: a key of :data:`kinesym.robots.ROBOT_SPECS` (``"baxter"``, ``"panda"``).
    robot: str = DEFAULT_ROBOT

    def __post_init__(self) -> None:
        get_robot_spec(self.robot)  # an unknown robot is bad input
        for name in ("seed", "n_demos", "n_trials", "width", "height", "n_basis", "baseline_motions"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer):
                raise InvalidParameterError(f"{name} must be an integer, got {v!r}")
        if self.seed < 0:
            raise InvalidParameterError(f"seed must be >= 0, got {self.seed}")
        if self.n_demos < 4:
            raise InvalidParameterError(f"n_demos must be >= 4 to fit the Interaction ProMP, got {self.n_demos}")
        if self.n_trials < 1:
            raise InvalidParameterError(f"n_trials must be >= 1, got {self.n_trials}")
        if self.baseline_motions < 1:
            raise InvalidParameterError(f"baseline_motions must be >= 1, got {self.baseline_motions}")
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
    """Demonstrate ``cfg.n_demos`` handovers and fit the ProMP over ``[glove xyz, q1..qJ]``.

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
              record: bool = False) -> tuple[HandoverTrial, EpisodeLog]:
    """Run one motion with one mode; returns the result and the episode log."""
    ctrl = controller_for(mode, model, goal_correction=cfg.goal_correction)
    locate_ms: list[float] = []
    log = scene.run(model.direction, motion, ctrl, glove_perceiver(locate_ms),
                    config=EpisodeConfig(frame_hz=cfg.frame_hz), record=record)
    track = phase_track(ctrl, motion)
    updates = [r.update_ms for r in ctrl.records if r.update_ms is not None]
    return HandoverTrial(
        direction=model.direction, mode=mode, speed_factor=motion.speed_factor, success=log.success,
        reason=log.reason, phase_error=phase_error(track) if mode != "wait_then_reach" else None,
        handover_s=log.handover_s, human_idle_s=log.human_idle_s, robot_idle_s=log.robot_idle_s,
        min_human_distance_m=log.min_human_distance_m,
        update_ms=float(np.median(updates)) if updates else None,
        locate_ms=float(np.median(locate_ms)) if locate_ms else None, phase_track=tuple(track),
    ), log


@dataclass
class DirectionRun:
    """What one direction's teaching and trials give the report (picklable: it may come from a worker)."""

    direction: str
    model: HandoverModel
    results: list[HandoverTrial]
    #: The first trial with the Interaction ProMP: its log and the grasp point (n_frames, 3) of each frame's joints.
    example: tuple[EpisodeLog, np.ndarray] | None = None
    gif: Path | None = None
    view_gif: Path | None = None


def run_direction(cfg: HandoverConfig, direction: str, out: Path, *, record: bool,
                  progress: Progress | None = None, use_cache: bool = True) -> DirectionRun:
    """Teach ``direction`` (or load it from the cache, :mod:`kinesym.pipeline.handover_cache`) and run
    its trials (every mode on each motion) in a world of their own.

    ``record``: the first trial with the Interaction ProMP is filmed into ``handover.gif``
    (chest camera) and ``handover_view.gif`` (third person) in ``out``.
    """
    from threadpoolctl import threadpool_limits

    from kinesym.pipeline.handover_cache import cached_model
    from kinesym.plots import handover as plots

    def teach_here() -> HandoverModel:
        scene = HandoverScene.create(cfg.robot, width=cfg.width, height=cfg.height, seed=cfg.seed)
        try:
            return teach(scene, cfg, direction, progress)
        finally:
            scene.close()

    modes = MODES if cfg.baselines else MODES[:1]
    results: list[HandoverTrial] = []
    with threadpool_limits(1):  # tiny matrices: BLAS threads only contend on a shared machine
        # taught (or loaded) before the trials' world exists: the trials do not depend on whether it was cached
        model = cached_model(cfg, direction, teach_here, use_cache=use_cache)
        scene = HandoverScene.create(cfg.robot, width=cfg.width, height=cfg.height, seed=cfg.seed)
        try:
            run = DirectionRun(direction, model, results)
            for i, motion in enumerate(motions(cfg, direction, cfg.n_trials, unseen=True)):
                for mode in modes if i < cfg.baseline_motions else modes[:1]:
                    first = i == 0 and mode == "interaction_promp"
                    res, log = run_trial(scene, cfg, model, motion, mode, record=first and record)
                    results.append(res)
                    if first:
                        run.example = (log, np.array([scene.robot.fk(f[2])[0] for f in log.frames]).reshape(-1, 3))
                    if first and record and log.images:
                        run.gif = plots.write_gif(log.images, out / "handover.gif", fps=cfg.frame_hz)
                    if first and record and log.views:
                        run.view_gif = plots.write_gif(log.views, out / "handover_view.gif", fps=VIEW_HZ)
                    if first:
                        log.images, log.views = [], []  # filmed; the figures need the frames only
                if progress:
                    progress(f"trials {direction}", i + 1, cfg.n_trials)
        finally:
            scene.close()
    return run


def run_handover(cfg: HandoverConfig, out: str | Path, progress: Progress | None = None, *,
                 jobs: int = 1, use_cache: bool = True) -> HandoverReport:
    """Teach, run all trials and baselines, write ``report.json``, the model, figures and ``index.html``.

    ``jobs`` processes share the directions (each direction runs in a world of its own, so the
    report is the same for any ``jobs``). ``use_cache``: load the taught models from the cache
    (:mod:`kinesym.pipeline.handover_cache`) if there, else teach and keep them; False teaches.
    """
    from kinesym.io import atomic_directory, atomic_write_text, save_json, to_json
    from kinesym.pipeline.handover_jobs import run_directions
    from kinesym.plots import handover as plots
    from kinesym.validate import check_output

    out = Path(out)
    check_output(out, option="--out", kind="dir")
    out.mkdir(parents=True, exist_ok=True)
    tic = time.perf_counter()
    runs = run_directions(cfg, out, progress, jobs=jobs, use_cache=use_cache)
    models = {r.direction: r.model for r in runs}
    results = [res for r in runs for res in r.results]
    gif = next((r.gif for r in runs if r.gif is not None), None)
    view_gif = next((r.view_gif for r in runs if r.view_gif is not None), None)
    examples = []
    for r in runs:
        log, grips = r.example  # type: ignore[misc] - every direction runs >= 1 trial with the ProMP
        lookup = {np.asarray(f[2], float).tobytes(): g for f, g in zip(log.frames, grips, strict=True)}
        examples.append((r.direction, log, lambda q, lookup=lookup: lookup[np.asarray(q, float).tobytes()]))
    figures = [plots.plot_phase(results, out / "phase.png", phase_from=PHASE_FROM),
               plots.plot_trajectories(examples, out / "trajectories.png")]
    with atomic_directory(out / "model") as tmp:
        for direction, model in models.items():
            model.promp.save(tmp / f"{direction}.npz")
        save_json(tmp / "handover.json", "handover-model",
                  {"directions": {d: {"goal_offset": m.goal_offset.tolist(), "n_demos": m.n_demos}
                                  for d, m in models.items()}, "config": cfg.to_dict()})
    report = summarize(cfg, models, results, time.perf_counter() - tic)
    figures.append(plots.plot_fluency(report.by_direction, out / "fluency.png",
                                      paired={d: report.paired[d] for d in cfg.directions}))
    atomic_write_text(out / "report.json", to_json(report.to_dict()) + "\n")
    _html(out, report, figures, view_gif or gif)
    return report


def _html(out: Path, report: HandoverReport, figures: list[Path], gif: Path | None) -> None:
    """``index.html`` through :func:`kinesym.report.write_html_report`."""
    from kinesym.report import write_html_report

    def pct(v: float | None) -> str:
        return "-" if v is None else f"{100 * v:.0f} %"

    headline = [(f"success ({report.reach_mode})", pct(report.success_rate), DEFINITIONS["success"]),
                *[(f"success {d}", pct(v), "") for d, v in report.success_rate_by_direction.items()],
                ("median phase error", report.median_phase_error, DEFINITIONS["phase_error"]),
                ("mean human idle (s)", report.human_idle_s, DEFINITIONS["human_idle_s"]),
                ("mean handover (s)", report.handover_s, DEFINITIONS["handover_s"]),
                ("min robot-human distance (m)", report.min_human_distance_m, DEFINITIONS["min_human_distance_m"])]
    for name, b in report.baselines.items():
        headline.append((f"{name}: success / human idle / handover", f"{pct(b.success_rate)} / "
                         f"{b.human_idle_s} / {b.handover_s}", DEFINITIONS["baselines"]))
    pa = report.paired["all"]
    if pa.n_trials:
        shown = [m for m in MODES if m in pa.means]
        headline.append(("paired handover s (" + " / ".join(shown) + ")",
                         " / ".join(f"{pa.means[m]['handover_s']:.2f}" for m in shown),
                         f"{DEFINITIONS['paired']} ({pa.n_trials} motions)"))
    write_html_report(out, title="kinesym handover", headline=headline, figures=figures,
                      trials=[t.to_dict() for t in report.trials], video=gif,
                      extra={"config": report.config, "seconds": report.seconds})
