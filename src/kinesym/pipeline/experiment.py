"""Running the experiment of :mod:`kinesym.pipeline.job`: one trial, all trials, the report."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from kinesym.errors import InvalidParameterError, KinesymError, ObjectNotFound, UnreachableTarget
from kinesym.pipeline.job import (
    DemoConfig,
    Progress,
    demo_placements,
    hand_positions,
    trial_placements,
)
from kinesym.pipeline.perceive import perceive_hand, perceive_object, to_world
from kinesym.pipeline.reach import OBJECT_NOISE_VAR, execute_reach, plan_reach
from kinesym.promp import ProMP, save_demonstrations
from kinesym.sim.camera import ChestCamera
from kinesym.sim.grasp_exec import grasp_lift_hold, grasp_pose_from_points
from kinesym.sim.robot import top_down_quaternion
from kinesym.sim.teacher import Teacher, check_reachable
from kinesym.sim.world import READY_YAW, ObjectSpec, Placement, World
from kinesym.types import Demonstration, ObjectObservation, RGBDFrame

#: What the report's numbers mean (written into report.json).
DEFINITIONS = {
    "success": "physics judge: object lifted >= 5 cm and held 1 s, both fingers touching it and within their "
               "joint limits (human target: grasp point within hand_tolerance_m of the perceived hand)",
    "grasp_error_m": "distance from the hand's grasp point (between the fingertips) at the end of the reach to the "
                     "grasp target derived from the perception (perceived grasp points + centroid, "
                     "kinesym.sim.grasp_pose_from_points; for the human target: the perceived hand centroid)",
    "midpoint_error_m": "distance to the raw midpoint of the two perceived grasp points; these are points of the "
                        "visible surface, ~2 cm in front of / above the object's centre, so this is not a miss",
    "pure_promp": "the conditioned ProMP's mean joint trajectory alone (clipped to the joint limits)",
    "corrected": "the same with the IK correction of the perceived grasp pose faded in over the second half",
    "region": "inside the demonstrated region or in the band up to margin_m outside it",
}


def _median(values: list[float]) -> float | None:
    finite = [v for v in values if v is not None and np.isfinite(v)]
    return float(np.median(finite)) if finite else None


class Experiment:
    """World, camera and teacher of one ``kinesym demo`` run (Baxter is loaded once).

    Parameters
    ----------
    cfg : DemoConfig
    """

    def __init__(self, cfg: DemoConfig) -> None:
        self.cfg = cfg
        self.world = World()
        self.camera = ChestCamera(cfg.width, cfg.height, depth_noise=cfg.depth_noise, seed=cfg.seed)
        self.eye = self.camera.T_world_camera[:3, 3]
        perceive = self._perceive_hand if cfg.target == "human" else self._perceive_object
        self.teacher = Teacher(self.world, self.camera, perceive, seed=cfg.seed)
        self.promp: ProMP | None = None
        self.strip: list[tuple[float, np.ndarray]] = []
        self.example: tuple[RGBDFrame, ObjectObservation] | None = None
        self.example_context: tuple[np.ndarray, list[int]] | None = None

    def close(self) -> None:
        self.world.close()

    def _perceive_object(self, frame: RGBDFrame) -> np.ndarray:
        return perceive_object(frame, self.cfg.spec.color)[0]

    def _perceive_hand(self, frame: RGBDFrame) -> np.ndarray:
        return perceive_hand(frame, self.cfg.hand_color)[0]

    # --- teaching ------------------------------------------------------------------------

    def collect(self, progress: Progress | None = None) -> list[Demonstration]:
        """Make ``cfg.n_demos`` demonstrations; placements the teacher cannot demonstrate are skipped."""
        cfg, demos, failures = self.cfg, [], []
        jobs: list[Any] = demo_placements(cfg) if cfg.target == "object" else [p for p, _ in hand_positions(cfg, cfg.n_demos, novel=False)]
        for i, job in enumerate(jobs):
            try:
                if cfg.target == "object":
                    demos.append(self.teacher.demonstrate_grasp(cfg.spec, job, index=i))
                else:
                    demos.append(self.teacher.demonstrate_handover(job, color=cfg.hand_color, index=i))
            except KinesymError as exc:  # the teacher could not demonstrate it (unreachable, not perceived)
                failures.append(f"{type(exc).__name__}: {exc}")
            if progress:
                progress("demos", i + 1, len(jobs))
        if len(demos) < 3:
            why = f" (last failure: {failures[-1]})" if failures else ""
            raise UnreachableTarget(f"only {len(demos)} of {len(jobs)} demonstrations succeeded; need >= 3{why}")
        return demos

    def fit(self, demos: list[Demonstration]) -> ProMP:
        self.promp = ProMP(self.cfg.n_basis).fit(demos)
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

    def object_trial(self, placement: Placement, region: str, *, record: bool = False) -> dict[str, Any]:
        """Perceive, condition, execute (pure and corrected), grasp and judge one placement."""
        cfg, world = self.cfg, self.world
        spec = cfg.spec
        body = self.place(spec, placement)
        row: dict[str, Any] = {
            "position": world.object_pose(body)[0].tolist(), "orientation": placement.orientation,
            "yaw": placement.yaw, "region": region, "success": False, "grasp_error_m": None, "reason": "",
        }
        try:
            frame = self.camera.render(world.client)
            state9, obs = perceive_object(frame, spec.color)
            if record:
                self.example, self.example_context = (frame, obs), (state9, list(range(9)))
            points = to_world(frame.T_world_camera, obs.grasp_points)
            target, yaw = grasp_pose_from_points(points, centroid=to_world(frame.T_world_camera, obs.centroid), eye=self.eye)
            plan = plan_reach(world.robot, self.promp, state9, target, top_down_quaternion(yaw),
                              correction=cfg.correction)
        except KinesymError as exc:
            if isinstance(exc, ObjectNotFound):  # out of view: say so if it is out of reach, too
                try:
                    check_reachable(world.robot, spec, placement)
                except UnreachableTarget as far:
                    exc = far
            row["reason"] = f"{type(exc).__name__}: {exc}"
            return row
        midpoint = points.mean(axis=0)
        row.update(limit_violation_rad=plan.limit_violation_rad, promp_end_error_m=plan.promp_end_error_m,
                   target=target.tolist(), perceived_midpoint=midpoint.tolist())
        modes = [("pure_promp", plan.q_promp)] + ([("corrected", plan.q)] if cfg.correction else [])
        for k, (mode, q) in enumerate(modes):
            if k:
                body = self.place(spec, placement)
            last = k == len(modes) - 1
            hand = execute_reach(world, q, plan.t, on_record=self._recorder(record and last))
            result = grasp_lift_hold(world, body)
            if record and last:
                self.strip.append((float("inf"), self.camera.render(world.client).rgb))
            row[mode] = {"success": result.success, "reason": result.reason,
                         "grasp_error_m": float(np.linalg.norm(hand - target)),
                         "midpoint_error_m": float(np.linalg.norm(hand - midpoint)), "lift_m": result.lift_m}
        final = row[modes[-1][0]]
        row.update(success=final["success"], grasp_error_m=final["grasp_error_m"], reason=final["reason"],
                   midpoint_error_m=final["midpoint_error_m"])
        return row

    def human_trial(self, hand: np.ndarray, region: str, *, record: bool = False) -> dict[str, Any]:
        """Perceive the hand marker, condition on its position, reach; success within tolerance."""
        cfg, world = self.cfg, self.world
        world.clear()
        world.reset_robot()
        world.add_marker(hand, color=cfg.hand_color)
        row: dict[str, Any] = {"position": np.asarray(hand, float).tolist(), "orientation": "hand", "yaw": 0.0,
                               "region": region, "success": False, "grasp_error_m": None, "reason": ""}
        try:
            frame = self.camera.render(world.client)
            state9, obs = perceive_hand(frame, cfg.hand_color)
            if record:
                self.example, self.example_context = (frame, obs), (state9, list(range(3)))
            target = to_world(frame.T_world_camera, obs.centroid)
            plan = plan_reach(world.robot, self.promp, state9, target, top_down_quaternion(READY_YAW), dims=range(3),
                              correction=cfg.correction)
        except KinesymError as exc:
            row["reason"] = f"{type(exc).__name__}: {exc}"
            return row
        row.update(limit_violation_rad=plan.limit_violation_rad, promp_end_error_m=plan.promp_end_error_m,
                   target=target.tolist())
        modes = [("pure_promp", plan.q_promp)] + ([("corrected", plan.q)] if cfg.correction else [])
        for k, (mode, q) in enumerate(modes):
            if k:
                world.reset_robot()
            end = execute_reach(world, q, plan.t, on_record=self._recorder(record and k == len(modes) - 1))
            err = float(np.linalg.norm(end - target))
            ok = err <= cfg.hand_tolerance_m
            row[mode] = {"success": ok, "reason": "" if ok else f"hand {100 * err:.1f} cm from target",
                         "grasp_error_m": err, "true_hand_error_m": float(np.linalg.norm(end - hand))}
        final = row[modes[-1][0]]
        row.update(success=final["success"], grasp_error_m=final["grasp_error_m"], reason=final["reason"])
        return row

    def ensure_example(self) -> None:
        """If no trial was perceived, perceive the first demonstrated placement for ``grasp.png``."""
        if self.example is not None:
            return
        cfg, world = self.cfg, self.world
        try:
            if cfg.target == "object":
                self.place(cfg.spec, demo_placements(cfg)[0])
                frame = self.camera.render(world.client)
                self.example = (frame, perceive_object(frame, cfg.spec.color)[1])
            else:
                world.clear()
                world.reset_robot()
                world.add_marker(hand_positions(cfg, cfg.n_demos, novel=False)[0][0], color=cfg.hand_color)
                frame = self.camera.render(world.client)
                self.example = (frame, perceive_hand(frame, cfg.hand_color)[1])
        except KinesymError:
            pass  # nothing perceivable at all: the report's reasons say why

    def trials(self, progress: Progress | None = None) -> list[dict[str, Any]]:
        """Run every novel placement; the first one that is perceived and executed gives the
        example camera view and the frame strip."""
        cfg = self.cfg
        jobs: list[tuple[Any, str]] = (trial_placements(cfg) if cfg.target == "object"
                                       else hand_positions(cfg, cfg.n_trials, novel=True))
        rows = []
        for i, (job, region) in enumerate(jobs):
            run = self.object_trial if cfg.target == "object" else self.human_trial
            row = run(job, region, record=not self.strip)
            row["failure_reason"] = row["reason"] or None
            rows.append(row)
            if progress:
                progress("trials", i + 1, len(jobs))
        return rows


def summarize(cfg: DemoConfig, demos: list[Demonstration], rows: list[dict[str, Any]], seconds: float) -> dict[str, Any]:
    """The report: the issue's keys plus pure-ProMP numbers and breakdowns."""
    def rate(sel: list[dict[str, Any]], key: str | None = None) -> float | None:
        if not sel:
            return None
        return float(np.mean([(r[key]["success"] if key and key in r else r["success"]) for r in sel]))

    pure = [r["pure_promp"]["grasp_error_m"] for r in rows if "pure_promp" in r]
    report: dict[str, Any] = {
        "target": cfg.target,
        "n_demos": len(demos),
        "n_demos_requested": cfg.n_demos,
        "n_trials": len(rows),
        "success_rate": rate(rows),
        "success_rate_pure_promp": rate([r for r in rows if "pure_promp" in r], "pure_promp") if rows else None,
        "correction": cfg.correction,
        "median_grasp_error_m": _median([r["grasp_error_m"] for r in rows]),
        "median_grasp_error_m_pure_promp": _median(pure),
        "seconds": seconds,
        "by_region": {g: rate([r for r in rows if r["region"] == g]) for g in sorted({r["region"] for r in rows})},
        "by_orientation": {g: rate([r for r in rows if r["orientation"] == g])
                           for g in sorted({r["orientation"] for r in rows})},
        "teacher": {"grasp_success_rate": rate([{"success": d.meta["grasp"]["success"]} for d in demos
                                                if "grasp" in d.meta]),
                    "median_reach_error_m": _median([d.meta.get("reach_error_m") for d in demos])},
        "config": cfg.to_dict(),
        "definitions": DEFINITIONS,
        "trials": rows,
    }
    if rows and "midpoint_error_m" in rows[0]:
        report["median_midpoint_error_m"] = _median([r.get("midpoint_error_m") for r in rows])
    return report


