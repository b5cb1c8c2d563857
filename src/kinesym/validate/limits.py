"""Resource limits checked before allocating: a clear error instead of a MemoryError.

Sizes come from users (``--samples``, ``n_basis``, image files); each is checked against a
sane ceiling here, and every large allocation against :data:`LIMITS.max_bytes` (half the
machine's memory, at most 16 GiB).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinesym.errors import InvalidParameterError, KinesymError


def _half_memory() -> int:
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        total = 8 << 30
    return int(min(total // 2, 16 << 30))


@dataclass(frozen=True)
class Limits:
    """Ceilings on user-given sizes.

    Attributes
    ----------
    max_bytes : int
        One allocation (bytes).
    max_basis : int
        ProMP basis functions per DOF.
    max_samples : int
        Option executions in one data set.
    max_steps : int
        Rows of one trajectory or demonstration.
    max_pixels : int
        Pixels of one image (64 Mpx).
    max_kernel : int
        Side of an image-processing kernel (pixels).
    max_demos : int
        Demonstrations one skill may ask to be taught (each is seconds of physics).
    """

    max_bytes: int = _half_memory()
    max_basis: int = 1000
    max_samples: int = 10_000_000
    max_steps: int = 10_000_000
    max_pixels: int = 64_000_000
    max_kernel: int = 1001
    max_demos: int = 200


LIMITS = Limits()


def check_count(name: str, value: Any, *, lo: int = 1, hi: int | None = None,
                error: type[KinesymError] = InvalidParameterError) -> int:
    """``value`` as an int in ``lo..hi``; bools, floats and strings are refused."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise error(f"{name} must be an integer, got {type(value).__name__} {value!r}"[:200])
    v = int(value)
    if v < lo or (hi is not None and v > hi):
        raise error(f"{name} must be in {lo}..{hi if hi is not None else 'inf'}, got {v}")
    return v


def check_allocation(what: str, shape: tuple[int, ...], dtype: Any = np.float64, *,
                     error: type[KinesymError] = InvalidParameterError) -> None:
    """Refuse an array of ``shape`` and ``dtype`` larger than ``LIMITS.max_bytes``."""
    n_bytes = int(np.prod([int(s) for s in shape], dtype=object)) * np.dtype(dtype).itemsize
    if n_bytes > LIMITS.max_bytes:
        raise error(f"{what} would need {n_bytes / 2**30:.3g} GiB (shape {tuple(shape)}); "
                    f"the limit is {LIMITS.max_bytes / 2**30:.3g} GiB")
