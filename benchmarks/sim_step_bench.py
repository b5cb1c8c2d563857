"""Collaborative skills at coarser physics: same outcomes, fewer CPU seconds per simulated second?

For each physics setting (time step, solver iterations) the skills are taught in a scene with that
setting (as ``kinesym collab`` would; or one library, ``--skills DIR``, is run at every setting: then
only the physics judgement changes) and run over the same unseen layouts with the protocol of
:func:`kinesym.skills.evaluate.evaluate`. Prints ONE JSON line: per setting the success of each
skill, the CPU seconds per execution and per simulated second, the physics steps and renders, and
``agreement`` — the share of executions whose outcome (success or failure) equals the reference
setting's (the robot spec's, the first of ``--settings``) on the same layout.

Usage::

    python benchmarks/sim_step_bench.py --layouts 12 --settings 240:50,120:20,120:10
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time


def _run(hz: float, iters: int, layouts: int, seed: int, skills: str | None) -> dict:
    import pybullet as p

    from kinesym.sim.collab_scene import CollabScene, Layout
    from kinesym.skills import SkillLibrary
    from kinesym.skills.evaluate import evaluate

    counts = {"steps": 0}
    step = p.stepSimulation

    def counted(*a, **k):
        counts["steps"] += 1
        return step(*a, **k)

    p.stepSimulation = counted
    outcomes: list[tuple[int, str, bool]] = []
    try:
        with CollabScene(Layout.random(0), robot="baxter", dt=1.0 / hz, solver_iterations=iters) as scene:
            c0 = time.process_time()
            lib = SkillLibrary.load(skills) if skills else SkillLibrary().teach(scene, seed=seed)
            teach_cpu = time.process_time() - c0
            counts["steps"] = 0
            renders0 = scene.camera.renders
            c0 = time.process_time()
            summary = evaluate(lib, scene, range(1000, 1000 + layouts),
                               on_outcome=lambda s, name, o: outcomes.append((s, name, bool(o.success))))
            cpu = time.process_time() - c0
            renders = scene.camera.renders - renders0
            reuses = scene.camera.reuses
    finally:
        p.stepSimulation = step
    sim_s = sum(v["sim_s_median"] * v["n"] for v in summary.values())
    n = len(outcomes)
    return {"hz": hz, "solver_iterations": iters, "teach_cpu_s": round(teach_cpu, 2),
            "success": {k: round(v["success_rate"], 3) for k, v in summary.items()},
            "n_executions": n, "cpu_s_per_execution": round(cpu / n, 3),
            "cpu_s_per_sim_s": round(cpu / sim_s, 4) if sim_s else None,
            "steps_per_execution": round(counts["steps"] / n, 1), "renders_per_execution": round(renders / n, 2),
            "frames_reused": reuses, "outcomes": outcomes}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--layouts", type=int, default=12)
    ap.add_argument("--settings", default="240:50,120:20", help="HZ:ITERATIONS,... (the first is the reference)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--skills", default=None, help="run this library at every setting instead of teaching")
    args = ap.parse_args()
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    rows = []
    for item in args.settings.split(","):
        hz, iters = item.split(":")
        rows.append(_run(float(hz), int(iters), args.layouts, args.seed, args.skills))
        print(json.dumps({k: v for k, v in rows[-1].items() if k != "outcomes"}), file=sys.stderr, flush=True)
    ref = {(s, name): ok for s, name, ok in rows[0]["outcomes"]}
    for row in rows:
        same = [ok == ref.get((s, name)) for s, name, ok in row["outcomes"] if (s, name) in ref]
        row["agreement"] = round(sum(same) / len(same), 3) if same else None
        row["compared"] = len(same)
        row["cpu_ratio_vs_reference"] = round(row["cpu_s_per_execution"] / rows[0]["cpu_s_per_execution"], 3)
        row.pop("outcomes")
    print(json.dumps({"bench": "sim_step", "layouts": args.layouts, "skills": "given" if args.skills else "taught",
                      "load_average": os.getloadavg()[0], "settings": rows}))


if __name__ == "__main__":
    main()
