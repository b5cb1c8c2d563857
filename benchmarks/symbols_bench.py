"""Symbol-learning benchmark: collection + learning time, peak memory and model size.

Treasure Game with 32 000 samples (budget 120 s on 2 cores, goal 60 s, peak memory
<= 2 GB) and the Playroom with 20 000. The model's size is reported next to the
reference figures this project cannot re-measure here (the authors' code,
sd-james/skills-to-symbols, is not installed; the figures come from the issue and
../shared/DOMAINS.md): the paper's 56 partitions from 32 000 samples, and the authors'
implementation's 40 partitions / 7 factors / 30 symbols / ~340-370 operators from
40 000 Treasure samples in ~11 minutes (660 s) on this machine.

Prints ONE JSON line. Usage::

    .venv/bin/python benchmarks/symbols_bench.py [--jobs 2] [--seed 0]
        [--treasure 32000] [--playroom 20000]
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import time

from kinesym.domains import make_domain
from kinesym.symbols import collect, learn_model

#: Reference figures (not measured in this run; see the module docstring).
PAPER_PARTITIONS_32K = 56
AUTHORS = {"samples": 40_000, "partitions": 40, "factors": 7, "symbols": 30, "operators": 355, "seconds": 660.0}
BUDGET_SECONDS = 120.0
BUDGET_MB = 2048.0


def _peak_mb() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return max(own, children) / 1024.0  # ru_maxrss is in KiB on Linux


def bench(domain: str, n_samples: int, seed: int, jobs: int) -> dict:
    t0 = time.perf_counter()
    data = collect(make_domain(domain), n_samples, seed=seed, jobs=jobs)
    t_collect = time.perf_counter() - t0
    model = learn_model(data, seed=seed, jobs=jobs)
    total = time.perf_counter() - t0
    stats = model.stats
    return {
        "samples": n_samples, "collect_seconds": round(t_collect, 2),
        "learn_seconds": round(total - t_collect, 2), "total_seconds": round(total, 2),
        "stage_seconds": {k: round(v, 2) for k, v in stats["seconds"].items()},
        "partitions": stats["n_partitions"], "probabilistic_options": stats["n_groups"],
        "factors": stats["n_factors"], "symbols": stats["n_symbols"], "operators": stats["n_operators"],
        "goal_samples": int(data.done.sum()), "skipped": stats["n_skipped"],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--treasure", type=int, default=32_000)
    parser.add_argument("--playroom", type=int, default=20_000)
    args = parser.parse_args(argv)
    treasure = bench("treasure", args.treasure, args.seed, args.jobs)
    playroom = bench("playroom", args.playroom, args.seed, args.jobs)
    peak = _peak_mb()
    per_sample_ours = treasure["total_seconds"] / treasure["samples"]
    per_sample_authors = AUTHORS["seconds"] / AUTHORS["samples"]
    payload = {
        "benchmark": "symbols", "jobs": args.jobs, "seed": args.seed, "peak_memory_mb": round(peak, 1),
        "treasure": treasure, "playroom": playroom,
        "reference": {"paper_partitions_32k": PAPER_PARTITIONS_32K, "authors_40k": AUTHORS,
                      "measured_in_this_run": False},
        "ratios": {
            "treasure_partitions_vs_paper": round(treasure["partitions"] / PAPER_PARTITIONS_32K, 3),
            "treasure_partitions_vs_authors": round(treasure["partitions"] / AUTHORS["partitions"], 3),
            "treasure_symbols_vs_authors": round(treasure["symbols"] / AUTHORS["symbols"], 3),
            "treasure_factors_vs_authors": round(treasure["factors"] / AUTHORS["factors"], 3),
            "treasure_operators_vs_authors": round(treasure["operators"] / AUTHORS["operators"], 3),
            "treasure_speedup_per_sample_vs_authors": round(per_sample_authors / per_sample_ours, 1),
        },
        "budget": {"treasure_seconds": BUDGET_SECONDS, "within_time": treasure["total_seconds"] <= BUDGET_SECONDS,
                   "memory_mb": BUDGET_MB, "within_memory": peak <= BUDGET_MB},
    }
    sys.stdout.write(json.dumps(payload) + "\n")
    return 0 if payload["budget"]["within_time"] and payload["budget"]["within_memory"] else 1


if __name__ == "__main__":
    sys.exit(main())
