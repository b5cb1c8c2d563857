"""Silencing C-level writes of native libraries (PyBullet, Open3D's RPly, OpenCV) to a standard
stream: stdout must stay machine-readable for ``--json``, and stderr carries exactly one line
for a bad-input error."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator

_STANDARD_FD = {"stdout": 1, "stderr": 2}


@contextlib.contextmanager
def quiet_fd(stream: str = "stdout") -> Iterator[None]:
    """Send the file descriptor of ``sys.stdout`` or ``sys.stderr`` to /dev/null for the block.

    Python-level exceptions raised inside still propagate (and print) after the descriptor is
    restored. When the Python stream has no descriptor of its own (captured by a test), the
    process's standard descriptor (1 or 2) is the one silenced, as native code writes there.
    """
    target = getattr(sys, stream)
    try:
        fd = target.fileno()
    except (AttributeError, OSError, ValueError):
        fd = _STANDARD_FD[stream]
    with contextlib.suppress(AttributeError, OSError, ValueError):
        target.flush()
    try:
        saved = os.dup(fd)
    except OSError:  # the descriptor is closed: nothing to silence
        yield
        return
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), fd)
            yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)
