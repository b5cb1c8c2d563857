"""Output paths checked before any work is done: a bad ``--out`` fails in milliseconds, in one line.

A path is writable when its nearest existing ancestor is a directory on a writable, real
file system (not ``/proc``, ``/sys`` or ``/dev``), its permission bits allow writing, and a
probe file can be created there; an existing target must be of the expected type (a
regular file, or a directory for directory outputs). Figures must also have an extension
the figure writer supports.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from kinesym.errors import OutputError

#: Extensions matplotlib's Agg canvas writes.
FIGURE_SUFFIXES = frozenset({".png", ".pdf", ".svg", ".svgz", ".jpg", ".jpeg", ".eps", ".ps",
                             ".tif", ".tiff", ".webp", ".pgf", ".raw", ".rgba"})
#: File systems whose files are not data: writing there is always refused.
VIRTUAL_ROOTS = ("/proc", "/sys", "/dev")
KINDS = ("file", "dir", "any", "figure")


def _nearest_existing(path: Path) -> Path:
    p = path
    while not p.exists() and p != p.parent:
        if p.is_symlink():  # a dangling link: its target's parent is what would be written
            p = Path(os.path.realpath(p))
            continue
        p = p.parent
    return p


def _virtual(path: Path) -> bool:
    real = os.path.realpath(path)
    return any(real == root or real.startswith(root + os.sep) for root in VIRTUAL_ROOTS)


def check_output(path: str | os.PathLike[str], *, option: str = "--out", kind: str = "file") -> Path:
    """Raise :class:`~kinesym.errors.OutputError` unless ``path`` can be written as ``kind``.

    Parameters
    ----------
    path : path-like
        The output the user asked for.
    option : str
        How the user named it (shown in the message, e.g. ``"--plot"``).
    kind : {"file", "dir", "any", "figure"}
        A regular file, a directory, either, or a figure file (extension checked against
        :data:`FIGURE_SUFFIXES`).

    Returns
    -------
    Path
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    text = os.fspath(path)
    if not text or "\x00" in text:
        raise OutputError(f"{option}: empty or invalid path {text!r}")
    target = Path(os.path.abspath(text))

    def fail(reason: str) -> None:
        raise OutputError(f"cannot write {option} {text}: {reason}")

    if kind == "figure" and target.suffix.lower() not in FIGURE_SUFFIXES:
        fail(f"unsupported figure format {target.suffix or '(no extension)'!r}; use one of "
             f"{', '.join(sorted(s.lstrip('.') for s in FIGURE_SUFFIXES))}")
    if _virtual(target) or _virtual(_nearest_existing(target)):
        fail("it is on a virtual file system (/proc, /sys, /dev)")
    if target.exists():
        mode = target.stat().st_mode
        if kind == "dir" and not stat.S_ISDIR(mode):
            fail("it exists and is not a directory")
        if kind in ("file", "figure") and not stat.S_ISREG(mode):
            fail("it exists and is a directory" if stat.S_ISDIR(mode) else "it is not a regular file")
        if kind == "any" and not (stat.S_ISDIR(mode) or stat.S_ISREG(mode)):
            fail("it is neither a regular file nor a directory")
    ancestor = _nearest_existing(target.parent)
    if not ancestor.is_dir():
        fail(f"{ancestor} is a file, not a directory")
    _check_writable_dir(ancestor, fail)
    return target


def _check_writable_dir(directory: Path, fail) -> None:
    """Permission bits, mount flags and a real probe file in ``directory``."""
    st = directory.stat()
    if not os.access(directory, os.W_OK | os.X_OK) or not st.st_mode & 0o222:
        fail(f"directory {directory} is read-only")
    try:
        if os.statvfs(directory).f_flag & os.ST_RDONLY:
            fail(f"directory {directory} is on a read-only file system")
    except OSError:
        pass
    try:
        fd, probe = tempfile.mkstemp(prefix=".kinesym-probe-", dir=directory)
    except OSError as exc:
        fail(f"directory {directory} is not writable ({exc.strerror or type(exc).__name__})")
    os.close(fd)
    os.unlink(probe)


#: Default kind of each output option the CLI checks up front (dest -> (flag, kind)).
CLI_OUTPUTS = {"out": ("--out", "any"), "plot": ("--plot", "figure"), "save_plan": ("--save-plan", "file")}


def check_cli_outputs(args: object) -> None:
    """Check every output option of a parsed command line before the command runs.

    Looks at the ``out``, ``plot`` and ``save_plan`` attributes (strings or paths; flags such
    as ``--plot`` without a value are skipped). A subcommand refines the kinds with
    ``parser.set_defaults(output_kinds={"out": "dir"})``.
    """
    kinds = dict(getattr(args, "output_kinds", None) or {})
    for dest, (flag, default) in CLI_OUTPUTS.items():
        value = getattr(args, dest, None)
        if isinstance(value, str | os.PathLike) and not isinstance(value, bool):
            check_output(value, option=flag, kind=kinds.get(dest, default))
