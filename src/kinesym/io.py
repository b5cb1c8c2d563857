"""Versioned, pickle-free model and data files, written atomically and reproducibly.

Two containers:

* ``.npz`` — named numpy arrays plus a JSON metadata header. Each file carries the
  format tag ``"kinesym"``, a *kind* (``"promp"``, ``"demonstrations"``, ``"option-data"``,
  ...), an integer format version and the writer (``"kinesym 0.1.0"``). Loading never
  unpickles, checks every member's ``.npy`` header against its stored size *before*
  allocating (so a forged shape cannot ask for terabytes), and turns every failure —
  missing, truncated, foreign, pickled, other kind, other version — into a
  :class:`~kinesym.errors.ModelFileError`. What the arrays and metadata *mean* is checked
  by the loader's :class:`kinesym.validate.Schema`.
* ``.json`` — a JSON object with the same ``format``/``kind``/``version``/``writer`` keys.

Writes are atomic and get the umask's mode (:mod:`kinesym.atomic`, re-exported here:
``atomic_path``, ``atomic_write_text``, ``atomic_directory``, ...). ``.npz`` members carry a
fixed date, so identical arrays give byte-identical files.
"""

from __future__ import annotations

import io
import json
import os
import zipfile
import zlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from kinesym import __version__
from kinesym.atomic import (  # noqa: F401  (re-exported: kinesym.io is where writers look)
    DIR_MARKER,
    atomic_directory,
    atomic_path,
    atomic_write_bytes,
    atomic_write_text,
    current_umask,
    file_mode,
    output_directory,
    signals_deferred,
)
from kinesym.errors import KinesymError, ModelFileError
from kinesym.safe_open import (
    MAX_NPZ_FILE_BYTES,
    MAX_TEXT_BYTES,
    check_regular,
    open_regular,
    read_bytes,
    read_text,
)

FORMAT_TAG = "kinesym"
WRITER = f"kinesym {__version__}"
_HEADER = "__kinesym__"
#: Date stamped on every ``.npz`` member (the zip epoch): files depend only on their contents.
ZIP_DATE = (1980, 1, 1, 0, 0, 0)
#: Largest total uncompressed size of one ``.npz`` kinesym reads (bytes).
MAX_NPZ_BYTES = 4 << 30
#: Largest JSON file kinesym reads (bytes).
MAX_JSON_BYTES = MAX_TEXT_BYTES
_MAX_HEADER_BYTES = 1 << 20


# --- JSON ---------------------------------------------------------------------------------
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


