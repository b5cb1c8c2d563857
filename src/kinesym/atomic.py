"""Atomic, umask-respecting writes of files and of whole directories.

Files: written to a temporary next to the target and moved into place with
:func:`os.replace`, so a crash never leaves a half-written file under the real name; the
file gets the mode a plain ``open`` would (``0666 & ~umask``; ``mkstemp`` alone gives 0600).
Directories: :func:`atomic_directory` writes a sibling temporary directory and swaps it in
whole. Both are re-exported by :mod:`kinesym.io`.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import re
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path

from kinesym.errors import OutputError

_TMP_MARK = ".kinesym-tmp-"
_UMASK_LOCK = threading.Lock()


def current_umask() -> int:
    """The process's umask (read by setting and restoring it, under a lock)."""
    with _UMASK_LOCK:
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def file_mode() -> int:
    """The mode a new file gets under the current umask (``0o644`` under umask 022)."""
    return 0o666 & ~current_umask()


def _as_output_error(target: Path, exc: OSError) -> OutputError:
    return OutputError(f"cannot write {target}: {exc.strerror or type(exc).__name__}")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; move it onto ``path`` if the block succeeds.

    Use for writers that want a file name (``fig.savefig(tmp)``, ``np.savetxt(tmp, ...)``).
    The temporary keeps ``path``'s suffix so format sniffing by extension still works. On an
    exception (``KeyboardInterrupt`` included) the temporary is removed and ``path`` is
    untouched. An unwritable place raises :class:`~kinesym.errors.OutputError`.
    """
    target = Path(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}{_TMP_MARK}", suffix=target.suffix,
                                        dir=target.parent)
        os.fchmod(fd, file_mode())  # mkstemp creates 0600
        os.close(fd)
    except OSError as exc:
        raise _as_output_error(target, exc) from None
    tmp = Path(tmp_name)
    try:
        yield tmp
        try:
            os.replace(tmp, target)
        except OSError as exc:
            raise _as_output_error(target, exc) from None
    finally:
        if tmp.exists():
            tmp.unlink()


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file + ``os.replace``)."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


# --- directories written as a unit --------------------------------------------------------
def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove_stale_siblings(target: Path) -> None:
    """Delete temporaries of ``target`` left by a kinesym process that no longer runs."""
    pattern = re.compile(re.escape(f".{target.name}{_TMP_MARK}") + r"(\d+)-")
    with contextlib.suppress(OSError):
        for entry in target.parent.iterdir():
            m = pattern.match(entry.name)
            if m and not _pid_alive(int(m.group(1))):
                shutil.rmtree(entry, ignore_errors=True) if entry.is_dir() else entry.unlink(missing_ok=True)


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two existing paths (Linux ``renameat2(RENAME_EXCHANGE)``); False if unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    rc = renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange)
    return rc == 0


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold SIGINT/SIGTERM back for the few system calls of a swap (main thread only)."""
    blockable = threading.current_thread() is threading.main_thread() and hasattr(signal, "pthread_sigmask")
    if blockable:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        if blockable:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


#: File that marks a directory written by :func:`atomic_directory` (so it may be replaced whole).
DIR_MARKER = ".kinesym-dir"


def _check_replaceable(target: Path, new: Path, owned: frozenset[str]) -> None:
    """Refuse to replace a directory that holds files the new one lacks, unless kinesym wrote it."""
    if not target.is_dir() or (target / DIR_MARKER).exists():
        return
    lost = sorted({e.name for e in target.iterdir()} - {e.name for e in new.iterdir()} - owned)
    if lost:
        raise OutputError(f"refusing to replace {target}: it holds files kinesym did not write "
                          f"({', '.join(lost[:3])}{', ...' if len(lost) > 3 else ''}); "
                          "choose a new or empty directory")


@contextlib.contextmanager
def atomic_directory(path: str | os.PathLike[str], *, owned: Iterable[str] = ()) -> Iterator[Path]:
    """Write a directory as a unit: yield a sibling temporary directory, then swap it in.

    On success the temporary replaces ``path`` as a whole (an atomic exchange of the two
    names where the OS has one, else two renames with interrupts held back). On any
    exception, ``KeyboardInterrupt`` included, the temporary is removed and the old ``path``
    is left exactly as it was. Temporaries of crashed runs are removed on the next call.
    The new directory holds a marker file :data:`DIR_MARKER`; an existing directory without
    one is replaced only if it holds nothing the new one lacks (user files are never lost).

    Parameters
    ----------
    path : path-like
        The directory to (re)write. If it exists it must be a directory.
    owned : iterable of str, optional
        Entry names the writer owns even when this run does not write them (stale outputs of
        an earlier run, such as a problem file that could not be grounded this time).

    Raises
    ------
    OutputError
        If ``path`` exists and is not a directory, or its parent is not writable, or it holds
        files that kinesym did not write.
    """
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise OutputError(f"cannot write directory {target}: a file of that name exists")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        _remove_stale_siblings(target)
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}{_TMP_MARK}{os.getpid()}-", dir=target.parent))
        os.chmod(tmp, 0o777 & ~current_umask())  # mkdtemp creates 0700
    except OSError as exc:
        raise _as_output_error(target, exc) from None
    try:
        yield tmp
        (tmp / DIR_MARKER).write_text("written by kinesym as a unit; rewriting replaces it whole\n")
        os.chmod(tmp / DIR_MARKER, file_mode())
        _check_replaceable(target, tmp, frozenset(owned))
        with _signals_deferred():
            if not target.exists():
                os.rename(tmp, target)
            elif not _exchange(tmp, target):
                old = tmp.with_name(tmp.name + "-old")
                os.rename(target, old)
                os.rename(tmp, target)
                tmp = old
    except OSError as exc:
        raise _as_output_error(target, exc) from None
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
