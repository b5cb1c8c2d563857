"""Atomic, umask-respecting writes of files and of whole directories.

Files: written to a temporary next to the target and moved into place with
:func:`os.replace`, so a crash never leaves a half-written file under the real name; the
file gets the mode a plain ``open`` would (``0666 & ~umask``; ``mkstemp`` alone gives 0600).
Directories: :func:`atomic_directory` writes a sibling temporary directory and swaps it in
whole. Both are re-exported by :mod:`kinesym.io`.
"""

from __future__ import annotations

import contextlib
import contextvars
import ctypes
import os
import re
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from kinesym.errors import OutputError
from kinesym.ownership import DIR_MARKER, check_owned, list_entries, manifest_text, read_manifest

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


def _follow(path: str | os.PathLike[str]) -> Path:
    """``path`` with a symlink at its end followed (kinesym writes through a link, never over it)."""
    target = Path(path)
    return Path(os.path.realpath(target)) if target.is_symlink() else target


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; move it onto ``path`` if the block succeeds.

    Use for writers that want a file name (``fig.savefig(tmp)``, ``np.savetxt(tmp, ...)``).
    The temporary keeps ``path``'s suffix so format sniffing by extension still works. On an
    exception (``KeyboardInterrupt`` and SIGTERM included) the temporary is removed and
    ``path`` is untouched; signals are held back while the temporary is created, moved or
    removed, so none is left at any moment. A symlink ``path`` is written through (its
    target is replaced, the link stays). An unwritable place raises
    :class:`~kinesym.errors.OutputError`.
    """
    target = _follow(path)
    tmp: Path | None = None
    try:
        with signals_deferred():
            try:
                target.parent.mkdir(parents=True, exist_ok=True)
                fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}{_TMP_MARK}", suffix=target.suffix,
                                                dir=target.parent)
                tmp = Path(tmp_name)
                os.fchmod(fd, file_mode())  # mkstemp creates 0600
                os.close(fd)
            except OSError as exc:
                raise _as_output_error(target, exc) from None
        yield tmp
        with signals_deferred():
            try:
                os.replace(tmp, target)
            except OSError as exc:
                raise _as_output_error(target, exc) from None
    finally:
        if tmp is not None:
            with signals_deferred():
                tmp.unlink(missing_ok=True)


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


#: Set by :func:`output_directory` with ``force``: directories written inside it may hold the user's files.
_FORCE: contextvars.ContextVar[bool] = contextvars.ContextVar("kinesym_force_output", default=False)
_DEFERRED_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold SIGINT/SIGTERM back for a few system calls, then deliver them (main thread only).

    The Python-level handlers are swapped for one that only records the signal (a blocked
    signal mask would not help: CPython runs handlers in the main thread whichever thread
    the kernel delivered to), so a temporary is never created, renamed or removed half-way.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    old: dict[int, Any] = {}
    for signum in _DEFERRED_SIGNALS:
        handler = signal.getsignal(signum)
        if handler is not None:  # None: installed outside Python, left alone
            old[signum] = handler
            signal.signal(signum, lambda n, _frame: pending.append(n))
    try:
        yield
    finally:
        for signum, handler in old.items():
            signal.signal(signum, handler)
        for signum in dict.fromkeys(pending):
            handler = old[signum]
            if callable(handler):
                handler(signum, None)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(signum)


def _write_manifest(directory: Path, entries: Iterable[str]) -> None:
    marker = directory / DIR_MARKER
    marker.write_text(manifest_text(entries))
    os.chmod(marker, file_mode())


def _drop_stale(directory: Path, stale: set[str]) -> None:
    """Remove entries an earlier kinesym run listed that this run did not write (deepest first)."""
    for rel in sorted(stale, key=lambda e: -e.count("/")):
        entry = directory / rel
        with contextlib.suppress(OSError):
            if entry.is_dir() and not entry.is_symlink():
                entry.rmdir()  # only if empty: a listed directory may now hold the user's files
            else:
                entry.unlink(missing_ok=True)


def _merge(src: Path, dst: Path) -> None:
    """Move ``src``'s entries into directory ``dst``, replacing same-named ones, keeping all others."""
    for entry in src.iterdir():
        there = dst / entry.name
        if entry.is_dir() and not entry.is_symlink() and there.is_dir() and not there.is_symlink():
            _merge(entry, there)
            continue
        if there.is_dir() and not there.is_symlink():
            shutil.rmtree(there)
        os.replace(entry, there)