def run_demo(cfg: DemoConfig, out: str | Path, progress: Progress | None = None) -> dict[str, Any]:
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
        save_demonstrations(out / "demos.npz", demos, meta={"target": cfg.target, "seed": cfg.seed})
        promp = exp.fit(demos)
        promp.save(out / "promp.npz")
        rows = exp.trials(progress)
        exp.ensure_example()
    finally:
        exp.close()
    report = summarize(cfg, demos, rows, time.perf_counter() - start)
    conditioned = None
    if exp.example_context is not None:
        state9, dims = exp.example_context
        conditioned = promp.condition_context(state9[dims], dims=dims, noise=OBJECT_NOISE_VAR)
    plot_promp(promp, demos, conditioned, path=out / "demos.png", dims=list(range(9, 16)),
               title=f"{len(demos)} demonstrations (joints), the ProMP ±2σ and its conditioning on trial 0")
    if exp.example is not None:
        plot_observation(*exp.example, out / "grasp.png", title="chest camera: mask, contour, grasp points")
    shown = [(d.meta["placement"]["x"], d.meta["placement"]["y"]) if "placement" in d.meta
             else tuple(d.meta["hand_position"][:2]) for d in demos]
    plot_trials(report, out / "trials.png", demo_region=(cfg.x_range, cfg.y_range), demo_positions=shown)
    if exp.strip:
        plot_frame_strip(exp.strip, out / "frames.png")
    report["seconds"] = time.perf_counter() - start
    save_json(out / "report.json", "demo-report", report)
    from kinesym.report import headline_from, write_html_report

    mode = report.get("reach_mode") or ("corrected" if report["correction"] else "pure_promp")
    write_html_report(out, title=f"kinesym demo: {cfg.target} target, reach mode {mode}", headline=headline_from(report, [
        ("success_rate", "success_rate" if "success_rate" in DEFINITIONS else "success"),
        ("success_rate_pure_promp", "pure_promp"), ("median_grasp_error_m", "grasp_error_m"),
        ("n_trials", "novel placements reproduced"), ("n_demos", "demonstrations the ProMP was fitted on")]),
        figures=[out / f for f in ("trials.png", "demos.png", "grasp.png", "frames.png") if (out / f).exists()],
        trials=report["trials"], extra={"config": report["config"]})
    return report
