"""Helpers shared by the subcommand modules: JSON output, progress bars, seeds."""

from __future__ import annotations

import argparse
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


def add_seed(parser: argparse.ArgumentParser, default: int = 0) -> None:
    """Add the common ``--seed`` flag."""
    parser.add_argument("--seed", type=int, default=default, help=f"random seed (default {default})")
