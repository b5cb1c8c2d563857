"""``kinesym demo``: the paper's reach-to-grasp experiment end to end in the simulated Baxter.

Teaches ``--demos`` kinesthetic demonstrations, fits the ProMP, reproduces ``--trials`` novel
placements (or hand positions with ``--target human``) and writes ``report.json``,
``demos.npz``, ``promp.npz``, ``demos.png``, ``grasp.png``, ``trials.png`` and ``frames.png``
to ``--out``. Progress and a results table go to stderr; ``--json`` prints the summary as one
JSON line on stdout.
"""

from __future__ import annotations

import argparse
import math
import os
from typing import Any

from rich.table import Table

from kinesym.cli._common import add_seed, console, emit_json, progress
from kinesym.errors import InvalidParameterError

#: The objects of ``--object``: ObjectSpec arguments (shape, size m, colour); PyBullet loads lazily.
OBJECTS = {"cylinder": ("cylinder", (0.02, 0.10), "green"), "box": ("box", (0.04, 0.04, 0.10), "blue")}


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("demo", help="teach, learn and reproduce reach-to-grasp in the simulated Baxter")
    parser.add_argument("--out", default="kinesym-demo", help="output directory (default ./kinesym-demo)")
    add_seed(parser)
    parser.add_argument("--demos", type=int, default=18, help="kinesthetic demonstrations (default 18)")
    parser.add_argument("--trials", type=int, default=24, help="novel placements to reproduce (default 24)")
    parser.add_argument("--width", type=int, default=640, help="camera frame width in pixels (default 640)")
    parser.add_argument("--height", type=int, default=480, help="camera frame height in pixels (default 480)")
    parser.add_argument("--target", choices=("object", "human"), default="object",
                        help="reach to grasp an object, or reach to a person's hand (default object)")
    parser.add_argument("--object", choices=sorted(OBJECTS), default="cylinder",
                        help="object to grasp: a green 4x10 cm cylinder or a blue 4x4x10 cm box (default cylinder)")
    parser.add_argument("--no-correction", action="store_true",
                        help="execute only the pure ProMP reach (default: also the IK-corrected one)")
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON line on stdout")
    parser.set_defaults(handler=_run)


def _summary(report: dict[str, Any]) -> dict[str, Any]:
    keys = ("target", "n_demos", "n_trials", "success_rate", "success_rate_pure_promp", "median_grasp_error_m",
            "median_grasp_error_m_pure_promp", "by_region", "by_orientation", "teacher", "seconds", "out")
    return {k: report[k] for k in keys if k in report}


def _table(report: dict[str, Any]) -> Table:
    corrected = report.get("correction", False)
    table = Table(title=f"kinesym demo: {report['target']} trials", show_lines=False, pad_edge=False)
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

    for i, row in enumerate(report["trials"]):
        pure = row.get("pure_promp", {})
        cells = [str(i), ",".join(f"{v:.2f}" for v in row["position"]), row["orientation"][:4],
                 f"{math.degrees(row['yaw']):.0f}", row["region"][:3], verdict(pure.get("success")),
                 mm(pure.get("grasp_error_m"))]
        if corrected:
            corr = row.get("corrected", {})
            cells += [verdict(corr.get("success")), mm(corr.get("grasp_error_m"))]
        reason = row.get("reason", "")
        if not reason and pure.get("reason"):
            reason = f"ProMP only: {pure['reason']}"
        cells.append(reason)
        table.add_row(*cells)
    return table


def _run(args: argparse.Namespace) -> int:
    from kinesym.pipeline import DemoConfig, run_demo
    from kinesym.sim.world import ObjectSpec

    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise InvalidParameterError(f"--out {args.out!r} exists and is not a directory")
    cfg = DemoConfig(n_demos=args.demos, n_trials=args.trials, seed=args.seed, width=args.width,
                     height=args.height, target=args.target, correction=not args.no_correction,
                     spec=ObjectSpec(*OBJECTS[args.object]))
    with progress(disable=args.json and not console.is_terminal) as bar:
        tasks = {"demos": bar.add_task("teaching demonstrations", total=cfg.n_demos),
                 "trials": bar.add_task("reproducing novel placements", total=cfg.n_trials)}

        def update(stage: str, done: int, total: int) -> None:
            bar.update(tasks[stage], completed=done, total=total)

        report = run_demo(cfg, args.out, update)
    report["out"] = str(args.out)
    console.print(_table(report))
    rate, pure = report["success_rate"], report.get("success_rate_pure_promp")
    med = report.get("median_grasp_error_m")
    line = f"[bold]success {100 * rate:.0f} %[/] of {report['n_trials']} trials"
    if cfg.correction and pure is not None:
        line += f" (pure ProMP {100 * pure:.0f} %, median error {1000 * (report.get('median_grasp_error_m_pure_promp') or 0):.1f} mm)"
    if med is not None:
        line += f"; median grasp-point error {1000 * med:.1f} mm"
    console.print(f"{line}; {report['seconds']:.0f} s → {args.out}")
    if args.json:
        emit_json(_summary(report))
    return 0