# --- .npz ---------------------------------------------------------------------------------
def npz_bytes(arrays: Mapping[str, np.ndarray]) -> bytes:
    """A compressed ``.npz`` of ``arrays`` whose bytes depend only on names, dtypes and values.

    Same layout as :func:`numpy.savez_compressed`, but every member has the fixed date
    :data:`ZIP_DATE` and mode 0644, so two runs with equal arrays write equal files.
    """
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, arr in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            with zf.open(info, "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, np.asanyarray(arr), allow_pickle=False)
    return buffer.getvalue()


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
        JSON-serializable metadata (no wall-clock times: files must be reproducible).
    version : int
        Format version of this kind, checked on load.

    Returns
    -------
    Path
        The written path.
    """
    header = {"format": FORMAT_TAG, "kind": kind, "version": int(version), "writer": WRITER,
              "meta": dict(meta or {})}
    payload: dict[str, np.ndarray] = {}
    for name, value in arrays.items():
        if name.startswith("__"):
            raise ValueError(f"array name {name!r} is reserved")
        arr = np.asarray(value)
        if arr.dtype == object:
            raise ValueError(f"array {name!r} has dtype object; kinesym files never hold pickles")
        payload[name] = arr
    payload[_HEADER] = np.array(to_json(header, indent=None))
    atomic_write_bytes(path, npz_bytes(payload))
    return Path(path)


def _read_member(zf: zipfile.ZipFile, info: zipfile.ZipInfo, p: Path) -> np.ndarray:
    """One ``.npy`` member, after checking its header's size against the stored size."""
    with zf.open(info) as fh:
        version = np.lib.format.read_magic(fh)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(fh)
        elif version in ((2, 0), (3, 0)):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(fh)
        else:
            raise ModelFileError(f"{p}: array {info.filename!r} has unsupported .npy version {version}")
        if dtype.hasobject:
            raise ModelFileError(f"{p}: holds pickled objects, which kinesym never loads")
        n_bytes = int(np.prod(shape, dtype=object)) * dtype.itemsize
        if fh.tell() + n_bytes != info.file_size:
            raise ModelFileError(f"{p}: array {info.filename!r} claims shape {shape} but its data "
                                 f"has {info.file_size - fh.tell()} bytes, not {n_bytes}")
        buf = bytearray(n_bytes)
        if fh.readinto(buf) != n_bytes:
            raise ModelFileError(f"{p}: array {info.filename!r} is truncated")
    flat = np.frombuffer(buf, dtype=dtype)
    return flat.reshape(shape[::-1]).transpose() if fortran else flat.reshape(shape)


def load_npz(
    path: str | os.PathLike[str], kind: str, *, versions: tuple[int, ...] = (1,)
) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Load a file written by :func:`save_npz`, checking tag, kind, version and sizes.

    Returns
    -------
    arrays : dict of str to ndarray
    meta : dict

    Raises
    ------
    ModelFileError
        If the file is missing, unreadable, truncated, not a kinesym file, pickled,
        larger than :data:`MAX_NPZ_BYTES` unpacked, of another kind, or of an unsupported version.
    """
    p = Path(path)
    try:
        with open_regular(p, limit=MAX_NPZ_FILE_BYTES, what="npz file") as fh:
            magic = fh.read(4)
            if magic[:1] == b"\x80":
                raise ModelFileError(f"{p}: is a pickle, which kinesym never loads")
            if magic != b"PK\x03\x04":
                raise ModelFileError(f"{p}: not an .npz file")
            fh.seek(0)
            arrays, header = _read_npz(fh, p, kind, versions)
    except ModelFileError:
        raise
    except MemoryError:
        raise ModelFileError(f"{p}: too large to load") from None
    except ValueError as exc:
        if "pickle" in str(exc).lower():
            raise ModelFileError(f"{p}: holds pickled objects, which kinesym never loads") from None
        raise ModelFileError(f"{p}: unreadable ({exc})") from None
    except (OSError, EOFError, zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, json.JSONDecodeError,
            KeyError, NotImplementedError, RuntimeError, UnicodeDecodeError, OverflowError) as exc:
        raise ModelFileError(f"{p}: truncated or not an .npz file ({type(exc).__name__})") from None
    meta = header.get("meta")
    if meta is None:
        meta = {}
    if not isinstance(meta, dict):
        raise ModelFileError(f"{p}: field 'meta': must be a JSON object, got {type(meta).__name__}")
    return arrays, dict(meta)


def _read_npz(fh: Any, p: Path, kind: str, versions: tuple[int, ...]) -> tuple[dict[str, np.ndarray], dict]:
    """The members and header of the open ``.npz`` ``fh`` (see :func:`load_npz`)."""
    with zipfile.ZipFile(fh) as zf:
        members = [i for i in zf.infolist() if not i.is_dir()]
        names = [i.filename.removesuffix(".npy") for i in members]
        if _HEADER not in names:
            raise ModelFileError(f"{p}: not a kinesym file (no format header)")
        if len(set(names)) != len(names):
            raise ModelFileError(f"{p}: repeats an array name")
        if sum(i.file_size for i in members) > MAX_NPZ_BYTES:
            raise ModelFileError(f"{p}: unpacks to more than {MAX_NPZ_BYTES >> 30} GiB; refusing to load")
        header_info = members[names.index(_HEADER)]
        raw_header = _read_member(zf, header_info, p)
        if raw_header.shape != () or raw_header.dtype.kind != "U":
            raise ModelFileError(f"{p}: format header is not a JSON string")
        header = json.loads(str(raw_header[()]))
        _check_header(p, header, kind, versions)
        arrays = {n: _read_member(zf, i, p) for n, i in zip(names, members, strict=True) if n != _HEADER}
    return arrays, header


def _check_header(p: Path, header: Any, kind: str, versions: tuple[int, ...]) -> None:
    if not isinstance(header, dict) or header.get("format") != FORMAT_TAG:
        raise ModelFileError(f"{p}: not a kinesym file")
    if header.get("kind") != kind:
        raise ModelFileError(f"{p}: holds a {header.get('kind')!r}, expected a {kind!r}")
    version = header.get("version")
    if isinstance(version, bool) or not isinstance(version, int) or version not in versions:
        raise ModelFileError(
            f"{p}: {kind} format version {version!r} is not supported "
            f"(this kinesym reads {', '.join(map(str, versions))})"
        )
    writer = header.get("writer", WRITER)
    if not isinstance(writer, str):
        raise ModelFileError(f"{p}: field 'writer': must be a string, got {type(writer).__name__}")


def _header(path: str | os.PathLike[str]) -> dict[str, Any] | None:
    """The header of a kinesym ``.npz`` or ``.json`` file (None if absent/unreadable), unvalidated."""
    p = Path(path)
    try:
        if p.suffix == ".npz":
            check_regular(p, limit=MAX_NPZ_FILE_BYTES, what="npz file")
            with zipfile.ZipFile(p) as zf:
                info = zf.getinfo(f"{_HEADER}.npy")
                if info.file_size > _MAX_HEADER_BYTES:
                    return None
                with zf.open(info) as fh:
                    header = json.loads(str(np.lib.format.read_array(fh, allow_pickle=False)[()]))
        else:
            header = json.loads(read_text(p, limit=MAX_JSON_BYTES, what="JSON file"))
    except (KinesymError, OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError, UnicodeDecodeError,
            RecursionError, zlib.error, NotImplementedError):
        return None
    return header if isinstance(header, dict) else None


def _header_field(path: str | os.PathLike[str], key: str) -> str | None:
    """A string field of a kinesym ``.npz`` or ``.json`` header (None if absent/unreadable)."""
    header = _header(path)
    value = header.get(key) if header is not None else None
    return value if isinstance(value, str) else None


def is_kinesym_file(path: str | os.PathLike[str]) -> bool:
    """True if ``path`` is an ``.npz``/``.json`` file whose header says kinesym wrote it."""
    header = _header(path)
    return header is not None and header.get("format") == FORMAT_TAG


def file_writer(path: str | os.PathLike[str]) -> str | None:
    """The ``writer`` recorded in a kinesym ``.npz`` or ``.json`` header (None if absent/unreadable)."""
    return _header_field(path, "writer")


def file_kind(path: str | os.PathLike[str]) -> str | None:
    """The ``kind`` of a kinesym ``.npz`` or ``.json`` file (None if absent/unreadable), unvalidated.

    For dispatching between loaders; the chosen loader still checks everything.
    """
    return _header_field(path, "kind")


def save_json(
    path: str | os.PathLike[str], kind: str, payload: Mapping[str, Any], *, version: int = 1
) -> Path:
    """Save a JSON object tagged with format, kind, version and writer, atomically."""
    doc = {"format": FORMAT_TAG, "kind": kind, "version": int(version), "writer": WRITER, **dict(payload)}
    atomic_write_text(path, to_json(doc) + "\n")
    return Path(path)




def load_json(
    path: str | os.PathLike[str], kind: str, *, versions: tuple[int, ...] = (1,)
) -> dict[str, Any]:
    """Load a JSON file written by :func:`save_json`, checking tag, kind and version."""
    p = Path(path)
    try:
        doc = json.loads(read_text(p, limit=MAX_JSON_BYTES, what="JSON file"), parse_constant=_reject_constant)
    except ModelFileError:
        raise
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError, ValueError) as exc:
        raise ModelFileError(f"{p}: truncated or not JSON ({type(exc).__name__})") from None
    _check_header(p, doc, kind, versions)
    return {k: v for k, v in doc.items() if k not in ("format", "kind", "version", "writer")}


def _reject_constant(name: str) -> Any:
    raise ValueError(f"non-standard JSON constant {name}")


# --- labels: what a file is within a collection (a skill library's members) ---------------
def file_label(path: str | os.PathLike[str]) -> dict[str, Any] | None:
    """The ``label`` object of a kinesym ``.npz`` header (None if absent or unreadable)."""
    header = _header(path)
    label = header.get("label") if header is not None else None
    return label if isinstance(label, dict) else None


def set_label(path: str | os.PathLike[str], label: Mapping[str, Any]) -> None:
    """Record ``label`` (JSON object) in the header of the kinesym ``.npz`` at ``path``, atomically.

    The label names what the file is within a collection (for a skill library: the skill's
    name, model class, DOF names, context layout), so a file moved or swapped to another
    place is recognized on load. Members other than the header are copied byte for byte.
    """
    p = Path(path)
    raw = read_bytes(p, limit=MAX_NPZ_FILE_BYTES, what="npz file")
    buffer = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(raw)) as src, zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == f"{_HEADER}.npy":
                header = json.loads(str(np.lib.format.read_array(io.BytesIO(data), allow_pickle=False)[()]))
                header["label"] = dict(label)
                member = io.BytesIO()
                np.lib.format.write_array(member, np.array(to_json(header, indent=None)), allow_pickle=False)
                data = member.getvalue()
            out = zipfile.ZipInfo(info.filename, date_time=ZIP_DATE)
            out.compress_type = zipfile.ZIP_DEFLATED
            out.external_attr = 0o644 << 16
            dst.writestr(out, data)
    atomic_write_bytes(p, buffer.getvalue())
