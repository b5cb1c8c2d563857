"""``kinesym collab``: the collaborative tabletop from taught skills to executed plans.

Stages (rich progress bars on stderr): teach skills → collect option data → learn
symbols → write the planning files to ``DIR/model/`` → plan and execute ``--episodes``
episodes on unseen layouts. Writes ``DIR/report.json``, figures in ``DIR/plots/`` and
``DIR/index.html``; prints one JSON line on stdout (see :mod:`kinesym.pipeline.collab`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from kinesym.cli._common import add_robot, add_seed, console, emit_json, progress
from kinesym.cli.symbols import os_errors_as_kinesym
from kinesym.errors import InvalidParameterError
from kinesym.io import output_directory

#: What ``kinesym collab`` writes into ``--out`` (an earlier version's output of only these may be rewritten).
OUTPUTS = ("report.json", "data.npz", "skills", "model", "plots", "index.html")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``collab`` subcommand."""
    p = subparsers.add_parser("collab", help="learn symbols of the collaborative tabletop and execute plans")
    p.add_argument("--out", required=True, type=Path, help="output directory")
    add_seed(p)
    p.add_argument("--task", choices=("sort", "serve"), default="sort", help="goal of the executed episodes")
    p.add_argument("--samples", type=int, default=None, help="option samples to collect (default 1000)")
    p.add_argument("--episodes", type=int, default=20, help="episodes to execute (default 20)")
    p.add_argument("--jobs", type=int, default=2, help="collection workers (default 2)")
    p.add_argument("--backend", default="loky", choices=("loky", "sequential", "ray"), help="joblib backend")
    p.add_argument("--address", default=None, metavar="auto|HOST:PORT",
                   help="with --backend ray: collect on this running Ray cluster instead of a local one")
    p.add_argument("--data", type=Path, default=None, metavar="FILE", help="reuse an option data set")
    p.add_argument("--skills", type=Path, default=None, metavar="DIR", help="reuse a skill library")
    p.add_argument("--partner", default="helpful", choices=("helpful", "busy", "erratic"),
                   help="the partner's own policy (default helpful)")
    p.add_argument("--planner", default="vi", choices=("vi", "fd", "pyperplan"), help="planner (default vi)")
    p.add_argument("--no-plots", action="store_true", help="skip the figures and the HTML page")
    add_robot(p)
    p.set_defaults(handler=os_errors_as_kinesym(run), output_kinds={"out": "dir"}, output_owned=OUTPUTS)


def run(args: argparse.Namespace) -> int:
    """Handler of ``kinesym collab``."""
    if args.samples is not None and args.data is not None:
        raise InvalidParameterError("give --samples or --data, not both")
    if args.data is not None:  # not a FIFO, a device, a directory or a file of gigabytes: fail before any work
        from kinesym.safe_open import MAX_NPZ_FILE_BYTES, check_regular

        check_regular(args.data, limit=MAX_NPZ_FILE_BYTES, what="--data file", error=InvalidParameterError)
    if args.skills is not None:
        from kinesym.skills import SkillLibrary

        SkillLibrary.load(args.skills)  # a broken or foreign library fails here, in one line, before any work
    with output_directory(args.out, force=args.force, owned=OUTPUTS) as out:  # a run that fails leaves nothing in --out
        return _run(args, out)


def _run(args: argparse.Namespace, out: Path) -> int:
    from kinesym.pipeline.collab import CollabConfig, run_collab

    config = CollabConfig(out=out, seed=args.seed, task=args.task, samples=args.samples or 1000,
                          episodes=args.episodes, jobs=args.jobs, backend=args.backend, address=args.address,
                          data=args.data, skills=args.skills, planner=args.planner, robot=args.robot,
                          partner=args.partner)
    with progress() as bar:
        tasks: dict[str, int] = {}

        def on_progress(stage: str, done: int, total: int) -> None:
            if stage not in tasks:
                tasks[stage] = bar.add_task(stage, total=total)
            bar.update(tasks[stage], completed=done, total=total)

        result = run_collab(config, on_progress, plots=not args.no_plots)
    console.print(f"[bold]collab {args.task}[/] with a {args.partner} partner: physics-judged success {result.success_rate:.0%} over "
                  f"{len(result.episodes)} episodes (model predicted {result.predicted_success:.0%}); "
                  f"{result.n_partitions} partitions, {result.n_symbols} symbols, {result.n_operators} operators")
    emit_json({k: v for k, v in result.to_dict().items() if k != "episodes"} | {"out": str(args.out)})
    return 0
