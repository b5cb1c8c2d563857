"""Hostile versions of valid kinesym files: container damage, array damage, metadata damage.

A *mutation* is ``(name, expected, make)``: ``make(src, dst)`` writes a damaged copy of the
valid file ``src`` to ``dst``; ``expected`` is the error family loading it must raise
("container" -> ModelFileError, "content" -> the loader's schema error). Every mutation here
makes the file invalid, so "it loaded" is a failure too.
"""

from __future__ import annotations

import json
import pickle
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from kinesym.io import npz_bytes
from kinesym.validate import Anything, MapOf, Opt, Struct

HEADER = "__kinesym__"
#: (loader, mutation, passed) of every hostile case run in this session (summed up by conftest).
TALLY: list[tuple[str, str, bool]] = []
Mutation = tuple[str, str, Callable[[Path, Path], None]]


# --- raw access (bypassing validation) ------------------------------------------------------
def read_raw(path: Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Arrays and the parsed header of a kinesym ``.npz`` (no checks)."""
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files if k != HEADER}
        header = json.loads(str(data[HEADER][()]))
    return arrays, header


def write_raw(path: Path, arrays: dict[str, np.ndarray], header: Any) -> None:
    payload = {**arrays, HEADER: np.array(json.dumps(header))}
    path.write_bytes(npz_bytes(payload))


def _edit(fn: Callable[[dict[str, np.ndarray], dict[str, Any]], None]) -> Callable[[Path, Path], None]:
    """A mutation that edits the arrays/header in place and writes them back."""

    def make(src: Path, dst: Path) -> None:
        arrays, header = read_raw(src)
        fn(arrays, header)
        write_raw(dst, arrays, header)

    return make


def _bytes(fn: Callable[[bytes], bytes]) -> Callable[[Path, Path], None]:
    def make(src: Path, dst: Path) -> None:
        dst.write_bytes(fn(src.read_bytes()))

    return make


# --- container ------------------------------------------------------------------------------
def _flip(data: bytes) -> bytes:
    b = bytearray(data)
    mid = len(b) // 2
    for i in range(mid, min(mid + 64, len(b))):
        b[i] ^= 0x5A
    return bytes(b)


def _forged_shape(src: Path, dst: Path) -> None:
    """A member whose .npy header claims 10^12 elements but holds 8 bytes."""
    arrays, header = read_raw(src)
    buf = bytearray(npz_bytes({**arrays, HEADER: np.array(json.dumps(header))}))
    fake = np.lib.format.header_data_from_array_1_0(np.zeros(1))
    fake["shape"] = (10**12,)
    import io as _io

    head = _io.BytesIO()
    np.lib.format.write_array_header_1_0(head, fake)
    name = next(iter(arrays))
    with zipfile.ZipFile(dst, "w") as zf:
        with zipfile.ZipFile(_io.BytesIO(bytes(buf))) as original:
            for info in original.infolist():
                data = original.read(info)
                if info.filename == f"{name}.npy":
                    data = head.getvalue() + np.zeros(1).tobytes()
                zf.writestr(info.filename, data)


def _duplicate_member(src: Path, dst: Path) -> None:
    arrays, header = read_raw(src)
    write_raw(dst, arrays, header)
    name = next(iter(arrays))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with zipfile.ZipFile(dst, "a") as zf:
            zf.writestr(f"{name}.npy", b"\x93NUMPY")


def _pickled_member(src: Path, dst: Path) -> None:
    arrays, header = read_raw(src)
    name = next(iter(arrays))
    import io as _io

    buf = _io.BytesIO()
    np.savez(buf, **{**arrays, name: np.array([{"x": 1}], dtype=object), HEADER: np.array(json.dumps(header))})
    dst.write_bytes(buf.getvalue())


def _foreign(src: Path, dst: Path) -> None:
    arrays, _ = read_raw(src)
    with open(dst, "wb") as fh:
        np.savez(fh, **arrays)


def _header(value: Any) -> Callable[[Path, Path], None]:
    def make(src: Path, dst: Path) -> None:
        arrays, header = read_raw(src)
        payload = {**arrays, HEADER: np.array(value if isinstance(value, str) else json.dumps(value))}
        dst.write_bytes(npz_bytes(payload))

    return make


def _set_header(key: str, value: Any) -> Callable[[Path, Path], None]:
    def fn(arrays: dict, header: dict) -> None:
        header[key] = value

    return _edit(fn)


def container_mutations() -> list[Mutation]:
    """Damage any ``.npz`` can suffer; each must be a ModelFileError."""
    rng = np.random.default_rng(0)
    garbage = rng.integers(0, 256, 3000, dtype=np.uint8).tobytes()
    return [
        ("empty", "container", _bytes(lambda b: b"")),
        ("truncated", "container", _bytes(lambda b: b[: len(b) // 2])),
        ("garbage", "container", _bytes(lambda b: garbage)),
        ("zip-magic-then-garbage", "container", _bytes(lambda b: b"PK\x03\x04" + garbage)),
        ("flipped-bytes", "container", _bytes(_flip)),
        ("pickle", "container", _bytes(lambda b: pickle.dumps({"weights": [1, 2, 3]}))),
        ("pickled-member", "container", _pickled_member),
        ("foreign-npz", "container", _foreign),
        ("forged-shape", "container", _forged_shape),
        ("duplicate-member", "container", _duplicate_member),
        ("header-not-json", "container", _header("{not json")),
        ("header-is-list", "container", _header([1, 2])),
        ("header-meta-is-list", "container", _set_header("meta", [1])),
        ("wrong-kind", "container", _set_header("kind", "something-else")),
        ("wrong-version", "container", _set_header("version", 99)),
        ("version-is-string", "container", _set_header("version", "1")),
        ("version-is-bool", "container", _set_header("version", True)),
        ("writer-is-number", "container", _set_header("writer", 5)),
    ]


# --- arrays -----------------------------------------------------------------------------------
def array_mutations(path: Path, limit: int = 24) -> list[Mutation]:
    """Per stored array (up to ``limit``): complex, NaN, an extra axis, strings, missing."""
    arrays, _ = read_raw(path)
    out: list[Mutation] = []

    def setter(name: str, f: Callable[[np.ndarray], np.ndarray | None]):
        def fn(arrays: dict, header: dict) -> None:
            new = f(arrays[name])
            if new is None:
                del arrays[name]
            else:
                arrays[name] = new

        return _edit(fn)

    for name in list(arrays)[:limit]:
        a = arrays[name]
        out += [
            (f"{name}:complex", "content", setter(name, lambda x: x.astype(float) + 1j)),
            (f"{name}:extra-axis", "content", setter(name, lambda x: x[..., None])),
            (f"{name}:strings", "content", setter(name, lambda x: x.astype(str))),
            (f"{name}:missing", "content", setter(name, lambda x: None)),
        ]
        if a.size:
            out.append((f"{name}:nan", "content", setter(name, lambda x: np.full(x.shape, np.nan))))
    return out


# --- metadata ---------------------------------------------------------------------------------
def wrong_value(spec: Any) -> Any:
    """A JSON value the field spec ``spec`` rejects (None when it accepts anything)."""
    inner = spec.spec if isinstance(spec, Opt) else spec
    if isinstance(inner, Anything):
        return None
    if isinstance(inner, MapOf | Struct):
        return [1, 2]
    return {"not": "this"}


def meta_mutations(fields: dict[str, Any], path_of: Callable[[dict], dict]) -> list[Mutation]:
    """Per declared field: a value of the wrong type, and (required fields) its absence.

    ``path_of(header)`` returns the dict holding the fields (``header["meta"]`` for ``.npz``).
    """
    out: list[Mutation] = []
    for key, spec in fields.items():
        bad = wrong_value(spec)

        def set_bad(arrays: dict, header: dict, key: str = key, bad: Any = bad) -> None:
            path_of(header)[key] = bad

        def drop(arrays: dict, header: dict, key: str = key) -> None:
            path_of(header).pop(key, None)

        if bad is not None:
            out.append((f"meta.{key}:wrong-type", "content", _edit(set_bad)))
        if not isinstance(spec, Opt):
            out.append((f"meta.{key}:missing", "content", _edit(drop)))
    return out


def edit_meta(fn: Callable[[dict[str, Any], dict[str, np.ndarray]], None]) -> Callable[[Path, Path], None]:
    """A semantic mutation of an ``.npz``: ``fn(meta, arrays)`` edits them in place."""
    return _edit(lambda arrays, header: fn(header["meta"], arrays))


# --- JSON documents ---------------------------------------------------------------------------
def _json_edit(fn: Callable[[dict[str, Any]], None]) -> Callable[[Path, Path], None]:
    def make(src: Path, dst: Path) -> None:
        doc = json.loads(src.read_text())
        fn(doc)
        dst.write_text(json.dumps(doc))

    return make


def json_container_mutations() -> list[Mutation]:
    return [
        ("empty", "container", _bytes(lambda b: b"")),
        ("truncated", "container", _bytes(lambda b: b[: len(b) // 2])),
        ("binary", "container", _bytes(lambda b: bytes(range(256)) * 4)),
        ("not-json", "container", _bytes(lambda b: b"problem: yes\n")),
        ("list-document", "container", _bytes(lambda b: b"[1, 2, 3]")),
        ("nan-constant", "container", _bytes(lambda b: b.replace(b'"version": 1', b'"version": NaN'))),
        ("deeply-nested", "container", _bytes(lambda b: b"[" * 100_000 + b"]" * 100_000)),
        ("wrong-kind", "container", _json_edit(lambda d: d.update(kind="promp"))),
        ("wrong-version", "container", _json_edit(lambda d: d.update(version=7))),
        ("no-format-tag", "container", _json_edit(lambda d: d.pop("format"))),
    ]


def json_field_mutations(fields: dict[str, Any], where: Callable[[dict], dict], prefix: str) -> list[Mutation]:
    out: list[Mutation] = []
    for key, spec in fields.items():
        bad = wrong_value(spec)
        if bad is not None:
            out.append((f"{prefix}{key}:wrong-type", "content",
                        _json_edit(lambda d, key=key, bad=bad: where(d).__setitem__(key, bad))))
        if not isinstance(spec, Opt):
            out.append((f"{prefix}{key}:missing", "content",
                        _json_edit(lambda d, key=key: where(d).pop(key))))
    return out


json_edit = _json_edit
