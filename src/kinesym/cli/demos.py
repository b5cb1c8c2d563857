"""``kinesym demos import``: external recordings (CSV, ROS bags) → a demonstrations file.

    kinesym demos import rec1.csv rec2.csv --joint-columns 'q*' --object-columns 'obj_*' --out demos.npz
    kinesym demos import run1.bag run2.bag --joints-topic /joint_states --joint-names j1,j2,j3 \\
        --object-topic /object --out demos.npz

One file or bag is one demonstration; the output is what ``kinesym promp fit`` reads.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from kinesym.cli._common import console, emit_json, progress
from kinesym.errors import InvalidParameterError


def _names(values: list[str] | None) -> list[str] | None:
    """``a,b c`` → ``[a, b, c]`` (commas or spaces); an empty name (``''``, ``a,,b``) is an error."""
    if not values:
        return None
    names = [v.strip() for item in values for v in item.split(",")]
    if not all(names):
        raise InvalidParameterError(f"--joint-names: empty joint name in {','.join(values)!r}")
    return names


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("demos", help="import demonstrations recorded outside kinesym (CSV, ROS bags)")
    sub = parser.add_subparsers(dest="demos_command", metavar="ACTION", required=True)
    imp = sub.add_parser(
        "import", help="CSV files / ROS bags → DEMOS.npz (one file or bag per demonstration)",
        description="Turn recordings into the demonstrations file `kinesym promp fit` reads. CSV: one file per "
                    "demonstration with a header. ROS bags (ROS 1 .bag, ROS 2 .db3/.mcap or bag directory, read "
                    "with rosbags, no ROS install): one bag per demonstration, joints from a JointState topic.")
    imp.add_argument("inputs", nargs="+", type=Path, metavar="FILE", help=".csv files and/or ROS bags")
    imp.add_argument("--out", required=True, type=Path, metavar="DEMOS.npz", help="demonstrations file to write")
    csv_opts = imp.add_argument_group("CSV")
    csv_opts.add_argument("--time-column", default=None, metavar="NAME",
                          help="time column in seconds (default: the first of t, time, time_s, timestamp, stamp)")
    csv_opts.add_argument("--time-scale", type=float, default=1.0, metavar="S",
                          help="seconds per unit of the time column (e.g. 1e-9 for ns; default 1)")
    csv_opts.add_argument("--joint-columns", nargs="+", default=None, metavar="PATTERN",
                          help="joint columns by name or glob, in order (default: all but time and object)")
    csv_opts.add_argument("--object-columns", nargs="+", default=None, metavar="PATTERN",
                          help="context columns by name or glob (object or task parameters; any number, named by their header)")
    bag = imp.add_argument_group("ROS bags")
    bag.add_argument("--joints-topic", default="/joint_states", metavar="TOPIC",
                     help="sensor_msgs/msg/JointState topic (default /joint_states)")
    bag.add_argument("--joint-names", nargs="+", default=None, metavar="NAME",
                     help="joints to keep, in this order (commas or spaces; default: those of the first message)")
    bag.add_argument("--object-topic", default=None, metavar="TOPIC",
                     help="geometry_msgs/msg/PointStamped or PoseStamped (3 context dims x, y, z) or "
                          "std_msgs/msg/Float64MultiArray (k context dims obj_0 .. obj_k-1)")
    imp.add_argument("--object-series", action="store_true",
                     help="keep the object state as a time series aligned with the joints "
                          "(default: its state at the start of the demonstration)")
    imp.add_argument("--json", action="store_true", help="print a summary as one JSON line on stdout")
    imp.set_defaults(handler=_run_import, output_kinds={"out": "file"})


def _run_import(args: argparse.Namespace) -> int:
    from kinesym.importers import import_demonstrations
    from kinesym.promp import save_demonstrations

    if args.out.is_dir():
        raise InvalidParameterError(f"--out {str(args.out)!r} is a directory; give a file name such as demos.npz")
    csv_options = {"time_column": args.time_column, "joint_columns": args.joint_columns,
                   "object_columns": args.object_columns, "object_series": args.object_series,
                   "time_scale": args.time_scale}
    bag_options = {"joints_topic": args.joints_topic, "joint_names": _names(args.joint_names),
                   "object_topic": args.object_topic, "object_series": args.object_series}
    with progress(disable=len(args.inputs) < 3) as bar:
        task = bar.add_task("importing", total=len(args.inputs))
        demos = import_demonstrations(args.inputs, csv_options=csv_options, bag_options=bag_options,
                                      progress=lambda done, total: bar.update(task, completed=done))
    joint_names, context_names = list(demos[0].joint_names), list(demos[0].context_names)
    save_demonstrations(args.out, demos, meta={"source": "import"})
    durations = [d.duration for d in demos]
    rates = [(d.t.size - 1) / d.duration for d in demos if d.duration > 0]
    context = f"{len(context_names)} context ({', '.join(context_names)}), " if context_names else "no context, "
    console.print(f"demos import: {len(demos)} demonstrations, {context}{len(joint_names)} trajectory dims "
                  f"({', '.join(joint_names)}), {min(durations):.2f}-{max(durations):.2f} s, "
                  f"~{np.median(rates):.0f} Hz → {args.out}")
    if args.json:
        emit_json({"out": str(args.out), "n_demos": len(demos), "joint_names": joint_names,
                   "context_names": context_names,
                   "durations_s": durations, "n_samples": [int(d.t.size) for d in demos],
                   "object_series": bool(args.object_series),
                   "sources": [d.meta["source"] for d in demos]})
    return 0
