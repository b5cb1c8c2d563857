"""``kinesym info``: versions of kinesym and the native libraries it uses."""

from __future__ import annotations

import argparse
import importlib.metadata as md
import platform

from kinesym import __version__
from kinesym.cli._common import emit_json

_LIBRARIES = ("numpy", "scipy", "scikit-learn", "opencv-python-headless", "pyefd", "open3d-cpu",
              "pybullet", "example-robot-data", "unified-planning", "up-fast-downward", "pyperplan")


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("info", help="print kinesym's and its libraries' versions as JSON")
    parser.set_defaults(handler=_run)


def _run(args: argparse.Namespace) -> int:
    versions: dict[str, str | None] = {}
    for name in _LIBRARIES:
        try:
            versions[name] = md.version(name)
        except md.PackageNotFoundError:
            versions[name] = None
    emit_json({"kinesym": __version__, "python": platform.python_version(), "libraries": versions})
    return 0
