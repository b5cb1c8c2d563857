"""``kinesym handover``: fluent robot–human handovers with an Interaction ProMP and phase estimation.

Teaches ``--demos`` kinesthetic handovers per direction with the simulated human partner,
fits one Interaction ProMP per direction over ``[glove xyz, q1..qJ]``, then runs ``--trials``
unseen hand motions per direction with the ProMP (phase estimated every camera frame) and,
on the first ``--baseline-motions`` of them, the ``wait_then_reach`` and ``no_phase_estimation``
baselines. Writes
``report.json``, ``model/``, ``phase.png``, ``trajectories.png``, ``fluency.png``,
``handover.gif`` and ``index.html`` to ``--out``.
"""

from __future__ import annotations

import argparse
import os
from typing import TYPE_CHECKING, Any

from rich.table import Table

from kinesym.cli._common import add_robot, add_seed, console, emit_json, progress
from kinesym.errors import InvalidParameterError
from kinesym.io import output_directory

if TYPE_CHECKING:
    from kinesym.pipeline.handover_report import HandoverReport

#: What ``kinesym handover`` writes into ``--out`` (an earlier version's output of only these may be rewritten).
OUTPUTS = ("report.json", "model", "phase.png", "trajectories.png", "fluency.png", "handover.gif", "index.html")


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("handover", help="robot-human handovers with phase estimation, vs baselines")
    parser.add_argument("--out", default="kinesym-handover", help="output directory (default ./kinesym-handover)")
    add_seed(parser)
    parser.add_argument("--direction", choices=("give", "take", "both"), default="both",
                        help="give (robot to human), take (human to robot) or both (default both)")
    parser.add_argument("--demos", type=int, default=18, help="kinesthetic demonstrations per direction (default 18)")
    parser.add_argument("--trials", type=int, default=24, help="unseen hand motions per direction (default 24)")
    parser.add_argument("--width", type=int, default=160, help="chest-camera width in pixels (default 160)")
    parser.add_argument("--height", type=int, default=120, help="chest-camera height in pixels (default 120)")
    parser.add_argument("--no-goal-correction", action="store_true",
                        help="reach with the conditioned Interaction ProMP alone (no IK of the predicted goal "
                             "faded into the end); report.json names it in reach_mode")
    parser.add_argument("--no-baselines", action="store_true", help="skip the two baselines (faster)")
    parser.add_argument("--no-cache", action="store_true",
                        help="teach again even if the cache holds models taught with these settings")
    parser.add_argument("--baseline-motions", type=int, default=12,
                        help="the baselines run on the first N trial motions per direction (default 12)")
    parser.add_argument("--jobs", type=int, default=2,
                        help="processes, one direction each (default 2; -1 every core); the result does not "
                             "depend on it")
    add_robot(parser)
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON line on stdout")
    parser.set_defaults(handler=_run, output_kinds={"out": "dir"}, output_owned=OUTPUTS)


def _table(report: HandoverReport) -> Table:
    table = Table(title="kinesym handover: mean over trials", pad_edge=False)
    for col in ("direction", "mode", "success", "human idle s", "robot idle s", "handover s", "phase err"):
        table.add_column(col, justify="left" if col in ("direction", "mode") else "right", no_wrap=True)

    def num(v: float | None, fmt: str = "{:.2f}") -> str:
        return "-" if v is None else fmt.format(v)

    for direction, modes in report.by_direction.items():
        for mode, s in modes.items():
            table.add_row(direction, mode, num(s.success_rate, "{:.0%}"), num(s.human_idle_s),
                          num(s.robot_idle_s), num(s.handover_s), num(s.median_phase_error, "{:.3f}"))
    return table


def _run(args: argparse.Namespace) -> int:
    from kinesym.pipeline.handover_run import HandoverConfig, run_handover
    from kinesym.sim.exchange import DIRECTIONS

    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise InvalidParameterError(f"--out {args.out!r} exists and is not a directory")
    if args.jobs == 0 or args.jobs < -1:
        raise InvalidParameterError(f"--jobs must be >= 1 or -1, got {args.jobs}")
    directions = DIRECTIONS if args.direction == "both" else (args.direction,)
    cfg = HandoverConfig(seed=args.seed, n_demos=args.demos, n_trials=args.trials, directions=directions,
                         width=args.width, height=args.height, baselines=not args.no_baselines,
                         baseline_motions=args.baseline_motions,
                         goal_correction=not args.no_goal_correction, robot=args.robot)
    with progress(disable=args.json and not console.is_terminal) as bar:
        tasks: dict[str, Any] = {}

        def update(stage: str, done: int, total: int) -> None:
            if stage not in tasks:
                tasks[stage] = bar.add_task(stage, total=total)
            bar.update(tasks[stage], completed=done, total=total)

        with output_directory(args.out, force=args.force, owned=OUTPUTS) as out:  # the whole result or nothing
            report = run_handover(cfg, out, update, jobs=args.jobs, use_cache=not args.no_cache)
    console.print(_table(report))
    console.print(f"[bold]{report.reach_mode}: success {100 * report.success_rate:.0f} %[/] of "
                  f"{len(report.trials)} trials, median phase error {report.median_phase_error}, "
                  f"{report.seconds:.0f} s -> {args.out}")
    if args.json:
        doc = report.to_dict()
        emit_json({k: doc[k] for k in ("mode", "reach_mode", "robot", "n_demos", "success_rate", "success_rate_by_direction",
                                       "median_phase_error", "human_idle_s", "handover_s", "baselines", "seconds")})
    return 0
