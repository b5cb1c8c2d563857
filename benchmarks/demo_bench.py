"""Benchmark of ``kinesym demo``: the pure ProMP reach against its peers, on the same placements.

Three runs, each taught and reproduced as ``kinesym demo`` does it (640×480, seed ``--seed``):
the default (cylinder, ``paper`` workspace, 18 demos, 24 trials), ``--object box``, and
``--workspace table`` (36 demos, 30 trials). On each run's trials, in the same run:

* ``promp`` — kinesym's reach with the motion model ``--model auto`` chose, the conditioned
  mean alone (reach mode ``"promp"``, no IK anywhere);
* ``single_promp`` — when ``auto`` chose a mixture, the single ProMP on the same trials
  (otherwise it *is* ``promp``);
* ``nearest_demo`` — replaying the recorded joints of the demonstration whose grasp target is
  nearest to the perceived one: what a system without a learned correlation does.

For the table run it also reports leave-one-out over its demonstrations: joint RMSE and ±2σ
coverage of the single ProMP and of ``kinesym.promp.mixture.ProMPMixture`` with 2 and 3
components, conditioned on the chosen context and on the paper's raw 9-D state.

Prints ONE JSON line. Usage: ``python benchmarks/demo_bench.py [--seed S] [--runs default,box,table]``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Callable
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # condition calls are small; threads only contend

import numpy as np  # noqa: E402

from kinesym.cli.demo import OBJECTS  # noqa: E402
from kinesym.errors import KinesymError  # noqa: E402
from kinesym.pipeline import DemoConfig, Experiment, ObjectGraspTask, execute_reach  # noqa: E402
from kinesym.pipeline.reach import OBJECT_NOISE_VAR  # noqa: E402
from kinesym.sim.world import ObjectSpec  # noqa: E402

RUNS = {
    "default": {"spec": ObjectSpec(*OBJECTS["cylinder"])},
    "box": {"spec": ObjectSpec(*OBJECTS["box"])},
    "table": {"spec": ObjectSpec(*OBJECTS["cylinder"]), "workspace": "table", "n_trials": 30},
}


def _stats(successes: list[bool], errors: list[float | None]) -> dict[str, Any]:
    finite = [e for e in errors if e is not None and np.isfinite(e)]
    return {"success_rate": float(np.mean(successes)) if successes else None,
            "median_grasp_error_m": float(np.median(finite)) if finite else None, "n": len(successes)}


def nearest_demo_trial(exp: Experiment, demos: list, job: Any) -> tuple[bool, float | None]:
    """Replay the demonstration with the nearest grasp target; (success, grasp error m)."""
    task = exp.task
    scene = task.stage(exp.world, job)
    try:
        percept = task.perceive(exp.camera.render(exp.world.client))
    except KinesymError:
        return False, None
    demo = min(demos, key=lambda d: float(np.linalg.norm(task.demo_target(d) - percept.target)))
    hand = execute_reach(exp.world, demo.joints, demo.t)
    result = task.judge(exp.world, scene, hand, percept)
    return result.success, result.grasp_error_m


def loo(task: ObjectGraspTask, demos: list, fit: Callable[[list, list], Any]) -> dict[str, float]:
    """Leave-one-out joint RMSE (rad) and ±2σ coverage of ``fit(trajectories, demos)``, conditioned on
    ``task``'s context of each held-out demonstration."""
    n_c = len(task.context_names)
    trajs = [np.hstack([np.broadcast_to(task.demo_context(d), (d.t.size, n_c)), d.joints]) for d in demos]
    sq, inside, count = 0.0, 0, 0
    t0 = time.perf_counter()
    for i in range(len(demos)):
        rest = [k for k in range(len(demos)) if k != i]
        model = fit([trajs[k] for k in rest], [demos[k] for k in rest])
        post = model.condition_context(trajs[i][0, :n_c], dims=range(n_c), noise=OBJECT_NOISE_VAR)
        z = np.linspace(0.0, 1.0, trajs[i].shape[0])
        mean, std = post.mean_trajectory(z)[:, n_c:], post.std_trajectory(z)[:, n_c:]
        actual = trajs[i][:, n_c:]
        sq += float(np.sum((mean - actual) ** 2))
        inside += int(np.sum(np.abs(mean - actual) <= 2 * std))
        count += actual.size
    return {"joint_rmse_rad": float(np.sqrt(sq / count)), "coverage_2sigma": inside / count,
            "seconds": time.perf_counter() - t0}


