"""Silencing C-level writes of PyBullet to a standard stream (stdout must stay machine-readable
for ``--json``; stderr carries exactly one line for a bad-input error)."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator


@contextlib.contextmanager
def quiet_fd(stream: str = "stdout") -> Iterator[None]:
    """Send the file descriptor of ``sys.stdout`` or ``sys.stderr`` to /dev/null for the block.

    Python-level exceptions raised inside still propagate (and print) after the descriptor is
    restored. Without a real descriptor (e.g. a stream captured by a test) it does nothing.
    """
    target = getattr(sys, stream)
    try:
        fd = target.fileno()
    except (AttributeError, OSError, ValueError):
        yield
        return
    target.flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), fd)
            yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)
