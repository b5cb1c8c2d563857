"""Running the experiment of :mod:`kinesym.pipeline.job` for a task of :mod:`kinesym.pipeline.tasks`:
one trial, all trials, the report."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from kinesym.errors import InvalidParameterError, KinesymError, UnreachableTarget
from kinesym.pipeline.demo_report import DemoReport, summarize
from kinesym.pipeline.job import DemoConfig, Progress
from kinesym.pipeline.motion import MotionModelInfo, fit_motion_model, loo_end_errors
from kinesym.pipeline.reach import OBJECT_NOISE_VAR, execute_reach, plan_reach
from kinesym.pipeline.tasks import MODE_KEYS, Task, TrialResult, make_task
from kinesym.promp import ProMP, save_demonstrations
from kinesym.sim.backdrop import BackdropCamera, still_links
from kinesym.sim.camera import ChestCamera
from kinesym.sim.teacher import Teacher
from kinesym.sim.world import ObjectSpec, Placement, World
from kinesym.types import Demonstration, ObjectObservation, RGBDFrame


class Experiment:
    """World, camera, task and teacher of one ``kinesym demo`` run (the robot is loaded once).

    Parameters
    ----------
    cfg : DemoConfig
    task : Task, optional
        The task kind; default the one of ``cfg.target`` (:func:`~kinesym.pipeline.tasks.make_task`).
    """

    def __init__(self, cfg: DemoConfig, task: Task | None = None) -> None:
        self.cfg = cfg
        self.world = World(cfg.robot)
        camera = ChestCamera.for_robot(cfg.robot, cfg.width, cfg.height, depth_noise=cfg.depth_noise, seed=cfg.seed)
        # the floor, table and the robot's body are drawn once; each look renders the arm and the object
        w = self.world
        self.camera = BackdropCamera(camera, w.client, still_links(w.client, [w.floor, w.table],
                                                                   {w.robot.body: w.robot.arm}))
        self.eye = self.camera.T_world_camera[:3, 3]
        self.task = task or make_task(cfg, self.camera.T_world_camera)
        self.context_scores: dict[str, float] | None = None
        self.teacher = Teacher(self.world, self.camera, lambda frame: self.task.perceive(frame).state9, seed=cfg.seed)
        self.promp: Any = None  #: the motion model reached with (a ProMP or a ProMP mixture)
        self.single_promp: ProMP | None = None
        self.model_info: MotionModelInfo | None = None
        self.strip: list[tuple[float, np.ndarray]] = []
        self.example: tuple[RGBDFrame, ObjectObservation] | None = None
        self.example_context: np.ndarray | None = None

    def close(self) -> None:
        self.world.close()

    # --- teaching ------------------------------------------------------------------------

    def collect(self, progress: Progress | None = None) -> list[Demonstration]:
        """Make ``cfg.n_demos`` demonstrations; jobs the teacher cannot demonstrate are skipped."""
        demos, failures = [], []
        jobs = self.task.demo_jobs()
        for i, job in enumerate(jobs):
            try:
                demos.append(self.task.demonstrate(self.teacher, job, i))
            except KinesymError as exc:  # the teacher could not demonstrate it (unreachable, not perceived)
                failures.append(f"{type(exc).__name__}: {exc}")
            if progress:
                progress("demos", i + 1, len(jobs))
        if len(demos) < 3:
            why = f" (last failure: {failures[-1]})" if failures else ""
            raise UnreachableTarget(f"only {len(demos)} of {len(jobs)} demonstrations succeeded; need >= 3{why}")
        return demos

    def trajectories(self, demos: list[Demonstration]) -> list[np.ndarray]:
        """Each demonstration as ``[context (tiled), joints]``, shape (T_i, c + J)."""
        return [np.hstack([np.broadcast_to(self.task.demo_context(d), (d.t.size, len(self.task.context_names))),
                           d.joints]) for d in demos]

    def choose_context(self, demos: list[Demonstration]) -> dict[str, float] | None:
        """Pick the task's context among its candidates by leave-one-out on ``demos``.

        A candidate with c dims is tried only with at least ``2 (c + 1)`` demonstrations (a
        regression on c features from fewer demos over-fits: measured on the default run, seed
        0, 18 demos, the 15-dim ``polar2`` won the leave-one-out median, 2.0 vs 2.6 mm, yet grasped
        22/24 novel placements, missing two at the region's edge by 19 mm, where the 7-dim
        ``polar_q`` grasped 24/24). Among the rest the criterion is the median kinematic end
        error of the held-out demonstrations (:func:`~kinesym.pipeline.motion.loo_end_errors`).
        Returns the criterion per tried candidate (m), or None when there is nothing to choose.
        """
        task, robot = self.task, self.world.robot
        if len(task.context_candidates) < 2:
            return None
        names = []
        for name in task.context_candidates:
            task.use_context(name)
            if len(demos) >= 2 * (len(task.context_names) + 1):
                names.append(name)
        if len(names) < 2:
            task.use_context(names[0] if names else task.context_candidates[0])
            return None
        targets = np.array([task.demo_target(d) for d in demos])
        scores = {}
        for name in names:
            task.use_context(name)
            errors = loo_end_errors(self.trajectories(demos), [d.t for d in demos], targets,
                                    len(task.context_names), n_basis=self.cfg.n_basis,
                                    prior_strength=self.cfg.prior_strength,
                                    fk=lambda q: robot.fk(q)[0], lower=robot.lower, upper=robot.upper,
                                    noise=OBJECT_NOISE_VAR)
            scores[name] = float(np.median(errors))
        task.use_context(min(scores, key=scores.get))
        return scores

    def fit(self, demos: list[Demonstration]) -> Any:
        """Choose the context (:meth:`choose_context`), then fit the motion model of ``cfg.model``
        on the demonstrations' contexts and joints."""
        self.context_scores = self.choose_context(demos)
        names = (*self.task.context_names, *(f"q{j}" for j in range(1, demos[0].joints.shape[1] + 1)))
        self.promp, self.single_promp, self.model_info = fit_motion_model(self.trajectories(demos), [d.t for d in demos],
                                                       kind=self.cfg.model, n_basis=self.cfg.n_basis,
                                                       dim_names=names, n_context=len(self.task.context_names),
                                                       prior_strength=self.cfg.prior_strength,
                                                       seed=self.cfg.seed)
        return self.promp

    # --- reproduction --------------------------------------------------------------------

    def place(self, spec: ObjectSpec, placement: Placement) -> int:
        """Empty the table, ready the arm, put ``spec`` at ``placement`` and let it settle; body id."""
        self.world.clear()
        self.world.reset_robot()
        body = self.world.add_object(spec, placement)
        self.world.settle(0.2)
        return body

    def _recorder(self, record: bool):
        if not record:
            return None
        marks = iter(np.linspace(0.0, self.promp.duration_mean_, 6))
        nxt = [next(marks)]

        def on_record(t: float) -> None:
            if nxt[0] is not None and t >= nxt[0]:
                self.strip.append((t, self.camera.render(self.world.client).rgb))
                nxt[0] = next(marks, None)

        return on_record

    def trial(self, job: Any, region: str, *, record: bool = False) -> TrialResult:
        """Stage, perceive, condition, execute (the pure ProMP, and the corrected reach with
        ``cfg.ik_correction``) and judge one novel job of the task."""
        cfg, world, task = self.cfg, self.world, self.task
        scene = task.stage(world, job)
        result = task.trial(job, region, scene)
        try:
            frame = self.camera.render(world.client)
            percept = task.perceive(frame)
            context = task.percept_context(percept)
            if record:
                self.example, self.example_context = (frame, percept.observation), context
            target, orientation = task.target(percept)
            plan = plan_reach(world.robot, self.promp, context, target, orientation, correction=cfg.ik_correction)
        except KinesymError as exc:
            exc = task.explain_failure(world, job, exc)
            result.reason = f"{type(exc).__name__}: {exc}"
            return result
        result.limit_violation_rad, result.promp_end_error_m = plan.limit_violation_rad, plan.promp_end_error_m
        result.target = target.tolist()
        result.perception = task.perception_report(world, scene, percept)
        if percept.midpoint is not None:
            result.perceived_midpoint = percept.midpoint.tolist()
        modes = [(MODE_KEYS["promp"], plan.q_promp)] + ([(MODE_KEYS["promp+ik"], plan.q)] if cfg.ik_correction else [])
        for k, (key, q) in enumerate(modes):
            if k:
                scene = task.stage(world, job)
            last = k == len(modes) - 1
            hand = execute_reach(world, q, plan.t, on_record=self._recorder(record and last))
            result.modes[key] = task.judge(world, scene, hand, percept)
            if record and last and scene.body is not None:
                self.strip.append((float("inf"), self.camera.render(world.client).rgb))
        return result

    def object_trial(self, placement: Placement, region: str, *, record: bool = False) -> TrialResult:
        """:meth:`trial` of a placement (object task)."""
        return self.trial(placement, region, record=record)

    def human_trial(self, hand: np.ndarray, region: str, *, record: bool = False) -> TrialResult:
        """:meth:`trial` of a hand position (human task)."""
        return self.trial(hand, region, record=record)

    def ensure_example(self) -> None:
        """If no trial was perceived, perceive the first demonstrated job for ``grasp.png``."""
        if self.example is not None:
            return
        try:
            self.task.stage(self.world, self.task.demo_jobs()[0])
            frame = self.camera.render(self.world.client)
            self.example = (frame, self.task.perceive(frame).observation)
        except KinesymError:
            pass  # nothing perceivable at all: the report's reasons say why

    def trials(self, progress: Progress | None = None) -> list[TrialResult]:
        """Run every novel job; the first one that is perceived and executed gives the
        example camera view and the frame strip."""
        jobs = self.task.trial_jobs()
        rows = []
        for i, (job, region) in enumerate(jobs):
            rows.append(self.trial(job, region, record=not self.strip))
            if progress:
                progress("trials", i + 1, len(jobs))
        return rows


