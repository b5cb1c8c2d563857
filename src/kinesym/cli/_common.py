"""Helpers shared by the subcommand modules: JSON output, progress bars, seeds, number lists."""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from kinesym.io import atomic_write_text, to_json

#: Human-facing output (tables, progress) goes to stderr so stdout stays machine-readable.
console = Console(stderr=True)


def progress(*, disable: bool = False) -> Progress:
    """A rich progress bar on stderr (hidden when ``disable`` or stderr is not a terminal, so a
    log or a pipe gets no half-drawn bar when the run is interrupted)."""
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        disable=disable or not console.is_terminal,
        transient=False,
    )


def emit_json(payload: dict[str, Any], out: str | Path | None = None) -> None:
    """Print ``payload`` as one JSON line on stdout; also write it to ``out`` if given."""
    line = to_json(payload, indent=None)
    if out is not None:
        atomic_write_text(out, to_json(payload) + "\n")
    sys.stdout.write(line + "\n")
    sys.stdout.flush()


def add_robot(parser: argparse.ArgumentParser) -> None:
    """Add the common ``--robot`` flag: a key of :data:`kinesym.robots.ROBOT_SPECS` (pure data, no PyBullet)."""
    from kinesym.robots import DEFAULT_ROBOT, ROBOT_SPECS

    parser.add_argument("--robot", choices=tuple(ROBOT_SPECS), default=DEFAULT_ROBOT,
                        help="the simulated robot: Baxter's right arm, or a Franka Panda mounted beside the table "
                             f"(kinesym.robots.ROBOT_SPECS; default {DEFAULT_ROBOT})")


def add_seed(parser: argparse.ArgumentParser, default: int = 0) -> None:
    """Add the common ``--seed`` flag."""
    parser.add_argument("--seed", type=int, default=default, help=f"random seed (default {default})")


#: What argparse must read as a value, not an option: ``-0.19``, ``-.5``, ``-1e-3``, ``-0.19,0.0``.
NEGATIVE_NUMBER = re.compile(r"^-\.?\d")


def number_list(text: str) -> list[float]:
    """One command-line token of numbers separated by commas (``"-0.19,0.0"``) → floats.

    Raises
    ------
    argparse.ArgumentTypeError
        Naming the token (argparse turns it into a one-line usage error, exit code 2).
    """
    parts = [p.strip() for p in text.split(",")]
    try:
        if not parts or any(not p for p in parts):
            raise ValueError
        return [float(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number or a comma-separated list of numbers") from None


class NumberListAction(argparse.Action):
    """``nargs="+"`` of :func:`number_list` tokens, flattened: ``--values -0.19 0.0`` and
    ``--values=-0.19,0.0`` both give ``[-0.19, 0.0]``."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: Any, option_string: str | None = None) -> None:
        setattr(namespace, self.dest, [x for token in values for x in token])


def add_number_list(parser: argparse.ArgumentParser | argparse._ArgumentGroup, flag: str, **kwargs: Any) -> None:
    """Add a numeric list flag (space- or comma-separated; negative numbers are values)."""
    parser.add_argument(flag, nargs="+", type=number_list, action=NumberListAction, **kwargs)
