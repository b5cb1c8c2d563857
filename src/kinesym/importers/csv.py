"""One CSV file with a header → one :class:`~kinesym.types.Demonstration`.

Columns are chosen by name or shell-style glob (``q*``, ``panda_joint[1-7]``): each pattern
adds its matches in file order, in the order the patterns are given. The time column (seconds,
times ``time_scale``) must be strictly increasing; ``t`` is taken relative to its first value.
Object columns (any number k >= 1) are the demonstration's k context dims, named by their
columns: their values on the first row, or on every row with ``object_series``. The other
chosen columns are its trajectory dims, named by their columns too. The delimiter (comma,
semicolon, tab) is detected from the header line.
"""

from __future__ import annotations

import csv as _csv
import fnmatch
import io
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from kinesym.errors import RecordingError
from kinesym.importers.arguments import check_csv_arguments
from kinesym.importers.common import check_increasing, object_values
from kinesym.types import Demonstration

#: Time column names tried when none is given.
TIME_COLUMNS = ("t", "time", "time_s", "timestamp", "stamp")


def select_columns(header: Sequence[str], patterns: Sequence[str], where: str, what: str) -> list[str]:
    """Columns of ``header`` matching ``patterns`` (names or globs), in pattern order, no repeats.

    Raises
    ------
    RecordingError
        If a pattern matches no column (the message lists the columns there are).
    """
    chosen: list[str] = []
    for pattern in patterns:
        hits = [c for c in header if fnmatch.fnmatchcase(c, pattern)]
        if not hits:
            raise RecordingError(f"{where}: {what} {pattern!r} matches no column (columns: {', '.join(header)})")
        chosen.extend(c for c in hits if c not in chosen)
    return chosen


def _read(path: Path) -> tuple[list[str], np.ndarray]:
    """(header, values (rows, columns) float) of a CSV file."""
    from kinesym.safe_open import MAX_TABLE_BYTES, read_text

    text = read_text(path, limit=MAX_TABLE_BYTES, what="CSV recording", error=RecordingError, encoding="utf-8-sig")
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise RecordingError(f"CSV {str(path)!r} is empty (a header line is needed)")
    delimiter = max(",;\t", key=lines[0].count)
    try:
        rows = [r for r in _csv.reader(io.StringIO(text), delimiter=delimiter) if any(cell.strip() for cell in r)]
    except _csv.Error as exc:  # a field longer than csv.field_size_limit(), a NUL byte, ...
        raise RecordingError(f"CSV {str(path)!r} cannot be parsed: {exc}") from None
    header = [h.strip() for h in rows[0]]
    if len(set(header)) != len(header):
        raise RecordingError(f"CSV {str(path)!r}: repeated column names in the header")
    body = rows[1:]
    if len(body) < 2:
        raise RecordingError(f"CSV {str(path)!r}: {len(body)} data rows; a demonstration needs at least 2")
    values = np.empty((len(body), len(header)))
    for i, row in enumerate(body):
        if len(row) != len(header):
            raise RecordingError(f"CSV {str(path)!r}, line {i + 2}: {len(row)} fields, the header has {len(header)}")
        try:
            values[i] = [float(cell) for cell in row]
        except ValueError:
            bad = next(c for c, cell in zip(header, row, strict=True) if not _is_number(cell))
            raise RecordingError(f"CSV {str(path)!r}, line {i + 2}, column {bad!r}: not a number") from None
    return header, values


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def import_csv(
    path: str | os.PathLike[str],
    *,
    time_column: str | None = None,
    joint_columns: Sequence[str] | None = None,
    object_columns: Sequence[str] | None = None,
    object_series: bool = False,
    time_scale: float = 1.0,
) -> Demonstration:
    """Read one demonstration from a CSV file (module docstring: selection, time, object).

    Parameters
    ----------
    time_column : str, optional
        Default: the first of :data:`TIME_COLUMNS` in the header.
    joint_columns : sequence of str, optional
        Names or globs; default every column that is neither time nor object.
    object_columns : sequence of str, optional
        Names or globs of the context columns; without them the demonstration has no context.
    time_scale : float
        Seconds per time unit (1e-9 for nanosecond stamps).

    Raises
    ------
    RecordingError
        Naming the file (and line/column): missing, empty, ragged or non-numeric, a pattern
        that matches nothing, non-finite joints or object values, unsorted times.
    """
    check_csv_arguments(path, time_column, joint_columns, object_columns, object_series, time_scale)
    path = Path(path)
    where = f"CSV {str(path)!r}"
    header, values = _read(path)
    if time_column is None:
        time_column = next((c for c in TIME_COLUMNS if c in header), None)
        if time_column is None:
            raise RecordingError(f"{where}: no time column (tried {', '.join(TIME_COLUMNS)}; use --time-column)")
    elif time_column not in header:
        raise RecordingError(f"{where}: no time column {time_column!r} (columns: {', '.join(header)})")
    if not time_scale > 0:
        raise RecordingError(f"{where}: the time scale must be positive, got {time_scale}")
    obj_cols = select_columns(header, object_columns, where, "object column") if object_columns else []
    if joint_columns:
        joint_cols = select_columns(header, joint_columns, where, "joint column")
    else:
        joint_cols = [c for c in header if c != time_column and c not in obj_cols]
    overlap = sorted(set(joint_cols) & ({time_column} | set(obj_cols)))
    if overlap:
        raise RecordingError(f"{where}: column(s) {', '.join(overlap)} selected both as joints and as time/object")
    if not joint_cols:
        raise RecordingError(f"{where}: no joint columns")
    col = {c: i for i, c in enumerate(header)}
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is reported below, not warned
        t = values[:, col[time_column]] * time_scale
    if not np.all(np.isfinite(t)):
        raise RecordingError(f"{where}: the time column {time_column!r} has non-finite values")
    check_increasing(t, where)
    joints = values[:, [col[c] for c in joint_cols]]
    if not np.all(np.isfinite(joints)):
        row = int(np.flatnonzero(~np.all(np.isfinite(joints), axis=1))[0])
        raise RecordingError(f"{where}, line {row + 2}: joint values are not finite")
    meta: dict[str, Any] = {"source": str(path), "format": "csv", "time_column": time_column,
                            "joint_names": joint_cols}
    state = np.zeros(0)
    if obj_cols:
        obj = object_values(values[:, [col[c] for c in obj_cols]], f"{where}, object columns {', '.join(obj_cols)}")
        state = obj if object_series else obj[0]
        meta.update(object_columns=obj_cols, object_series=bool(object_series))
    return Demonstration(t=t - t[0], object_state=state, joints=joints, meta=meta,
                         context_names=tuple(obj_cols), joint_names=tuple(joint_cols))
