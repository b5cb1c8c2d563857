"""Schemas of whole files: a metadata spec, array specs and cross-field checks.

:class:`Schema` describes a :func:`kinesym.io.save_npz` file (JSON metadata plus arrays),
:class:`JsonSchema` a :func:`kinesym.io.save_json` file. ``schema.load(path)`` reads the
container (tag, kind, version, sizes — :mod:`kinesym.io`) and then checks what it *means*;
``schema.validate(...)`` checks in-memory values the same way. The first problem raises the
schema's error (``ModelFileError`` unless told otherwise) as ``"<file>: <field>: <reason>"``.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from kinesym.errors import KinesymError, ModelFileError
from kinesym.io import load_json, load_npz
from kinesym.validate.fields import Array, Struct


class Context:
    """Where a check runs (file name, error class) and the symbols bound so far.

    Parameters
    ----------
    where : str
        Shown first in every message, usually the file path.
    error : type of KinesymError
        Raised by :meth:`fail`.
    symbols : mapping, optional
        Pre-bound symbols (e.g. counts known from another file).
    """

    def __init__(self, where: str, error: type[KinesymError] = ModelFileError,
                 symbols: Mapping[str, Any] | None = None) -> None:
        self.where = where
        self.error = error
        self.symbols: dict[str, Any] = dict(symbols or {})
        self.arrays: dict[str, np.ndarray] = {}

    def fail(self, name: str, reason: str) -> NoReturn:
        """Raise the schema's error: ``"<where>: field <name>: <reason>"``."""
        label = f"field {name!r}" if name else "document"
        raise self.error(f"{self.where}: {label}: {reason}")

    def has(self, symbol: str) -> bool:
        return symbol in self.symbols

    def symbol(self, symbol: str, name: str) -> Any:
        """The value bound to ``symbol`` (a failure naming ``name`` if it is unbound)."""
        if symbol not in self.symbols:
            self.fail(name, f"refers to {symbol!r}, which the file does not define")
        return self.symbols[symbol]

    def bind(self, symbol: str, value: int, name: str) -> None:
        """Bind ``symbol`` to ``value``, or check it against an earlier binding."""
        if symbol in self.symbols and self.symbols[symbol] != value:
            self.fail(name, f"gives {symbol} = {value}, but an earlier field gives {self.symbols[symbol]}")
        self.symbols[symbol] = value

    def bind_set(self, symbol: str, items: Sequence[Any]) -> None:
        self.symbols[symbol] = frozenset(items)

    def array(self, name: str, spec: Array) -> np.ndarray:
        """Check the array ``name`` (which must exist) against ``spec``; returns it."""
        if name not in self.arrays:
            self.fail(name, "array is missing")
        return spec.check(self.arrays[name], self, name)


Check = Callable[[dict[str, np.ndarray], dict[str, Any], Context], None]


@dataclass(frozen=True)
class Schema:
    """What a versioned ``.npz`` of one kind holds.

    Parameters
    ----------
    kind : str
        The :mod:`kinesym.io` kind tag.
    versions : tuple of int
        Readable format versions.
    meta : Struct
        Spec of the JSON metadata (checked first, so it may bind symbols for the arrays).
    arrays : mapping of str to Array
        Required arrays, checked in order after binding every plain shape symbol.
    optional_arrays : mapping of str to Array
        Arrays checked only when present.
    checks : sequence of callables ``fn(arrays, meta, ctx)``
        Cross-field invariants (an episode id order, an executed option being available),
        run last; they call ``ctx.fail`` or ``ctx.array`` for dynamically named arrays.
    error : type of KinesymError
        Raised on the first problem (``ModelFileError``; data sets use ``DataSetError``).
    """

    kind: str
    meta: Struct
    arrays: Mapping[str, Array] = field(default_factory=dict)
    optional_arrays: Mapping[str, Array] = field(default_factory=dict)
    checks: Sequence[Check] = ()
    versions: tuple[int, ...] = (1,)
    error: type[KinesymError] = ModelFileError

    def validate(self, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any], where: str,
                 *, symbols: Mapping[str, Any] | None = None,
                 error: type[KinesymError] | None = None) -> tuple[dict[str, Any], Context]:
        """Check ``arrays`` and ``meta``; returns the normalized metadata and the context (its symbols)."""
        ctx = Context(where, error or self.error, symbols)
        ctx.arrays = dict(arrays)
        checked_meta = self.meta.check(dict(meta), ctx, "")
        present = {**self.arrays, **{k: v for k, v in self.optional_arrays.items() if k in arrays}}
        for name in self.arrays:
            if name not in arrays:
                ctx.fail(name, "array is missing")
        for name, spec in present.items():  # pass 1: plain symbols such as "N" and "D"
            if isinstance(arrays[name], np.ndarray):
                spec.bind_shape(arrays[name], ctx, name)
        for name, spec in present.items():  # pass 2: dtypes, shape expressions, values
            spec.check(arrays[name], ctx, name)
        for check in self.checks:
            check(ctx.arrays, checked_meta, ctx)
        return checked_meta, ctx

    def load(self, path: str | os.PathLike[str], *,
             error: type[KinesymError] | None = None) -> tuple[dict[str, np.ndarray], dict[str, Any], Context]:
        """Read ``path`` (container checks of :func:`kinesym.io.load_npz`) and validate it.

        Returns
        -------
        arrays : dict of str to ndarray
        meta : dict
            The checked metadata (absent optional fields stay absent: read them with ``.get``).
        ctx : Context
            Its ``symbols`` hold the bound sizes (``ctx.symbols["N"]`` ...).
        """
        arrays, meta = load_npz(path, self.kind, versions=self.versions)
        checked, ctx = self.validate(arrays, meta, str(path), error=error)
        return arrays, checked, ctx


@dataclass(frozen=True)
class JsonSchema:
    """What a versioned JSON document of one kind holds (the keys besides format/kind/version)."""

    kind: str
    doc: Struct
    versions: tuple[int, ...] = (1,)
    error: type[KinesymError] = ModelFileError

    def validate(self, doc: Any, where: str, *, symbols: Mapping[str, Any] | None = None
                 ) -> tuple[dict[str, Any], Context]:
        ctx = Context(where, self.error, symbols)
        return self.doc.check(doc, ctx, ""), ctx

    def load(self, path: str | os.PathLike[str]) -> tuple[dict[str, Any], Context]:
        """Read ``path`` (:func:`kinesym.io.load_json`) and validate it; returns (document, context)."""
        return self.validate(load_json(path, self.kind, versions=self.versions), str(Path(path)))
