"""Demonstrations recorded outside kinesym: CSV files and ROS bags → the demonstrations file.

One file (or bag) is one demonstration. :func:`import_demonstrations` reads several, checks
they agree on their channels (names of the context and trajectory dims), and the result goes to
:func:`kinesym.promp.save_demonstrations` (what ``kinesym promp fit`` reads).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence

from kinesym.errors import InvalidParameterError, RecordingError
from kinesym.importers.arguments import check_path
from kinesym.importers.bagwrite import BAG_FORMATS, write_demo_bag
from kinesym.importers.csv import import_csv
from kinesym.importers.rosbag import import_bag, is_bag
from kinesym.types import Demonstration
from kinesym.validate.params import check_keywords

__all__ = ["BAG_FORMATS", "import_bag", "import_csv", "import_demonstrations", "is_bag", "write_demo_bag"]


def import_demonstrations(
    paths: Sequence[str | os.PathLike[str]],
    *,
    csv_options: dict | None = None,
    bag_options: dict | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[Demonstration]:
    """Import each path (a ``.csv`` or a ROS bag) as one demonstration.

    Parameters
    ----------
    csv_options, bag_options : dict, optional
        Keyword arguments of :func:`import_csv` / :func:`import_bag`.
    progress : callable, optional
        Called as ``progress(done, total)`` after each file.

    Raises
    ------
    RecordingError
        If a path is neither, or the demonstrations disagree on their channel names
        (context and trajectory dims).
    """
    if isinstance(paths, str | bytes | os.PathLike) or not isinstance(paths, Sequence):
        raise InvalidParameterError(f"paths must be a list of paths, got {type(paths).__name__} {paths!r}"[:200])
    if not paths:
        raise RecordingError("no recordings given")
    for name, options in (("csv_options", csv_options), ("bag_options", bag_options)):
        if options is not None and not isinstance(options, dict):
            raise InvalidParameterError(f"{name} must be a dict of keyword arguments, got {type(options).__name__}")
    demos: list[Demonstration] = []
    for i, raw in enumerate(paths):
        path = check_path(raw, f"paths[{i}]")
        if path.suffix.lower() == ".csv":
            demo = import_csv(path, **check_keywords(import_csv, csv_options or {}, where="csv_options"))
        elif is_bag(path):
            demo = import_bag(path, **check_keywords(import_bag, bag_options or {}, where="bag_options"))
        else:
            raise RecordingError(f"{str(path)!r}: not a .csv file or a ROS bag (.bag, .db3, .mcap, bag directory)")
        if demos and demo.dim_names != demos[0].dim_names:
            raise RecordingError(f"{str(path)!r} has channels {list(demo.dim_names)}, "
                                 f"{demos[0].meta['source']!r} has {list(demos[0].dim_names)}")
        demos.append(demo)
        if progress:
            progress(i + 1, len(paths))
    return demos
