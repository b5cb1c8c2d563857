"""Collection workers: speed-up of 2 persistent workers over 1, with byte-identical data, in one run.

Prints ONE JSON line: for ``--samples`` tabletop samples (default 200, seed 7) the wall and CPU
seconds with ``--jobs 1`` (the peer) and with 2 loky workers (and 2 Ray actors with ``--ray``),
the speed-up (1-worker wall / 2-worker wall), whether the saved ``data.npz`` files are the same
bytes, the episodes each worker ran, the loky workers' own CPU seconds (start-up included; the
parent's ``*_cpu_s`` is only its dispatching), and the load average before and after (the machine
is shared: a speed-up is only meaningful when the load stays below the number of cores).

Usage::

    python benchmarks/collect_bench.py --skills DIR --samples 200 [--domain tabletop|playroom] [--ray]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import tempfile
import time
from pathlib import Path


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _process_cpu(pid: int) -> float:
    """CPU seconds (user + system) a live process has used since it started (Linux ``/proc``)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skills", default=None, help="tabletop skill library (default: the cache)")
    ap.add_argument("--domain", default="tabletop")
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--ray", action="store_true", help="also 2 Ray actors on a local Ray")
    args = ap.parse_args()
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    from kinesym.pipeline.domains import make_domain
    from kinesym.symbols import collect

    config = {"skills_dir": args.skills} if args.domain == "tabletop" and args.skills else {}
    domain = make_domain(args.domain, **config)
    if hasattr(domain, "skills_dir"):
        domain.skills_dir()  # teach into the cache now, not inside the first timed run
    out: dict = {"bench": "collect", "domain": args.domain, "samples": args.samples, "seed": args.seed,
                 "cpu_count": os.cpu_count(), "load_average_before": round(os.getloadavg()[0], 2)}
    runs = [("jobs1", 1, "loky"), ("loky2", 2, "loky")] + ([("ray2", 2, "ray")] if args.ray else [])
    files = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, jobs, backend in runs:
            ran: dict[str, int] = {}
            wall, cpu, child = time.perf_counter(), time.process_time(), _children_cpu()
            data = collect(domain, args.samples, seed=args.seed, jobs=jobs, backend=backend,
                           on_episode=lambda i, w, ran=ran: ran.__setitem__(w, ran.get(w, 0) + 1))
            out[f"{name}_s"] = round(time.perf_counter() - wall, 2)
            out[f"{name}_cpu_s"] = round(time.process_time() - cpu + _children_cpu() - child, 2)
            out[f"{name}_episodes_per_worker"] = sorted(ran.values())
            pids = [int(w[4:]) for w in ran if w.startswith("pid:")]
            if pids:  # loky's workers live on: their whole CPU (start-up, world, episodes) read from /proc
                out[f"{name}_worker_cpu_s"] = round(sum(_process_cpu(pid) for pid in pids), 2)
            path = Path(tmp) / f"{name}.npz"
            data.save(path)
            files[name] = path.read_bytes()
        for name, _, _ in runs[1:]:
            out[f"{name}_speedup"] = round(out["jobs1_s"] / out[f"{name}_s"], 3)
            out[f"{name}_identical_bytes"] = files[name] == files["jobs1"]
    out["load_average_after"] = round(os.getloadavg()[0], 2)
    domain.close() if hasattr(domain, "close") else None
    print(json.dumps(out))


if __name__ == "__main__":
    main()