def run_demo(cfg: DemoConfig, out: str | Path, progress: Progress | None = None) -> DemoReport:
    """Teach, fit, reproduce and write ``report.json``, ``demos.npz``, ``promp.npz`` and figures to ``out``."""
    from kinesym.io import save_json
    from kinesym.plots.demo import plot_frame_strip, plot_trials
    from kinesym.plots.perception import plot_observation
    from kinesym.plots.promp import plot_promp

    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # a file of that name, no permission, ...
        raise InvalidParameterError(f"cannot use --out {str(out)!r} as the output directory: {exc}") from None
    start = time.perf_counter()
    exp = Experiment(cfg)
    try:
        demos = exp.collect(progress)
        save_demonstrations(out / "demos.npz", demos, meta={"target": cfg.target, "seed": cfg.seed,
                                                            "workspace": cfg.workspace})
        promp = exp.fit(demos)
        promp.save(out / "promp.npz")
        rows = exp.trials(progress)
        exp.ensure_example()
    finally:
        exp.close()
    report = summarize(cfg, demos, rows, time.perf_counter() - start, model_info=exp.model_info,
                       context_names=exp.task.context_names, context_scores=exp.context_scores)
    conditioned = None
    n_context = len(exp.task.context_names)
    if exp.example_context is not None:
        post = promp.condition_context(exp.example_context, dims=range(n_context), noise=OBJECT_NOISE_VAR)
        conditioned = post.most_probable() if hasattr(post, "most_probable") else post
    plot_promp(exp.single_promp, exp.trajectories(demos), conditioned, path=out / "demos.png",
               dims=list(range(n_context, exp.single_promp.n_dims_)),
               title=f"{len(demos)} demonstrations (joints), the ProMP ±2σ and its conditioning on trial 0")
    if exp.example is not None:
        plot_observation(*exp.example, out / "grasp.png", title="chest camera: mask, contour, grasp points")
    shown = [(d.meta["placement"]["x"], d.meta["placement"]["y"]) if "placement" in d.meta
             else tuple(d.meta["hand_position"][:2]) for d in demos]
    plot_trials(report, out / "trials.png", demo_region=(cfg.x_range, cfg.y_range), demo_positions=shown)
    if exp.strip:
        plot_frame_strip(exp.strip, out / "frames.png")
    report = replace(report, seconds=time.perf_counter() - start)
    doc = report.to_dict()
    save_json(out / "report.json", "demo-report", doc)
    from kinesym.report import frames_to_gif, headline_from, write_html_report

    video = frames_to_gif([rgb for _, rgb in exp.strip], out / "trial.gif", fps=2) if exp.strip else None
    headline = headline_from(doc, [
        ("success_rate", "success_rate"), ("success_rate_pure_promp", "pure_promp"),
        ("median_grasp_error_m", "grasp_error_m"), ("n_trials", "novel placements reproduced"),
        ("n_demos", "demonstrations the ProMP was fitted on"),
        *((f"recognition.median_{k}", "recognition") for k in ("mask_yaw_error_deg", "recognized_yaw_error_deg",
                                                                "recognized_rotation_error_deg"))])
    write_html_report(out, title=f"kinesym demo: {cfg.target} target, reach mode {report.reach_mode}",
                      headline=headline,
                      figures=[out / f for f in ("trials.png", "demos.png", "grasp.png", "frames.png")
                               if (out / f).exists()],
                      trials=doc["trials"], video=video, extra={"config": doc["config"]})
    return report