def loo_table(exp: Experiment, demos: list) -> dict[str, Any]:
    """Single ProMP vs mixture (2 and 3 components) by leave-one-out, for the chosen context and the
    paper's raw 9-D state (where one linear-Gaussian ProMP is weakest)."""
    from kinesym.promp import ProMP
    from kinesym.promp.mixture import ProMPMixture

    cfg, out = exp.cfg, {}
    for name in (exp.task.context_name, "state9"):
        task = ObjectGraspTask(cfg, exp.camera.T_world_camera, context=name, shoulder_xy=exp.task.shoulder_xy)
        row = {"single_promp": loo(task, demos, lambda tr, ds: ProMP(cfg.n_basis, prior_strength=cfg.prior_strength)
                                   .fit(tr, times=[d.t for d in ds]))}
        n_c = len(task.context_names)
        for k in (2, 3):
            row[f"mixture_{k}"] = loo(task, demos, lambda tr, ds, k=k, n_c=n_c: ProMPMixture(
                n_components=k, n_basis=cfg.n_basis, prior_strength=cfg.prior_strength, seed=cfg.seed,
                context_dims=list(range(n_c))).fit(tr, times=[d.t for d in ds]))
            row[f"rmse_mixture_{k}_over_single"] = (row[f"mixture_{k}"]["joint_rmse_rad"]
                                                    / row["single_promp"]["joint_rmse_rad"])
        out[name] = row
    return out


def run(name: str, seed: int) -> dict[str, Any]:
    cfg = DemoConfig(seed=seed, **RUNS[name])
    exp = Experiment(cfg)
    out: dict[str, Any] = {"workspace": cfg.workspace, "object": cfg.spec.shape}
    try:
        t0 = time.perf_counter()
        demos = exp.collect()
        exp.fit(demos)
        out.update(n_demos=len(demos), context=exp.task.context_name, model=exp.model_info.to_dict(),
                   context_loo_median_end_error_m=exp.context_scores, seconds_teach_fit=time.perf_counter() - t0)
        jobs = exp.task.trial_jobs()
        t0 = time.perf_counter()
        rows = [exp.trial(job, region) for job, region in jobs]
        out["seconds_trials"] = time.perf_counter() - t0
        out["promp"] = _stats([r.success for r in rows], [r.grasp_error_m for r in rows])
        out["promp"]["by_orientation"] = {o: float(np.mean([r.success for r in rows if r.orientation == o]))
                                          for o in sorted({r.orientation for r in rows})}
        xy = np.array([r.position[:2] for r in rows])
        out["trial_span_m"] = {"x": float(np.ptp(xy[:, 0])), "y": float(np.ptp(xy[:, 1]))}
        if exp.model_info.kind == "mixture":
            mixture, exp.promp = exp.promp, exp.single_promp
            single = [exp.trial(job, region) for job, region in jobs]
            exp.promp = mixture
            out["single_promp"] = _stats([r.success for r in single], [r.grasp_error_m for r in single])
        else:
            out["single_promp"] = out["promp"]
        peer = [nearest_demo_trial(exp, demos, job) for job, _ in jobs]
        out["nearest_demo"] = _stats([s for s, _ in peer], [e for _, e in peer])
        if name == "table":
            out["loo"] = loo_table(exp, demos)
    finally:
        exp.close()
    p, n = out["promp"], out["nearest_demo"]
    out["ratios"] = {
        "promp_success_over_nearest": p["success_rate"] / n["success_rate"] if n["success_rate"] else None,
        "promp_error_over_nearest": (p["median_grasp_error_m"] / n["median_grasp_error_m"]
                                     if p["median_grasp_error_m"] and n["median_grasp_error_m"] else None),
        "promp_success_over_single": (p["success_rate"] / out["single_promp"]["success_rate"]
                                      if out["single_promp"]["success_rate"] else None),
    }
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--runs", default="default,box,table", help="comma-separated subset of default,box,table")
    args = parser.parse_args()
    t0 = time.perf_counter()
    results = {name: run(name, args.seed) for name in args.runs.split(",")}
    print(json.dumps({"benchmark": "demo", "seed": args.seed, "reach_mode": "promp", "runs": results,
                      "seconds": time.perf_counter() - t0}))


if __name__ == "__main__":
    main()
