"""Arguments of the importers checked at the boundary: a wrong type is an ``InvalidParameterError``
naming the argument, a bad recorded value a ``RecordingError`` naming the file, topic and joint."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from kinesym.errors import InvalidParameterError, RecordingError

#: Most joints (or columns) one selection may name.
MAX_NAMES = 1000


def check_path(path: Any, what: str = "path") -> Path:
    """``path`` as a Path; ints, None and empty strings are refused."""
    if isinstance(path, bool) or not isinstance(path, str | os.PathLike):
        raise InvalidParameterError(f"{what} must be a path (str or os.PathLike), got {type(path).__name__} "
                                    f"{path!r}"[:200])
    text = os.fspath(path)
    if not text or (isinstance(text, str) and "\x00" in text):
        raise InvalidParameterError(f"{what} must be a non-empty path, got {text!r}"[:200])
    return Path(text)


def check_names(value: Any, what: str) -> list[str] | None:
    """None, or a sequence of distinct non-empty strings (a bare string is refused: it is not a list)."""
    if value is None:
        return None
    if isinstance(value, str | bytes) or not isinstance(value, Sequence):
        raise InvalidParameterError(f"{what} must be a list of names, got {type(value).__name__} {value!r}"[:200])
    names = list(value)
    if not names or len(names) > MAX_NAMES:
        raise InvalidParameterError(f"{what} must name 1..{MAX_NAMES} entries, got {len(names)}")
    for i, name in enumerate(names):
        if not isinstance(name, str) or not name.strip():
            raise InvalidParameterError(f"{what}[{i}] must be a non-empty string, got {name!r}"[:200])
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise InvalidParameterError(f"{what} names {dup!r} twice")
    return names


def check_optional_str(value: Any, what: str) -> str | None:
    if value is not None and (not isinstance(value, str) or not value.strip()):
        raise InvalidParameterError(f"{what} must be a non-empty string or None, got {value!r}"[:200])
    return value


def check_time_scale(value: Any) -> float:
    """A finite, positive number of seconds per time unit (strings and bools refused)."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InvalidParameterError(f"time_scale must be a number, got {type(value).__name__} {value!r}"[:200])
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InvalidParameterError(f"time_scale must be a finite number > 0, got {value!r}")
    return v


def check_flag(value: Any, what: str) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise InvalidParameterError(f"{what} must be True or False, got {value!r}"[:200])
    return bool(value)


def check_csv_arguments(path: Any, time_column: Any, joint_columns: Any, object_columns: Any,
                        object_series: Any, time_scale: Any) -> None:
    """Types of :func:`kinesym.importers.import_csv`'s arguments."""
    check_path(path)
    check_optional_str(time_column, "time_column")
    check_names(joint_columns, "joint_columns")
    check_names(object_columns, "object_columns")
    check_flag(object_series, "object_series")
    check_time_scale(time_scale)


def check_bag_arguments(path: Any, joints_topic: Any, joint_names: Any, object_topic: Any,
                        object_series: Any) -> None:
    """Types of :func:`kinesym.importers.import_bag`'s arguments."""
    check_path(path)
    if check_optional_str(joints_topic, "joints_topic") is None:
        raise InvalidParameterError("joints_topic must be a topic name, got None")
    check_names(joint_names, "joint_names")
    check_optional_str(object_topic, "object_topic")
    check_flag(object_series, "object_series")


def check_joint_values(message_names: Sequence[tuple[str, ...]], names: Sequence[str], q: np.ndarray,
                       where: str) -> None:
    """Recorded joints must have distinct names and finite positions (else ``RecordingError``)."""
    for msg_names in dict.fromkeys(message_names):
        if len(set(msg_names)) != len(msg_names):
            dup = next(n for n in msg_names if msg_names.count(n) > 1)
            raise RecordingError(f"{where}: joint {dup!r} appears twice in one message")
    bad = ~np.isfinite(q)
    if bad.any():
        row, col = (int(i[0]) for i in np.nonzero(bad))
        raise RecordingError(f"{where}: joint {names[col]!r} has a non-finite position ({q[row, col]}) "
                             f"in kept message {row}")
