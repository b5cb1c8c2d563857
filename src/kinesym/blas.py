"""One BLAS thread for small linear algebra, so a busy machine does not slow it twentyfold.

OpenBLAS splits even a 160 x 160 Cholesky across its threads; when the cores are taken by
other processes those threads spin and wait for each other, and a 0.1 ms call takes
milliseconds. :func:`small_blas` runs a function with every loaded BLAS library limited to
one thread (threadpoolctl) and restores the previous counts afterwards, so the caller's own
large products keep their threads. Nested calls switch only once.
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

_state = threading.local()
_libs: list[Any] | None = None
_lock = threading.Lock()


def _blas_libraries() -> list[Any]:
    """threadpoolctl controllers of the BLAS libraries loaded now (cached after the first call)."""
    global _libs
    if _libs is None:
        with _lock:
            if _libs is None:
                try:
                    from threadpoolctl import ThreadpoolController

                    _libs = list(ThreadpoolController().select(user_api="blas").lib_controllers)
                except Exception:  # no threadpoolctl or an unknown BLAS: leave threads alone
                    _libs = []
    return _libs


@contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Limit every BLAS library to one thread inside the block (re-entrant, per Python thread)."""
    if getattr(_state, "depth", 0):
        _state.depth += 1
        try:
            yield
        finally:
            _state.depth -= 1
        return
    saved = []
    for lib in _blas_libraries():
        n = lib.num_threads
        if n != 1:
            lib.set_num_threads(1)
            saved.append((lib, n))
    _state.depth = 1
    try:
        yield
    finally:
        _state.depth = 0
        for lib, n in saved:
            lib.set_num_threads(n)


def small_blas(fn: F) -> F:
    """Decorator: run ``fn`` under :func:`single_threaded_blas` (for matrices of a few hundred rows)."""

    @functools.wraps(fn)
    def wrapped(*args: Any, **kwargs: Any) -> Any:
        with single_threaded_blas():
            return fn(*args, **kwargs)

    return wrapped  # type: ignore[return-value]
