"""``kinesym symbols collect|learn``: option data and learned symbolic models.

``collect`` writes an option data set (``.npz``); ``learn`` collects (``--samples``) or
loads (``--data``) one, learns the symbolic model and writes ``DIR/model.npz``,
``DIR/stats.json`` and the planning files (``domain.ppddl``, ``domain.pddl``,
``problem.pddl``, by :func:`kinesym.symbols.ppddl.write_planning_files`). Both print one
JSON line on stdout.
"""

from __future__ import annotations

import argparse
import functools
import logging
import time
from collections.abc import Callable
from pathlib import Path

from kinesym.cli._common import add_seed, console, emit_json, progress
from kinesym.errors import InvalidParameterError, ModelFileError, PlanningError
from kinesym.io import atomic_directory, save_json
from kinesym.pipeline.domains import DOMAINS, goal_grounder, make_domain

log = logging.getLogger(__name__)


def os_errors_as_kinesym(handler: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """Wrap a CLI handler so an unwritable/unreadable path is a one-line ModelFileError, not a traceback."""

    @functools.wraps(handler)
    def wrapped(args: argparse.Namespace) -> int:
        try:
            return handler(args)
        except OSError as exc:
            where = exc.filename if exc.filename is not None else "file"
            raise ModelFileError(f"cannot use {where}: {exc.strerror or type(exc).__name__}") from None

    return wrapped


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("symbols", help="collect option data and learn symbolic models")
    sub = parser.add_subparsers(dest="symbols_command", metavar="ACTION")

    collect = sub.add_parser("collect", help="collect option executions by random exploration")
    _add_common(collect)
    collect.add_argument("--samples", type=int, required=True, help="number of (s, o, r, s') samples")
    collect.add_argument("--out", required=True, help="data set file (.npz)")
    collect.set_defaults(handler=os_errors_as_kinesym(_collect), output_kinds={"out": "file"})

    learn = sub.add_parser("learn", help="learn a symbolic model (and its PPDDL/PDDL files)")
    _add_common(learn)
    source = learn.add_mutually_exclusive_group(required=True)
    source.add_argument("--samples", type=int, help="collect this many samples first")
    source.add_argument("--data", help="a data set written by 'kinesym symbols collect'")
    learn.add_argument("--out", required=True, help="output directory")
    learn.add_argument("--min-samples", type=int, default=5, help="smallest partition kept (default 5)")
    learn.add_argument("--plot", action="store_true", help="also write figures to DIR/plots/")
    learn.set_defaults(handler=os_errors_as_kinesym(_learn), output_kinds={"out": "dir"}, output_owned=_MODEL_DIR_FILES)
    parser.set_defaults(handler=lambda args: (parser.print_help(), 2)[1])


def _add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--domain", required=True, choices=sorted(DOMAINS), help="option domain")
    add_seed(parser)
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (default 1; -1: all cores)")
    parser.add_argument("--backend", default="loky", choices=("loky", "threading", "sequential", "ray"),
                        help="joblib backend for collection (ray needs the [ray] extra)")
    parser.add_argument("--address", default=None, metavar="auto|HOST:PORT",
                        help="with --backend ray: collect on this running Ray cluster instead of a local one")
    parser.add_argument("--episode-length", type=int, default=None, help="options per episode")
    parser.add_argument("--config", default=None, metavar="JSON",
                        help='domain keyword arguments as a JSON object, e.g. \'{"task": "serve"}\' (tabletop)')


def _domain(args: argparse.Namespace):
    """The domain named by ``--domain``, built with ``--config``'s keyword arguments."""
    import json

    try:
        config = json.loads(args.config) if args.config else {}
    except json.JSONDecodeError as exc:
        raise InvalidParameterError(f"--config is not JSON: {exc}") from None
    if not isinstance(config, dict):
        raise InvalidParameterError("--config must be a JSON object of domain keyword arguments")
    try:
        return make_domain(args.domain, **config)
    except TypeError as exc:
        raise InvalidParameterError(f"--config does not fit domain {args.domain!r}: {exc}") from None


def _collect_data(args: argparse.Namespace, n_samples: int, domain=None):
    from kinesym.symbols.data import collect

    if n_samples < 1:
        raise InvalidParameterError(f"--samples must be >= 1, got {n_samples}")
    domain = _domain(args) if domain is None else domain
    with progress() as bar:
        task = bar.add_task(f"collecting {args.domain}", total=n_samples)
        data = collect(domain, n_samples, seed=args.seed, jobs=args.jobs, backend=args.backend,
                       address=args.address, episode_length=args.episode_length,
                       on_progress=lambda done, total: bar.update(task, completed=done))
    return data


def _collect(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    data = _collect_data(args, args.samples)
    data.save(args.out)
    emit_json({"domain": args.domain, "samples": len(data), "episodes": data.meta["n_episodes"],
               "goals": int(data.done.sum()), "seconds": round(time.perf_counter() - t0, 3), "out": args.out})
    return 0


#: Everything ``learn`` may write into its directory.
_MODEL_DIR_FILES = ("model.npz", "stats.json", "domain.ppddl", "domain.pddl", "problem.pddl", "problem.json", "plots")


def _learn(args: argparse.Namespace) -> int:
    from kinesym.symbols.build import learn_model
    from kinesym.symbols.data import OptionDataset, check_dataset_domain

    t0 = time.perf_counter()
    domain = _domain(args)
    if args.data is not None:
        data = OptionDataset.load(args.data)
        check_dataset_domain(data, domain)
    else:
        data = _collect_data(args, args.samples, domain)
    t_collect = time.perf_counter() - t0
    with console.status("learning the symbolic model") as status:
        model = learn_model(data, seed=args.seed, jobs=args.jobs, min_samples=args.min_samples, domain=domain,
                            on_stage=lambda name: status.update(f"learning: {name}"))
    # wall-clock times go to the report (stdout), never into the files: same inputs, same bytes
    seconds = {**model.stats.pop("seconds", {}), "collect": t_collect if args.data is None else 0.0}
    out = Path(args.out)
    with atomic_directory(out, owned=_MODEL_DIR_FILES, force=args.force) as tmp:  # the directory is the old one or the new one, never a mix
        model.save(tmp)
        save_json(tmp / "stats.json", "symbols-stats", model.stats)
        files, warning = _planning_files(model, tmp, domain, args.seed, data)
        warning = warning and warning.replace(str(tmp), str(out))
        if args.plot:
            from kinesym.plots.symbols import plot_model

            files.update(plot_model(model, data, tmp / "plots"))
    files = {k: out / Path(p).relative_to(tmp) for k, p in files.items()}
    if warning:
        console.print(f"[yellow]warning:[/] {warning}")
    table = {k: model.stats[k] for k in ("n_samples", "n_partitions", "n_factors", "n_symbols", "n_operators")}
    console.print(f"[bold]{args.domain}[/]: " + ", ".join(f"{k[2:]} {v}" for k, v in table.items()))
    emit_json({"domain": args.domain, **table, "seconds": round(time.perf_counter() - t0, 3),
               "seconds_by_stage": seconds, "out": str(out),
               "files": sorted(str(p) for p in files.values()), "warning": warning})
    return 0


def _planning_files(model, out: Path, domain, seed: int, data) -> tuple[dict[str, Path], str | None]:
    """Write the planning files; if no goal can be grounded (too little data), only the domain files.

    Returns the files written and a warning (None if every file was written).
    """
    from kinesym.symbols.ppddl import write_planning_files

    try:
        return dict(write_planning_files(model, out, domain=domain, seed=seed, data=data,
                                         ground=goal_grounder(domain))), None
    except PlanningError as exc:
        # the model is still useful (and saved); a stale problem from an earlier run must not survive
        for name in ("problem.pddl", "problem.json"):
            (out / name).unlink(missing_ok=True)
        warning = f"no planning problem written: {exc}"
        files = {name: out / name for name in ("domain.ppddl", "domain.pddl") if (out / name).is_file()}
        return files, warning
