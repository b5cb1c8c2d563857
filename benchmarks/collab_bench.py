"""Collaborative tabletop: collection speed-up (joblib / Ray) and success against sample count.

Prints ONE JSON line:

* ``collect``: seconds and options/s for ``--speed-samples`` samples with 1 worker and with
  2 workers (loky and, if installed, a real local Ray), the speed-ups against the 1-worker
  peer measured in the same run, options/s per core, and whether the data sets are identical;
* ``saturation``: for each prefix size of one data set (``--sizes``), the model's size, its
  predicted success and the executed closed-loop success over ``--episodes`` unseen layouts,
  and ``saturates_at``: the smallest size within 5 points of the best success.

Usage::

    python benchmarks/collab_bench.py --skills DIR --data FILE --sizes 300,600,900,1200 --episodes 10
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np


def _collect_speed(skills: str, n: int, seed: int, task: str) -> dict:
    from kinesym.pipeline.domains import make_domain
    from kinesym.symbols import collect

    domain = make_domain("tabletop", task=task, skills_dir=skills)
    out: dict = {"samples": n}
    runs = [("jobs1", 1, "loky"), ("loky2", 2, "loky")]
    try:
        import ray

        ray.init(num_cpus=2, include_dashboard=False, ignore_reinit_error=True, log_to_driver=False)
        runs.append(("ray2", 2, "ray"))
    except ImportError:
        ray = None
    data = {}
    for name, jobs, backend in runs:
        t = time.perf_counter()
        data[name] = collect(domain, n, seed=seed, jobs=jobs, backend=backend)
        dt = time.perf_counter() - t
        out[f"{name}_s"] = round(dt, 2)
        out[f"{name}_options_per_s"] = round(n / dt, 3)
    for name in data:
        if name != "jobs1":
            out[f"{name}_speedup"] = round(out["jobs1_s"] / out[f"{name}_s"], 3)
            out[f"{name}_options_per_s_per_core"] = round(out[f"{name}_options_per_s"] / 2, 3)
            out[f"{name}_identical"] = bool(all(np.array_equal(getattr(data[name], k), getattr(data["jobs1"], k))
                                                for k in ("s", "option", "s_next", "available")))
    if ray is not None:
        ray.shutdown()
    return out


def _saturation(skills: str, data_file: str, sizes: list[int], episodes: int, seed: int, task: str,
                out_dir: Path) -> dict:
    from kinesym.pipeline.collab import CollabConfig, execute_episodes
    from kinesym.pipeline.domains import make_domain
    from kinesym.planning.problem_io import load_problem
    from kinesym.symbols import OptionDataset, learn_model
    from kinesym.symbols.ppddl import symbol_pddl_names, write_planning_files

    full = OptionDataset.load(data_file)
    domain = make_domain("tabletop", task=task, skills_dir=skills)
    rows = []
    for n in sizes:
        data = full.subset(n)
        t = time.perf_counter()
        model = learn_model(data, seed=seed)
        learn_s = time.perf_counter() - t
        d = out_dir / f"n{n}"
        row = {"n_samples": len(data), "learn_s": round(learn_s, 2), **{k: model.stats[k] for k in
               ("n_partitions", "n_factors", "n_symbols", "n_operators")}}
        try:
            write_planning_files(model, d, domain=domain, seed=seed, data=data, ground=domain.goal.ground,
                                 n_starts=3)
        except Exception as exc:  # noqa: BLE001 - a size too small to ground the goal scores 0
            rows.append({**row, "success_rate": 0.0, "predicted_success": 0.0, "error": str(exc)[:200]})
            continue
        problem, _ = load_problem(d / "problem.json")
        cfg = CollabConfig(out=d, seed=seed, task=task, episodes=episodes)
        eps = execute_episodes(domain, model, problem, symbol_pddl_names(model), cfg)
        reasons: dict[str, int] = {}
        for e in eps:
            reasons[e.reason] = reasons.get(e.reason, 0) + 1
        rows.append({**row, "success_rate": float(np.mean([e.success for e in eps])),
                     "predicted_success": float(np.mean([e.predicted_success for e in eps])), "reasons": reasons,
                     "mean_options": float(np.mean([len(e.options_executed) for e in eps]))})
    domain.close()
    best = max(r["success_rate"] for r in rows)
    saturates = next(r["n_samples"] for r in rows if r["success_rate"] >= best - 0.05)
    return {"task": task, "episodes": episodes, "rows": rows, "best_success": best, "saturates_at": saturates}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skills", required=True)
    ap.add_argument("--data", default=None, help="data set for the saturation sweep")
    ap.add_argument("--sizes", default="300,600,900,1200")
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--speed-samples", type=int, default=120)
    ap.add_argument("--task", default="sort")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="/tmp/collab_bench")
    ap.add_argument("--skip-speed", action="store_true")
    args = ap.parse_args()
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    result: dict = {"bench": "collab", "cpu_count": os.cpu_count()}
    if not args.skip_speed:
        result["collect"] = _collect_speed(args.skills, args.speed_samples, args.seed, args.task)
    if args.data:
        sizes = [int(x) for x in args.sizes.split(",")]
        result["saturation"] = _saturation(args.skills, args.data, sizes, args.episodes, args.seed, args.task,
                                           Path(args.out))
    print(json.dumps(result))


if __name__ == "__main__":
    main()
