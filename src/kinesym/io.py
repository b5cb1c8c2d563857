"""Versioned, pickle-free model and data files, written atomically.

Two containers:

* ``.npz`` — named numpy arrays plus a JSON metadata header. Each file carries the
  format tag ``"kinesym"``, a *kind* (``"promp"``, ``"demonstrations"``, ``"option-data"``,
  ...) and an integer format version. Loading uses ``allow_pickle=False`` and turns every
  failure — missing, truncated, foreign, pickled, other kind, other version — into a
  :class:`~kinesym.errors.ModelFileError`.
* ``.json`` — a JSON object with the same ``format``/``kind``/``version`` keys.

Writes go to a temporary file in the target's directory and are moved into place with
:func:`os.replace`, so a crash never leaves a half-written file under the real name.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import tempfile
import zipfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from kinesym.errors import ModelFileError

FORMAT_TAG = "kinesym"
_HEADER = "__kinesym__"


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; move it onto ``path`` if the block succeeds.

    Use for writers that want a file name (``fig.savefig(tmp)``, ``np.savetxt(tmp, ...)``).
    The temporary keeps ``path``'s suffix so format sniffing by extension still works.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=target.suffix, dir=target.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            tmp.unlink()


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file + ``os.replace``)."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot write {type(obj).__name__} to JSON")


def to_json(obj: Any, *, indent: int | None = 2) -> str:
    """Serialize ``obj`` to JSON, converting numpy arrays and scalars to plain lists/numbers."""
    return json.dumps(obj, indent=indent, default=_json_default, allow_nan=False)


def save_npz(
    path: str | os.PathLike[str],
    kind: str,
    arrays: Mapping[str, np.ndarray],
    meta: Mapping[str, Any] | None = None,
    *,
    version: int = 1,
) -> Path:
    """Save named arrays and JSON metadata as a versioned ``.npz`` file, atomically.

    Parameters
    ----------
    path : path-like
        Target file; ``.npz`` is *not* appended automatically.
    kind : str
        What the file holds, checked on load (e.g. ``"promp"``).
    arrays : mapping of str to array
        Numeric (non-object) arrays; names must not start with ``__``.
    meta : mapping, optional
        JSON-serializable metadata.
    version : int
        Format version of this kind, checked on load.

    Returns
    -------
    Path
        The written path.
    """
    header = {"format": FORMAT_TAG, "kind": kind, "version": int(version), "meta": dict(meta or {})}
    payload: dict[str, np.ndarray] = {}
    for name, value in arrays.items():
        if name.startswith("__"):
            raise ValueError(f"array name {name!r} is reserved")
        arr = np.asarray(value)
        if arr.dtype == object:
            raise ValueError(f"array {name!r} has dtype object; kinesym files never hold pickles")
        payload[name] = arr
    payload[_HEADER] = np.array(to_json(header, indent=None))
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **payload)
    atomic_write_bytes(path, buffer.getvalue())
    return Path(path)


def load_npz(
    path: str | os.PathLike[str], kind: str, *, versions: tuple[int, ...] = (1,)
) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Load a file written by :func:`save_npz`, checking tag, kind and version.

    Returns
    -------
    arrays : dict of str to ndarray
    meta : dict

    Raises
    ------
    ModelFileError
        If the file is missing, unreadable, truncated, not a kinesym file, pickled,
        of another kind, or of an unsupported version.
    """
    p = Path(path)
    if not p.is_file():
        raise ModelFileError(f"{p}: no such file")
    with open(p, "rb") as fh:
        magic = fh.read(4)
    if magic[:1] == b"\x80":
        raise ModelFileError(f"{p}: is a pickle, which kinesym never loads")
    if magic != b"PK\x03\x04":
        raise ModelFileError(f"{p}: not an .npz file")
    try:
        with np.load(p, allow_pickle=False) as data:
            names = list(data.files)
            if _HEADER not in names:
                raise ModelFileError(f"{p}: not a kinesym file (no format header)")
            header = json.loads(str(data[_HEADER][()]))
            arrays = {name: data[name] for name in names if name != _HEADER}
    except ModelFileError:
        raise
    except ValueError as exc:
        if "pickle" in str(exc).lower():
            raise ModelFileError(f"{p}: holds pickled objects, which kinesym never loads") from None
        raise ModelFileError(f"{p}: unreadable ({exc})") from None
    except (OSError, EOFError, zipfile.BadZipFile, json.JSONDecodeError, KeyError) as exc:
        raise ModelFileError(f"{p}: truncated or not an .npz file ({type(exc).__name__})") from None
    _check_header(p, header, kind, versions)
    return arrays, dict(header.get("meta") or {})


def _check_header(p: Path, header: Any, kind: str, versions: tuple[int, ...]) -> None:
    if not isinstance(header, dict) or header.get("format") != FORMAT_TAG:
        raise ModelFileError(f"{p}: not a kinesym file")
    if header.get("kind") != kind:
        raise ModelFileError(f"{p}: holds a {header.get('kind')!r}, expected a {kind!r}")
    if header.get("version") not in versions:
        raise ModelFileError(
            f"{p}: {kind} format version {header.get('version')!r} is not supported "
            f"(this kinesym reads {', '.join(map(str, versions))})"
        )


def save_json(
    path: str | os.PathLike[str], kind: str, payload: Mapping[str, Any], *, version: int = 1
) -> Path:
    """Save a JSON object tagged with format, kind and version, atomically."""
    doc = {"format": FORMAT_TAG, "kind": kind, "version": int(version), **dict(payload)}
    atomic_write_text(path, to_json(doc) + "\n")
    return Path(path)


def load_json(
    path: str | os.PathLike[str], kind: str, *, versions: tuple[int, ...] = (1,)
) -> dict[str, Any]:
    """Load a JSON file written by :func:`save_json`, checking tag, kind and version."""
    p = Path(path)
    if not p.is_file():
        raise ModelFileError(f"{p}: no such file")
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ModelFileError(f"{p}: truncated or not JSON ({type(exc).__name__})") from None
    _check_header(p, doc, kind, versions)
    return {k: v for k, v in doc.items() if k not in ("format", "kind", "version")}
