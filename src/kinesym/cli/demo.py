"""``kinesym demo``: the paper's reach-to-grasp experiment end to end in the simulated Baxter.

Teaches ``--demos`` kinesthetic demonstrations over ``--workspace``, fits the motion model
(``--model``), reproduces ``--trials`` novel placements (or hand positions with ``--target
human``) with the conditioned ProMP alone — or, with ``--ik-correction``, with the IK
correction faded in (``reach_mode`` ``"promp+ik"``) — and writes ``report.json``,
``demos.npz``, ``promp.npz``, ``demos.png``, ``grasp.png``, ``trials.png`` and ``frames.png``
to ``--out``. Progress and a results table go to stderr; ``--json`` prints the summary as one
JSON line on stdout.
"""

from __future__ import annotations

import argparse
import math
import os
from typing import TYPE_CHECKING, Any

from rich.table import Table

from kinesym.cli._common import add_robot, add_seed, console, emit_json, progress
from kinesym.errors import InvalidParameterError
from kinesym.io import output_directory

if TYPE_CHECKING:
    from kinesym.pipeline.demo_report import DemoReport

#: The objects of ``--object``: ObjectSpec arguments (shape, size m, colour); PyBullet loads lazily.
OBJECTS = {"cylinder": ("cylinder", (0.02, 0.10), "green"), "box": ("box", (0.04, 0.04, 0.10), "blue")}
#: What ``kinesym demo`` writes into ``--out`` (an earlier version's output of only these may be rewritten).
OUTPUTS = ("report.json", "demos.npz", "promp.npz", "demos.png", "grasp.png", "trials.png", "frames.png",
           "trial.gif", "index.html")


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("demo", help="teach, learn and reproduce reach-to-grasp in the simulated robot")
    parser.add_argument("--out", default="kinesym-demo", help="output directory (default ./kinesym-demo)")
    add_seed(parser)
    parser.add_argument("--demos", type=int, default=None,
                        help="kinesthetic demonstrations (default 18 for --workspace paper, 36 for table)")
    parser.add_argument("--trials", type=int, default=24, help="novel placements to reproduce (default 24)")
    parser.add_argument("--width", type=int, default=640, help="camera frame width in pixels (default 640)")
    parser.add_argument("--height", type=int, default=480, help="camera frame height in pixels (default 480)")
    parser.add_argument("--target", choices=("object", "human"), default="object",
                        help="reach to grasp an object, or reach to a person's hand (default object)")
    parser.add_argument("--object", choices=sorted(OBJECTS), default="cylinder",
                        help="object to grasp: a green 4x10 cm cylinder or a blue 4x4x10 cm box (default cylinder)")
    parser.add_argument("--workspace", choices=("paper", "table"), default="paper",
                        help="where objects are placed: the paper-sized 16x20 cm region, or the whole table the arm "
                             "reaches, x 0.45..0.75 m, y -0.65..0.10 m, any yaw (default paper)")
    parser.add_argument("--model", choices=("promp", "mixture", "auto"), default="auto",
                        help="motion model: one ProMP, a mixture of ProMPs, or the mixture when held-out likelihood "
                             "prefers it (default auto)")
    parser.add_argument("--ik-correction", action="store_true",
                        help="fade the IK solution of the perceived grasp pose into the end of the reach and judge "
                             "that (reach_mode promp+ik; the pure ProMP reach is also run and reported). Default: the "
                             "conditioned ProMP alone decides the grasp (reach_mode promp)")
    add_robot(parser)
    parser.add_argument("--recognize", action="store_true",
                        help="find the box by correspondence grouping of its known model: its 6-D pose gives the "
                             "grasp and the ProMP context (demonstrations and trials; needs --object box). The "
                             "report compares its orientation error with the colour mask's on the same frames")
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON line on stdout")
    parser.set_defaults(handler=_run, output_kinds={"out": "dir"}, output_owned=OUTPUTS)


