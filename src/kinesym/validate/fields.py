"""Declarative field specs: what one JSON value or one stored array must be.

Every spec has ``check(value, ctx, field)``; it returns the value (possibly normalized) or
calls ``ctx.fail(field, reason)``, which raises the schema's error naming the file and the
field. Specs may *bind* symbols in ``ctx`` (a list's length, an integer's value, a set of
names) that later specs refer to: ``Int(index_of="n_factors")``, ``Str(member_of="symbols")``,
``Array(shape=("N", "D*K"))``. Bindings are read in declaration order, so declare the
field that binds a symbol before the fields that use it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from kinesym.validate.schema import Context

Shape = tuple[int | str, ...]


def _type_name(value: Any) -> str:
    return "null" if value is None else type(value).__name__


def _check_range(value: float, spec: Any, ctx: Context, name: str) -> None:
    """Shared bounds ``ge``/``gt``/``le``/``lt`` of :class:`Int`, :class:`Real`, :class:`Array`."""
    for bound, ok, word in (("ge", lambda v, b: v >= b, ">="), ("gt", lambda v, b: v > b, ">"),
                            ("le", lambda v, b: v <= b, "<="), ("lt", lambda v, b: v < b, "<")):
        b = getattr(spec, bound)
        if b is not None and not ok(value, b):
            ctx.fail(name, f"must be {word} {b}, got {value!r}")


@dataclass(frozen=True)
class Anything:
    """Any JSON value (used for free-form metadata)."""

    def check(self, value: Any, ctx: Context, name: str) -> Any:
        return value


@dataclass(frozen=True)
class Opt:
    """``spec`` or null; in a :class:`Struct` an ``Opt`` field may also be absent."""

    spec: Any

    def check(self, value: Any, ctx: Context, name: str) -> Any:
        return None if value is None else self.spec.check(value, ctx, name)


@dataclass(frozen=True)
class Bool:
    """A JSON true/false."""

    def check(self, value: Any, ctx: Context, name: str) -> Any:
        if not isinstance(value, bool):
            ctx.fail(name, f"must be true or false, got {_type_name(value)}")
        return value


@dataclass(frozen=True)
class Int:
    """An integer (never a bool, never a float such as 3.0 or 3.5).

    ``index_of`` names a bound count: the value must lie in ``0 .. count-1``.
    ``bind`` stores the value as a symbol.
    """

    ge: int | None = None
    gt: int | None = None
    le: int | None = None
    lt: int | None = None
    index_of: str | None = None
    bind: str | None = None

    def check(self, value: Any, ctx: Context, name: str) -> Any:
        if isinstance(value, bool) or not isinstance(value, int):
            ctx.fail(name, f"must be an integer, got {_type_name(value)} {value!r}"[:200])
        _check_range(value, self, ctx, name)
        if self.index_of is not None:
            n = ctx.symbol(self.index_of, name)
            if not 0 <= value < n:
                ctx.fail(name, f"index {value} is out of range 0..{n - 1} ({self.index_of} = {n})")
        if self.bind is not None:
            ctx.bind(self.bind, value, name)
        return value


@dataclass(frozen=True)
class Real:
    """A finite real number (int or float, never a bool, NaN or infinity unless ``finite=False``)."""

    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    finite: bool = True

    def check(self, value: Any, ctx: Context, name: str) -> Any:
        if isinstance(value, bool) or not isinstance(value, int | float):
            ctx.fail(name, f"must be a number, got {_type_name(value)}")
        if self.finite and not math.isfinite(value):
            ctx.fail(name, f"must be finite, got {value!r}")
        _check_range(value, self, ctx, name)
        return value


@dataclass(frozen=True)
class Str:
    """A string; optionally one of ``choices``, matching ``pattern``, or in the bound name set ``member_of``."""

    choices: Sequence[str] | None = None
    pattern: str | None = None
    member_of: str | None = None
    nonempty: bool = False
    max_len: int = 10_000

    def check(self, value: Any, ctx: Context, name: str) -> Any:
        if not isinstance(value, str):
            ctx.fail(name, f"must be a string, got {_type_name(value)}")
        if (self.nonempty and not value) or len(value) > self.max_len:
            ctx.fail(name, f"must be a non-empty string of at most {self.max_len} characters")
        if self.choices is not None and value not in self.choices:
            ctx.fail(name, f"{value!r} is not one of {', '.join(map(repr, self.choices))}"[:300])
        if self.pattern is not None and not re.fullmatch(self.pattern, value):
            ctx.fail(name, f"{value!r} does not match {self.pattern!r}"[:300])
        if self.member_of is not None and value not in ctx.symbol(self.member_of, name):
            ctx.fail(name, f"{value!r} is not one of the file's {self.member_of}"[:300])
        return value


@dataclass(frozen=True)
class ListOf:
    """A JSON list of ``item`` specs.

    ``unique`` rejects repeats; ``length`` is an int or a bound symbol; ``bind`` stores the
    length as a symbol; ``bind_set`` stores the items (strings) as a named set.
    """

    item: Any = field(default_factory=Anything)
    min_len: int = 0
    max_len: int | None = None
    length: int | str | None = None
    unique: bool = False
    bind: str | None = None
    bind_set: str | None = None

    def check(self, value: Any, ctx: Context, name: str) -> Any:
        if not isinstance(value, list):
            ctx.fail(name, f"must be a list, got {_type_name(value)}")
        if len(value) < self.min_len or (self.max_len is not None and len(value) > self.max_len):
            ctx.fail(name, f"has {len(value)} items; needs {self.min_len}..{self.max_len or 'any'}")
        if self.length is not None:
            n = self.length if isinstance(self.length, int) else ctx.symbol(self.length, name)
            if len(value) != n:
                ctx.fail(name, f"has {len(value)} items, expected {n}")
        out = [self.item.check(v, ctx, f"{name}[{i}]") for i, v in enumerate(value)]
        if self.unique:
            seen: set[Any] = set()
            for i, v in enumerate(out):
                key = v if isinstance(v, str | int | float | bool) or v is None else repr(v)
                if key in seen:
                    ctx.fail(f"{name}[{i}]", f"repeats {v!r}"[:200])
                seen.add(key)
        if self.bind is not None:
            ctx.bind(self.bind, len(out), name)
        if self.bind_set is not None:
            ctx.bind_set(self.bind_set, out)
        return out


@dataclass(frozen=True)
class MapOf:
    """A JSON object with arbitrary keys (each matched by ``key``) and ``value`` specs."""

    value: Any = field(default_factory=Anything)
    key: Any = field(default_factory=Str)

    def check(self, value: Any, ctx: Context, name: str) -> Any:
        if not isinstance(value, dict):
            ctx.fail(name, f"must be an object, got {_type_name(value)}")
        return {self.key.check(k, ctx, f"{name} key"): self.value.check(v, ctx, f"{name}.{k}")
                for k, v in value.items()}


@dataclass(frozen=True)
class Struct:
    """A JSON object with named fields; an :class:`Opt` field may be absent (and stays absent),
    others must be present.

    ``extra=True`` keeps keys that are not declared (free-form metadata next to known keys).
    ``check`` is an optional whole-object check ``fn(value, ctx, name)``.
    """

    fields: Mapping[str, Any]
    extra: bool = True
    check_fn: Callable[[dict[str, Any], Context, str], None] | None = None

    def check(self, value: Any, ctx: Context, name: str) -> Any:
        if not isinstance(value, dict):
            ctx.fail(name, f"must be an object, got {_type_name(value)}")
        out = dict(value) if self.extra else {}
        for key, spec in self.fields.items():
            where = f"{name}.{key}" if name else key
            if key not in value:
                if isinstance(spec, Opt):
                    continue
                ctx.fail(where, "is missing")
            out[key] = spec.check(value[key], ctx, where)
        if not self.extra:
            unknown = sorted(set(value) - set(self.fields))
            if unknown:
                ctx.fail(name or "document", f"has unknown keys {unknown[:5]}")
        if self.check_fn is not None:
            self.check_fn(out, ctx, name)
        return out


# --- arrays ------------------------------------------------------------------------------
_DTYPE_KINDS = {"real": "fiu", "float": "f", "integer": "iu", "bool": "b", "flag": "biu"}


def _dims(expr: int | str, ctx: Context, name: str) -> int | None:
    """Value of a shape entry: an int, a symbol, or ``a*b`` / ``a+1`` of them (None if unbound)."""
    if isinstance(expr, int):
        return expr
    total = 0
    for term in expr.split("+"):
        prod = 1
        for factor in term.split("*"):
            factor = factor.strip()
            if factor.isdigit():
                prod *= int(factor)
            elif ctx.has(factor):
                prod *= int(ctx.symbol(factor, name))
            else:
                return None
        total += prod
    return total


@dataclass(frozen=True)
class Array:
    """A stored numpy array.

    Parameters
    ----------
    dtype : {"real", "float", "integer", "bool", "flag"}
        Allowed dtype kinds: real = float or integer; flag = bool or 0/1 integers. Complex,
        string, object and structured arrays are always rejected.
    shape : tuple of int or str, optional
        Each entry an int, a symbol (bound on first sight) or an expression ``"D*K"``,
        ``"N+1"`` of bound symbols; ``None`` accepts any shape.
    ndim : int, optional
        Required number of dimensions when ``shape`` is not given.
    ge, gt, le, lt : float, optional
        Bounds on every element.
    finite : bool
        Reject NaN and infinities (default for real arrays).
    index_of : str, optional
        Every element is an index into a bound count.
    unique, non_decreasing, increasing : bool
        Conditions along a 1-D array.
    symmetric_psd : bool
        A square matrix that is symmetric and positive semi-definite (to round-off).
    """

    dtype: str = "real"
    shape: Shape | None = None
    ndim: int | None = None
    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    finite: bool = True
    index_of: str | None = None
    unique: bool = False
    non_decreasing: bool = False
    increasing: bool = False
    symmetric_psd: bool = False

    def bind_shape(self, arr: np.ndarray, ctx: Context, name: str) -> None:
        """First pass: bind the plain symbols of ``shape`` from ``arr``'s shape."""
        if self.shape is None:
            return
        if arr.ndim != len(self.shape):
            ctx.fail(name, f"must have {len(self.shape)} dimensions {self.shape}, got shape {arr.shape}")
        for expr, size in zip(self.shape, arr.shape, strict=True):
            if isinstance(expr, str) and expr.isidentifier() and not ctx.has(expr):
                ctx.bind(expr, int(size), name)

    def check(self, arr: Any, ctx: Context, name: str) -> np.ndarray:
        if not isinstance(arr, np.ndarray):
            ctx.fail(name, f"must be an array, got {_type_name(arr)}")
        kind = arr.dtype.kind
        if kind == "c":
            ctx.fail(name, f"holds complex numbers ({arr.dtype}); only real values are allowed")
        if arr.dtype.fields is not None or kind not in _DTYPE_KINDS[self.dtype]:
            ctx.fail(name, f"has dtype {arr.dtype}, expected {self.dtype}")
        self.bind_shape(arr, ctx, name)
        if self.shape is not None:
            want = tuple(_dims(e, ctx, name) for e in self.shape)
            if any(w is not None and w != s for w, s in zip(want, arr.shape, strict=True)):
                shown = tuple(w if w is not None else e for w, e in zip(want, self.shape, strict=True))
                ctx.fail(name, f"has shape {arr.shape}, expected {shown}")
        elif self.ndim is not None and arr.ndim != self.ndim:
            ctx.fail(name, f"must have {self.ndim} dimensions, got shape {arr.shape}")
        if arr.size == 0:
            return arr
        if self.dtype == "flag" and kind != "b" and not np.isin(arr, (0, 1)).all():
            ctx.fail(name, "must hold only booleans or 0/1")
        if kind == "f" and self.finite and not np.isfinite(arr).all():
            first = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
            ctx.fail(name, f"holds NaN or inf (first at index {first})")
        if kind != "b":
            lo, hi = arr.min(), arr.max()
            for v in {lo.item(), hi.item()}:
                _check_range(v, self, ctx, name)
        if self.index_of is not None:
            n = ctx.symbol(self.index_of, name)
            if kind not in "iu" or arr.min() < 0 or arr.max() >= n:
                ctx.fail(name, f"must hold integer indices in 0..{n - 1} ({self.index_of} = {n})")
        self._check_order(arr, ctx, name)
        if self.symmetric_psd:
            check_symmetric_psd(arr, ctx, name)
        return arr

    def _check_order(self, arr: np.ndarray, ctx: Context, name: str) -> None:
        if not (self.unique or self.non_decreasing or self.increasing):
            return
        flat = arr.reshape(-1)
        if self.unique and np.unique(flat).shape[0] != flat.shape[0]:
            ctx.fail(name, "holds repeated values")
        step = np.diff(flat)
        if self.increasing and (step <= 0).any():
            ctx.fail(name, f"must be strictly increasing (fails at index {int(np.argmax(step <= 0)) + 1})")
        if self.non_decreasing and (step < 0).any():
            ctx.fail(name, f"must be non-decreasing (decreases at index {int(np.argmax(step < 0)) + 1})")


def check_symmetric_psd(a: np.ndarray, ctx: Context, name: str, *, rtol: float = 1e-8) -> None:
    """A square matrix, symmetric and positive semi-definite up to ``rtol`` of its largest entry."""
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        ctx.fail(name, f"must be a square matrix, got shape {a.shape}")
    scale = float(np.abs(a).max()) if a.size else 0.0
    if not np.allclose(a, a.T, rtol=0.0, atol=rtol * scale + 1e-300):
        ctx.fail(name, "is not symmetric")
    if a.size and float(np.linalg.eigvalsh(a).min()) < -rtol * max(scale, 1e-300) * a.shape[0]:
        ctx.fail(name, "is not positive semi-definite (a negative eigenvalue)")
