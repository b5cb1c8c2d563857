"""Linear interpolation of a whole sampled trajectory at one time (every column at once)."""

from __future__ import annotations

import numpy as np


def interp_rows(x: float, xp: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """``fp`` (n, d) sampled at increasing times ``xp`` (n,), linearly interpolated at ``x``: shape (d,).

    The same numbers as ``np.interp(x, xp, fp[:, i])`` for every column ``i`` (held at the ends,
    ``fp[j]`` exactly at ``x == xp[j]``, else ``slope (x − xp[j]) + fp[j]``), from one search
    instead of ``d``.
    """
    if x <= xp[0]:
        return fp[0].copy()
    if x >= xp[-1]:
        return fp[-1].copy()
    j = int(np.searchsorted(xp, x, side="right")) - 1
    if x == xp[j]:
        return fp[j].copy()
    return (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]) * (x - xp[j]) + fp[j]


__all__ = ["interp_rows"]