@contextlib.contextmanager
def atomic_directory(path: str | os.PathLike[str], *, owned: Iterable[str] = (),
                     force: bool | None = None) -> Iterator[Path]:
    """Write a directory as a unit: yield a sibling temporary directory, then swap it in.

    On success the temporary replaces ``path`` as a whole (an atomic exchange of the two
    names where the OS has one, else two renames with signals held back). On any
    exception, ``KeyboardInterrupt`` included, the temporary is removed and the old ``path``
    is left exactly as it was. Temporaries of crashed runs are removed on the next call.
    The new directory holds the manifest :data:`DIR_MARKER` listing its entries; an existing
    ``path`` is replaced only if it is empty or holds nothing its manifest does not list
    (:func:`kinesym.ownership.check_owned`; checked before the block runs and again before
    the swap). With ``force`` the new entries are moved into ``path`` and the user's other
    files stay. A symlink ``path`` is followed: its target is written, the link stays.

    Parameters
    ----------
    path : path-like
        The directory to (re)write. If it exists it must be a directory.
    owned : iterable of str, optional
        Entry names a first-format marker's writer owns (stale outputs of earlier versions).
    force : bool, optional
        Write even though ``path`` holds files kinesym did not write (default: as the
        enclosing :func:`output_directory`, else False).

    Raises
    ------
    OutputError
        If ``path`` exists and is not a directory, or its parent is not writable, or it holds
        files that kinesym did not write (without ``force``).
    """
    force = _FORCE.get() if force is None else bool(force)
    owned = frozenset(owned)
    target = _follow(path)
    if target.exists() and not target.is_dir():
        raise OutputError(f"cannot write directory {target}: a file of that name exists")
    check_owned(target, force=force, owned=owned)
    tmp: Path | None = None
    try:
        with signals_deferred():
            try:
                target.parent.mkdir(parents=True, exist_ok=True)
                _remove_stale_siblings(target)
                tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}{_TMP_MARK}{os.getpid()}-", dir=target.parent))
                os.chmod(tmp, 0o777 & ~current_umask())  # mkdtemp creates 0700
            except OSError as exc:
                raise _as_output_error(target, exc) from None
        yield tmp
        with signals_deferred():
            try:
                foreign = check_owned(target, force=force, owned=owned)  # again: files may have appeared
                entries = list_entries(tmp) or []
                if foreign:
                    _drop_stale(target, (read_manifest(target) or set()) - set(entries))
                    _merge(tmp, target)
                    _write_manifest(target, set(entries))
                else:
                    _write_manifest(tmp, entries)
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
        if tmp is not None:
            with signals_deferred():
                if tmp.exists():
                    shutil.rmtree(tmp, ignore_errors=True)


def _clear(directory: Path, keep: frozenset[str] = frozenset()) -> None:
    for entry in directory.iterdir():
        if entry.name not in keep:
            shutil.rmtree(entry) if entry.is_dir() and not entry.is_symlink() else entry.unlink()


@contextlib.contextmanager
def output_directory(path: str | os.PathLike[str], *, force: bool = False,
                     owned: Iterable[str] = ()) -> Iterator[Path]:
    """An output directory that holds the whole result or what it held before, never a part.

    For commands that write many files over minutes (``kinesym demo``, ``collab``,
    ``handover``): the files are written under their final names (so paths recorded in
    reports and model files stay true), while the directory's earlier contents wait in a
    sibling temporary. If the block fails or is interrupted (Ctrl-C, SIGTERM), everything it
    wrote is removed and the earlier contents come back; on success the manifest is written
    and the earlier contents are dropped. The ownership rule of :mod:`kinesym.ownership`
    applies (checked before the block runs); with ``force`` the user's files stay in place
    and only the entries this run added are removed on failure. A symlink is followed.

    Yields
    ------
    Path
        The directory to write into (``path`` with a final symlink resolved).
    """
    target = _follow(path)
    foreign = set(check_owned(target, force=force, owned=owned))
    if foreign:
        foreign = set(list_entries(target) or []) - (read_manifest(target) or set())
    created = not target.exists()
    aside: Path | None = None
    before: frozenset[str] = frozenset()
    token = _FORCE.set(bool(force))
    try:
        with signals_deferred():
            try:
                if created:
                    target.mkdir(parents=True)
                elif force:
                    before = frozenset(e.name for e in target.iterdir())
                elif any(target.iterdir()):
                    _remove_stale_siblings(target)
                    aside = Path(tempfile.mkdtemp(prefix=f".{target.name}{_TMP_MARK}{os.getpid()}-",
                                                  dir=target.parent))
                    for entry in target.iterdir():
                        os.rename(entry, aside / entry.name)
            except OSError as exc:
                raise _as_output_error(target, exc) from None
        yield target
        with signals_deferred():
            _write_manifest(target, set(list_entries(target) or []) - foreign)
            if aside is not None:
                shutil.rmtree(aside, ignore_errors=True)
                aside = None
    except BaseException:
        with signals_deferred():
            with contextlib.suppress(OSError):
                if created:
                    shutil.rmtree(target)
                else:
                    _clear(target, keep=before)
                    if aside is not None:
                        for entry in aside.iterdir():
                            os.rename(entry, target / entry.name)
                        aside.rmdir()
                        aside = None
        raise
    finally:
        _FORCE.reset(token)