def _summary(report: DemoReport, out: str) -> dict[str, Any]:
    """The ``--json`` line: the headline keys of report.json and the output directory."""
    keys = ("target", "workspace", "reach_mode", "model", "n_demos", "n_trials", "success_rate",
            "success_rate_pure_promp", "success_rate_promp_ik", "median_grasp_error_m",
            "median_grasp_error_m_pure_promp", "median_grasp_error_m_promp_ik", "by_region", "by_orientation",
            "trial_span_m", "teacher", "recognition", "seconds")
    doc = report.to_dict()
    return {**{k: doc[k] for k in keys if k in doc}, "out": out}


def _table(report: DemoReport) -> Table:
    from kinesym.pipeline.results import MODE_KEYS

    corrected = report.correction
    table = Table(title=f"kinesym demo: {report.target} trials ({report.workspace} workspace)",
                  show_lines=False, pad_edge=False)
    for col in ("#", "x,y,z (m)", "kind", "yaw°", "where", "ProMP", "mm"):
        table.add_column(col, justify="right" if col in ("#", "yaw°", "mm") else "left", no_wrap=True)
    if corrected:
        table.add_column("+IK", no_wrap=True)
        table.add_column("mm", justify="right", no_wrap=True)
    table.add_column("reason", overflow="fold")

    def verdict(ok: bool | None) -> str:
        return "-" if ok is None else ("[green]ok[/]" if ok else "[red]FAIL[/]")

    def mm(v: float | None) -> str:
        return "-" if v is None else f"{1000 * v:.1f}"

    for i, row in enumerate(report.trials):
        pure = row.modes.get(MODE_KEYS["promp"])
        cells = [str(i), ",".join(f"{v:.2f}" for v in row.position), row.orientation[:4],
                 f"{math.degrees(row.yaw):.0f}", row.region[:3], verdict(pure.success if pure else None),
                 mm(pure.grasp_error_m if pure else None)]
        if corrected:
            corr = row.modes.get(MODE_KEYS["promp+ik"])
            cells += [verdict(corr.success if corr else None), mm(corr.grasp_error_m if corr else None)]
        reason = row.failure_reason or ""
        if not reason and pure is not None and pure.reason:
            reason = f"ProMP only: {pure.reason}"
        cells.append(reason)
        table.add_row(*cells)
    return table


def _headline(report: DemoReport, out: str) -> str:
    """One line: the executed mode's success and median error, then the other mode's, labelled."""
    def mm(v: float | None) -> str:
        return "-" if v is None else f"{1000 * v:.1f} mm"

    mode = report.reach_mode
    model = report.model.kind if report.model else "promp"
    line = (f"[bold]{mode}: success {100 * report.success_rate:.0f} %[/] of {report.n_trials} trials, "
            f"median grasp-point error {mm(report.median_grasp_error_m)} ({model} model)")
    if mode == "promp+ik":
        line += (f"; pure ProMP alone: {100 * (report.success_rate_pure_promp or 0):.0f} %, "
                 f"{mm(report.median_grasp_error_m_pure_promp)}")
    return f"{line}; {report.seconds:.0f} s → {out}"


def _run(args: argparse.Namespace) -> int:
    from kinesym.pipeline import DemoConfig, run_demo
    from kinesym.sim.world import ObjectSpec

    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise InvalidParameterError(f"--out {args.out!r} exists and is not a directory")
    cfg = DemoConfig(n_demos=args.demos, n_trials=args.trials, seed=args.seed, width=args.width,
                     height=args.height, target=args.target, ik_correction=args.ik_correction,
                     spec=ObjectSpec(*OBJECTS[args.object]), workspace=args.workspace, model=args.model,
                     robot=args.robot, recognize=args.recognize)
    with progress(disable=args.json and not console.is_terminal) as bar:
        tasks = {"demos": bar.add_task("teaching demonstrations", total=cfg.n_demos),  # resolved by the workspace
                 "trials": bar.add_task("reproducing novel placements", total=cfg.n_trials)}

        def update(stage: str, done: int, total: int) -> None:
            bar.update(tasks[stage], completed=done, total=total)

        with output_directory(args.out, force=args.force, owned=OUTPUTS) as out:  # the whole result or nothing
            report = run_demo(cfg, out, update)
    console.print(_table(report))
    console.print(_headline(report, str(args.out)))
    if args.json:
        emit_json(_summary(report, str(args.out)))
    return 0
