"""What every importer shares: object value checks, time checks, alignment."""

from __future__ import annotations

import numpy as np

from kinesym.errors import RecordingError


def object_values(values: np.ndarray, where: str) -> np.ndarray:
    """Recorded object (context) values (..., k), k >= 1, as float; every value must be finite.

    Raises
    ------
    RecordingError
        If there are no values or a value is not finite.
    """
    values = np.asarray(values, dtype=float)
    if values.ndim == 0 or values.shape[-1] == 0:
        raise RecordingError(f"{where}: the object has no numbers")
    if not np.all(np.isfinite(values)):
        raise RecordingError(f"{where}: the object values are not all finite")
    return values


def check_increasing(t: np.ndarray, where: str) -> None:
    """Raise RecordingError unless ``t`` (n,) is strictly increasing (names the first offending index)."""
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise RecordingError(f"{where}: time stamps are not strictly increasing at sample {i} "
                             f"({t[i - 1]!r} then {t[i]!r}); sort the recording or drop duplicates")


def object_at(t_obj: np.ndarray, values: np.ndarray, t_query: np.ndarray, *, series: bool) -> tuple[np.ndarray, float]:
    """The object state at the demonstration's start, or as a series at the joint times.

    Parameters
    ----------
    t_obj : ndarray, shape (M,)
        Object sample times (same clock as ``t_query``), strictly increasing.
    values : ndarray, shape (M, d)
    t_query : ndarray, shape (T,)
        Joint sample times; ``t_query[0]`` is the start of the demonstration.
    series : bool
        False: the latest sample at or before the start (else the first one), shape (d,).
        True: linear interpolation at every ``t_query`` (held constant outside the samples), (T, d).

    Returns
    -------
    (state, offset_s)
        ``offset_s`` is the chosen sample's time minus the start (0 for a series).
    """
    if series:
        if t_obj.size == 1:
            return np.broadcast_to(values[0], (t_query.size, values.shape[1])).copy(), 0.0
        return np.column_stack([np.interp(t_query, t_obj, values[:, j]) for j in range(values.shape[1])]), 0.0
    i = max(int(np.searchsorted(t_obj, t_query[0], side="right")) - 1, 0)
    return values[i].copy(), float(t_obj[i] - t_query[0])
