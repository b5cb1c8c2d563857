"""Which output directories kinesym may write into: never one that holds the user's files.

A directory kinesym writes gets a manifest, :data:`DIR_MARKER` (JSON, kind
``"output-directory"``), listing every entry kinesym put there (relative POSIX paths,
sorted, so equal runs give equal bytes). kinesym writes into a directory only if it is

- absent, or empty, or
- holds a manifest and nothing that the manifest does not list;

otherwise :func:`check_owned` raises a one-line :class:`~kinesym.errors.OutputError` before any
work is done, unless the user passed ``--force`` (then kinesym's files are written next to
the user's, which are kept). A directory with a marker of the first format (plain text, no
list) owns the entry names its writer declares (``owned``).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from pathlib import Path

from kinesym.errors import KinesymError, OutputError
from kinesym.safe_open import read_text

#: The manifest of a directory kinesym wrote.
DIR_MARKER = ".kinesym-dir"
MANIFEST_KIND = "output-directory"
#: Entries listed at most (a directory with more is not one kinesym wrote).
MAX_ENTRIES = 200_000


def list_entries(directory: Path, *, limit: int = MAX_ENTRIES) -> list[str] | None:
    """Every file, directory and link under ``directory`` (relative POSIX paths, sorted; links
    not followed; the top-level marker excluded), or None if there are more than ``limit``."""
    found: list[str] = []
    for root, dirs, files in os.walk(directory, followlinks=False):
        rel = Path(root).relative_to(directory)
        for name in (*dirs, *files):
            path = (rel / name).as_posix()
            if path != DIR_MARKER:
                found.append(path)
                if len(found) > limit:
                    return None
    return sorted(found)


def manifest_text(entries: Iterable[str]) -> str:
    """The manifest listing ``entries`` (relative POSIX paths kinesym wrote), as JSON text."""
    from kinesym import __version__

    doc = {"format": "kinesym", "kind": MANIFEST_KIND, "version": 1, "writer": f"kinesym {__version__}",
           "note": "written by kinesym; it rewrites this directory only while it holds nothing else",
           "entries": sorted(set(entries))}
    return json.dumps(doc, indent=1) + "\n"


def read_manifest(directory: Path) -> set[str] | None:
    """The entries ``directory``'s manifest lists; None without a readable manifest of the current format."""
    marker = directory / DIR_MARKER
    if not marker.is_file():
        return None
    try:
        doc = json.loads(read_text(marker, what="directory manifest", error=OutputError))
    except (KinesymError, ValueError, RecursionError):
        return None
    entries = doc.get("entries") if isinstance(doc, dict) and doc.get("kind") == MANIFEST_KIND else None
    if not isinstance(entries, list) or not all(isinstance(e, str) for e in entries):
        return None
    return set(entries)


def _written_before_manifests(directory: Path, names: list[str], owned: set[str]) -> bool:
    """An output directory of an earlier kinesym (no manifest): only its writer's names, and a
    ``.npz``/``.json`` among them whose header says kinesym wrote it."""
    if not owned or not names or not set(names) <= owned:
        return False
    from kinesym.io import is_kinesym_file

    return any(is_kinesym_file(directory / n) for n in names if n.endswith((".json", ".npz")))


def foreign_entries(directory: Path, *, owned: Iterable[str] = ()) -> list[str]:
    """Entries of existing directory ``directory`` that kinesym did not write (sorted)."""
    marker = directory / DIR_MARKER
    listed = read_manifest(directory)
    if listed is None:
        if not marker.exists():  # not kinesym's, unless an earlier kinesym wrote it before manifests existed
            names = sorted(e.name for e in directory.iterdir())
            return [] if _written_before_manifests(directory, names, set(owned)) else names
        if marker.is_file() and marker.stat().st_size < 4096:  # first-format marker: the writer's names
            top = set(owned)
            return sorted(e.name for e in directory.iterdir() if e.name not in top and e.name != DIR_MARKER)
        return sorted(e.name for e in directory.iterdir())
    entries = list_entries(directory)
    if entries is None:
        return ["(more entries than kinesym ever writes)"]
    return [e for e in entries if e not in listed]


def check_owned(path: str | os.PathLike[str], *, force: bool = False, owned: Iterable[str] = (),
                option: str = "--out") -> list[str]:
    """Raise :class:`OutputError` unless kinesym may write directory ``path`` (see module docstring).

    Parameters
    ----------
    path : path-like
        The output directory (symlinks followed).
    force : bool
        The user's ``--force``: foreign entries are allowed (and returned).
    owned : iterable of str
        Top-level names the writer owns in directories of earlier kinesym versions (a
        first-format marker, or no manifest but a kinesym ``report.json``/model among them).

    Returns
    -------
    list of str
        The foreign entries (empty unless ``force``).
    """
    target = Path(os.path.realpath(path))
    if not target.exists():
        return []
    if not target.is_dir():
        raise OutputError(f"cannot write directory {option} {path}: a file of that name exists")
    foreign = foreign_entries(target, owned=owned)
    if foreign and not force:
        shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
        raise OutputError(f"refusing to write into {option} {path}: it holds files kinesym did not write "
                          f"({shown}); choose a new or empty directory, or pass --force")
    return foreign
