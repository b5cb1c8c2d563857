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
from kinesym.ownership import check_owned, read_manifest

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
    from kinesym.atomic import signals_deferred

    with signals_deferred():  # a Ctrl-C here must not leave the probe behind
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
    ``parser.set_defaults(output_kinds={"out": "dir"})``. Beyond :func:`check_output`:

    - a directory output must be kinesym's to write (:func:`kinesym.ownership.check_owned`),
      and a file output that exists must be a kinesym ``.npz``/``.json`` file — unless
      ``args.force``;
    - no output may be one of the command's inputs (any other path-valued argument), and no
      input may lie inside a directory output (it would be replaced with the directory).
    """
    kinds = dict(getattr(args, "output_kinds", None) or {})
    force = bool(getattr(args, "force", False))
    outputs: list[tuple[str, str, Path]] = []
    for dest, (flag, default) in CLI_OUTPUTS.items():
        value = getattr(args, dest, None)
        if isinstance(value, str | os.PathLike) and not isinstance(value, bool):
            kind = kinds.get(dest, default)
            check_output(value, option=flag, kind=kind)
            outputs.append((flag, kind, Path(value)))
    inputs = [p for dest, v in vars(args).items() if dest not in CLI_OUTPUTS for p in _paths(v)]
    for flag, kind, path in outputs:
        _check_not_an_input(flag, kind, path, inputs)
        if kind == "dir" or (kind == "any" and path.is_dir()):
            check_owned(path, force=force, option=flag, owned=getattr(args, "output_owned", ()))
        elif not force:
            check_replaceable_file(path, option=flag)


def _paths(value: object) -> list[Path]:
    """The existing paths among an argument's value(s)."""
    values = value if isinstance(value, list | tuple) else [value]
    found = []
    for v in values:
        if isinstance(v, str | os.PathLike) and not isinstance(v, bool):
            text = os.fspath(v)
            if text and "\x00" not in text and len(text) < 4096 and os.path.lexists(text):
                found.append(Path(text))
    return found


def _check_not_an_input(flag: str, kind: str, out: Path, inputs: list[Path]) -> None:
    real_out = os.path.realpath(out)
    for path in inputs:
        real_in = os.path.realpath(path)
        if real_in == real_out:
            raise OutputError(f"{flag} {out} is also an input of this command; write to another path")
        if kind in ("dir", "any") and os.path.isdir(real_out) and real_in.startswith(real_out + os.sep):
            raise OutputError(f"{flag} {out} holds the input {path}, which writing the directory would "
                              "replace; write to another directory")
        if os.path.isdir(real_in) and real_out.startswith(real_in + os.sep) and os.path.lexists(real_out):
            from kinesym.io import is_kinesym_file

            listed = read_manifest(Path(real_in)) or set()
            if Path(os.path.relpath(real_out, real_in)).as_posix() in listed or is_kinesym_file(real_out):
                raise OutputError(f"{flag} {out} is part of the input directory {path}; write to another path")


#: Output formats kinesym tags with its own header (an existing such file kinesym did not write is kept).
TAGGED_SUFFIXES = (".npz", ".json")


def check_replaceable_file(path: str | os.PathLike[str], *, option: str = "--out") -> None:
    """Refuse to replace an existing ``.npz``/``.json`` file that is not a kinesym file.

    Files of formats without a header (CSV, figures, plan text) are replaced, as by any
    command-line tool; a symlink is written through (checked at its target).
    """
    p = Path(os.path.realpath(path))
    if p.suffix.lower() not in TAGGED_SUFFIXES or not p.is_file():
        return
    from kinesym.io import is_kinesym_file

    if not is_kinesym_file(p):
        raise OutputError(f"refusing to replace {option} {path}: it is not a file kinesym wrote; "
                          "choose another name, or pass --force")
