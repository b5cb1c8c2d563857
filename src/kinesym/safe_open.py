"""Bounded reads of input files: regular files only, at most a size limit, counted as read.

Every file kinesym reads goes through this module, so a path that is ``/dev/zero``, a FIFO,
a directory, a symlink to one of those, or a (sparse) file of gigabytes fails in
milliseconds with one line instead of hanging or filling the memory:

- :func:`read_bytes` / :func:`read_text` open the file non-blockingly (a FIFO does not
  wait for a writer), check the *open descriptor* with ``fstat`` (no race between check and
  open), refuse anything that is not a regular file or is larger than the limit, and count
  the bytes while reading (a file that grows while read is still cut at the limit);
- :func:`check_regular` does the same checks for readers that insist on a path of their own
  (OpenCV, Open3D, zip files, rosbags), just before they open it;
- :func:`open_regular` gives the checked, size-capped binary file object itself.

Limits (bytes) per kind of input are the ``MAX_*`` constants; every size is below what
could cost hundreds of megabytes to parse.
"""

from __future__ import annotations

import io
import os
import stat
from pathlib import Path
from typing import BinaryIO

from kinesym.errors import KinesymError, ModelFileError

#: JSON and YAML documents (models' JSON files, camera info, poses, plans, skills.json).
MAX_TEXT_BYTES = 32 << 20
#: Tables (CSV recordings, contour CSV).
MAX_TABLE_BYTES = 64 << 20
#: Images (colour, depth, masks) and point-cloud/mesh models.
MAX_IMAGE_BYTES = 256 << 20
#: One ``.npz`` container (its members' unpacked sizes are bounded separately).
MAX_NPZ_FILE_BYTES = 4 << 30
#: One ROS bag (file, or each file of a bag directory).
MAX_BAG_BYTES = 4 << 30
_CHUNK = 1 << 20


def _describe(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _check_stat(p: Path, st: os.stat_result, limit: int, what: str, error: type[KinesymError]) -> None:
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{p}: {what} is {_describe(st.st_mode)}, not a regular file")
    if st.st_size > limit:
        raise error(f"{p}: {what} of {st.st_size} bytes is larger than the {_human(limit)} accepted")


def _human(n: int) -> str:
    for unit, shift in (("GiB", 30), ("MiB", 20), ("KiB", 10)):
        if n >= 1 << shift:
            return f"{n / (1 << shift):g} {unit}"
    return f"{n} bytes"


def _as_path(path: object, what: str, error: type[KinesymError]) -> Path:
    if isinstance(path, bool) or not isinstance(path, str | os.PathLike):
        raise error(f"{what} must be a path (str or os.PathLike), got {type(path).__name__} {path!r}"[:200])
    text = os.fspath(path)
    if isinstance(text, bytes):
        text = os.fsdecode(text)
    if not text or "\x00" in text:
        raise error(f"{what}: empty or invalid path {text!r}")
    return Path(text)


def check_regular(path: str | os.PathLike[str], *, limit: int, what: str = "file",
                  error: type[KinesymError] = ModelFileError) -> Path:
    """Raise ``error`` unless ``path`` (symlinks followed) is a regular file of at most ``limit`` bytes.

    For readers that open the path themselves; prefer :func:`read_bytes` where possible.

    Returns
    -------
    Path
    """
    p = _as_path(path, what, error)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise error(f"{p}: no such file") from None
    except OSError as exc:
        raise error(f"{p}: cannot read {what}: {exc.strerror or type(exc).__name__}") from None
    _check_stat(p, st, limit, what, error)
    return p


class _Capped(io.RawIOBase):
    """A read-only file that raises once more than ``limit`` bytes have been read from it."""

    def __init__(self, fd: int, p: Path, limit: int, what: str, error: type[KinesymError]) -> None:
        self._fh = os.fdopen(fd, "rb", buffering=0)
        self._p, self._limit, self._what, self._error, self._read = p, limit, what, error, 0

    def readable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def seek(self, offset: int, whence: int = 0) -> int:
        return self._fh.seek(offset, whence)

    def tell(self) -> int:
        return self._fh.tell()

    def readinto(self, b) -> int:  # type: ignore[override]
        n = self._fh.readinto(b) or 0
        self._read += n
        if self._fh.tell() > self._limit or self._read > 4 * self._limit:
            raise self._error(f"{self._p}: {self._what} grew past the {_human(self._limit)} accepted while read")
        return n

    def close(self) -> None:
        self._fh.close()
        super().close()


def open_regular(path: str | os.PathLike[str], *, limit: int, what: str = "file",
                 error: type[KinesymError] = ModelFileError) -> BinaryIO:
    """Open ``path`` for binary reading after checking it is a regular file of at most ``limit`` bytes.

    The check is on the open descriptor (``fstat``), the open does not block on a FIFO, and
    reads past ``limit`` raise ``error``. Use as a context manager.
    """
    p = _as_path(path, what, error)
    try:
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise error(f"{p}: no such file") from None
    except IsADirectoryError:
        raise error(f"{p}: {what} is a directory, not a regular file") from None
    except OSError as exc:
        raise error(f"{p}: cannot read {what}: {exc.strerror or type(exc).__name__}") from None
    try:
        _check_stat(p, os.fstat(fd), limit, what, error)
        os.set_blocking(fd, True)
        return io.BufferedReader(_Capped(fd, p, limit, what, error))  # type: ignore[return-value]
    except BaseException:
        os.close(fd)
        raise


def read_bytes(path: str | os.PathLike[str], *, limit: int, what: str = "file",
               error: type[KinesymError] = ModelFileError) -> bytes:
    """The contents of regular file ``path``, refusing more than ``limit`` bytes (see module docstring)."""
    with open_regular(path, limit=limit, what=what, error=error) as fh:
        chunks, total = [], 0
        while True:
            try:
                chunk = fh.read(_CHUNK)
            except OSError as exc:
                raise error(f"{Path(path)}: cannot read {what}: {exc.strerror or type(exc).__name__}") from None
            if not chunk:
                return b"".join(chunks)
            total += len(chunk)
            chunks.append(chunk)


def read_text(path: str | os.PathLike[str], *, limit: int = MAX_TEXT_BYTES, what: str = "file",
              error: type[KinesymError] = ModelFileError, encoding: str = "utf-8",
              errors: str = "strict") -> str:
    """The text of regular file ``path`` (at most ``limit`` bytes), decoded; a bad encoding raises ``error``."""
    data = read_bytes(path, limit=limit, what=what, error=error)
    try:
        return data.decode(encoding, errors)
    except UnicodeDecodeError as exc:
        raise error(f"{Path(path)}: {what} is not {encoding} text (byte {exc.start})") from None
