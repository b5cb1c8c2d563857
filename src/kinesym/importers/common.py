"""What every importer shares: the object state's 9-D layout, time checks, alignment."""

from __future__ import annotations

import numpy as np

from kinesym.errors import RecordingError

#: How k recorded object numbers fill the paper's 9-D object state (centroid, grasp point 1,
#: grasp point 2; eq. 4): a point is the centroid and both grasp points; two points are the
#: grasp points, their midpoint the centroid; nine are the full state.
OBJECT_LAYOUTS = {3: "centroid (grasp points = centroid)", 6: "grasp points (centroid = midpoint)", 9: "full state"}


def object_state9(values: np.ndarray, where: str) -> np.ndarray:
    """Map recorded object values (..., k) with k in {3, 6, 9} to the 9-D object state (..., 9).

    Raises
    ------
    RecordingError
        If k is another size or a value is not finite.
    """
    values = np.asarray(values, dtype=float)
    k = values.shape[-1]
    if k not in OBJECT_LAYOUTS:
        raise RecordingError(f"{where}: the object has {k} numbers; expected 3 (a point), 6 (two grasp points) "
                             "or 9 (centroid + two grasp points)")
    if not np.all(np.isfinite(values)):
        raise RecordingError(f"{where}: the object values are not all finite")
    if k == 3:
        return np.concatenate([values, values, values], axis=-1)
    if k == 6:
        return np.concatenate([0.5 * (values[..., :3] + values[..., 3:]), values], axis=-1)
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
