"""Planning benchmark: learn a domain's model, plan on it, execute in the simulator.

For each domain (Playroom 20 000 samples, Treasure Game 32 000 by default): collect, learn
(kinesym.symbols), write the planning files, then

* plan with value iteration, Fast Downward and pyperplan (seconds, plan length, model
  success probability);
* execute 50 episodes closed loop (VI policy, and FD with replanning);
* execute the most probable plan open loop (the peer: the authors' implementation's
  protocol, which reached the goal in 20 % of Treasure runs).

Prints ONE JSON line: per domain the figures above and the ratios closed/open-loop
success and FD/VI planning time. Usage::

    .venv/bin/python benchmarks/planning_bench.py [--domains playroom treasure]
        [--samples 20000 32000] [--trials 50] [--seed 0] [--jobs 2]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time

from kinesym.domains import make_domain
from kinesym.errors import KinesymError
from kinesym.planning import OpenLoopController, evaluate, make_controller, plan
from kinesym.planning.problem_io import load_problem
from kinesym.symbols import collect, learn_model
from kinesym.symbols.ppddl import abstraction, write_planning_files

DEFAULT_SAMPLES = {"playroom": 20_000, "treasure": 32_000}


def bench_domain(
    name: str, n_samples: int, trials: int, seed: int, jobs: int, max_options: int
) -> dict:
    """Every figure for one domain (errors are reported, not raised)."""
    out: dict = {"samples": n_samples}
    t0 = time.perf_counter()
    data = collect(make_domain(name), n_samples, seed=seed, jobs=jobs)
    model = learn_model(data, seed=seed, jobs=jobs)
    out["learn_seconds"] = time.perf_counter() - t0
    out["model"] = {k: v for k, v in model.stats.items() if k.startswith("n_")}
    out["goal_samples"] = int(data.done.sum())
    with tempfile.TemporaryDirectory() as tmp:
        try:
            paths = write_planning_files(model, tmp, domain=make_domain(name), seed=seed, data=data)
        except KinesymError as exc:
            out["error"] = f"grounding: {exc}"
            return out
        problem, meta = load_problem(paths["problem.json"])
    out["goal"] = sorted(problem.goal)
    out["init_frequency"] = meta["init"]["frequency"]
    names = {m: p for p, m in meta["symbols"].items()}
    abstract = abstraction(model, names)
    plans = {}
    for planner in ("vi", "fd", "pyperplan"):
        try:
            r = plan(problem, planner)
            plans[planner] = r
            out[planner] = {
                "seconds": r.seconds,
                "length": len(r.plan),
                "success_probability": r.success_probability,
            }
        except KinesymError as exc:
            out[planner] = {"error": str(exc)}
    for planner in ("vi", "fd"):
        if planner not in plans:
            continue
        t0 = time.perf_counter()
        rep = evaluate(
            make_domain(name),
            make_controller(problem, planner),
            abstract,
            trials,
            seed + 1000,
            max_options,
        )
        out[planner]["closed_loop"] = {**rep.to_dict(), "seconds": time.perf_counter() - t0}
    if "fd" in plans:
        by_name = {op.name: op for op in problem.operators}
        ops = [by_name[n] for n in plans["fd"].plan]
        rep = evaluate(
            make_domain(name), OpenLoopController(ops), abstract, trials, seed + 1000, max_options
        )
        out["open_loop_most_probable_plan"] = rep.to_dict()
        closed = out.get("vi", {}).get("closed_loop", {}).get("success_rate")
        if closed is not None:
            out["ratio_closed_vs_open_loop_success"] = closed / max(rep.success_rate, 1.0 / trials)
    if "vi" in plans and "fd" in plans:
        out["ratio_fd_vs_vi_planning_seconds"] = plans["fd"].seconds / max(
            plans["vi"].seconds, 1e-6
        )
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--domains", nargs="+", default=["playroom", "treasure"])
    parser.add_argument("--samples", nargs="+", type=int, default=None)
    parser.add_argument("--trials", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--max-options", type=int, default=100)
    args = parser.parse_args(argv)
    samples = args.samples or [DEFAULT_SAMPLES.get(d, 20_000) for d in args.domains]
    if len(samples) != len(args.domains):
        parser.error("give one --samples value per domain")
    result = {
        "benchmark": "planning",
        "trials": args.trials,
        "peer": "open-loop most probable plan (authors' protocol: 20 % on Treasure)",
        "note": "timings on a shared 2-core machine are noisy",
    }
    for name, n in zip(args.domains, samples, strict=True):
        result[name] = bench_domain(name, n, args.trials, args.seed, args.jobs, args.max_options)
    sys.stdout.write(json.dumps(result, default=float) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
