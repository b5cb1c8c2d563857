"""Checks of API arguments: option dictionaries, real arrays, rigid transforms.

These are the argument-side counterpart of the file schemas: a public function calls them
first, so a wrong key, type or value is an :class:`~kinesym.errors.InvalidParameterError`
(or the stage's own error class) naming the argument.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from typing import Any

import numpy as np

from kinesym.errors import InvalidParameterError, KinesymError
from kinesym.validate.fields import Anything

_NUMBER = (int, float, np.integer, np.floating)


def check_options(options: Mapping[str, Any] | None, allowed: Mapping[str, Any], *,
                  where: str = "options") -> dict[str, Any]:
    """Validate a keyword dictionary: every key known, every value of its declared type.

    Parameters
    ----------
    options : mapping or None
    allowed : mapping of str to type, tuple of types, or a field spec
        ``float`` accepts any real number (not bool); ``int`` any integer (not bool); a spec
        from :mod:`kinesym.validate.fields` is checked with its own rules.
    where : str
        The argument's name in messages.

    Raises
    ------
    InvalidParameterError
        On an unknown key (with the closest known one suggested) or a value of the wrong type.
    """
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise InvalidParameterError(f"{where} must be a dict, got {type(options).__name__}")
    out: dict[str, Any] = {}
    for key, value in options.items():
        if key not in allowed:
            near = difflib.get_close_matches(str(key), list(allowed), n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise InvalidParameterError(f"{where}: unknown option {key!r}{hint}; known: "
                                        f"{', '.join(sorted(allowed)) or '(none)'}")
        out[key] = _check_type(value, allowed[key], f"{where}[{key!r}]")
    return out


def _check_type(value: Any, want: Any, name: str) -> Any:
    if hasattr(want, "check"):
        from kinesym.validate.schema import Context

        return want.check(value, Context(name, InvalidParameterError), "value")
    types = want if isinstance(want, tuple) else (want,)
    if float in types and isinstance(value, _NUMBER) and not isinstance(value, bool):
        if not np.isfinite(float(value)):
            raise InvalidParameterError(f"{name} must be finite, got {value!r}")
        return float(value)
    if int in types and isinstance(value, int | np.integer) and not isinstance(value, bool):
        return int(value)
    if bool in types and isinstance(value, bool | np.bool_):
        return bool(value)
    if any(t not in (int, float, bool) and isinstance(value, t) for t in types):
        return value
    names = " or ".join(t.__name__ for t in types)
    raise InvalidParameterError(f"{name} must be {names}, got {type(value).__name__} {value!r}"[:200])


def as_real_array(value: Any, name: str, *, error: type[KinesymError] = InvalidParameterError,
                  ndim: int | None = None, finite: bool = True) -> np.ndarray:
    """``value`` as a float array; complex, boolean, string and object input are refused."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        raise error(f"{name} must be a real-valued array") from None
    if arr.dtype.kind == "c":
        raise error(f"{name} holds complex numbers; only real values are allowed")
    if arr.dtype.kind not in "fiu":
        raise error(f"{name} must be a real-valued array, got dtype {arr.dtype}")
    arr = arr.astype(float)
    if ndim is not None and arr.ndim != ndim:
        raise error(f"{name} must have {ndim} dimensions, got shape {arr.shape}")
    if finite and not np.isfinite(arr).all():
        raise error(f"{name} holds NaN or inf")
    return arr


def check_rigid_transform(T: Any, name: str = "T_world_camera", *, tol: float = 1e-6,
                          error: type[KinesymError] = InvalidParameterError) -> np.ndarray:
    """A 4x4 homogeneous rigid transform: finite, rotation block orthonormal with det +1,
    bottom row ``[0, 0, 0, 1]``. Returns it as float (4, 4)."""
    M = as_real_array(T, name, error=error)
    if M.shape != (4, 4):
        raise error(f"{name} must be a 4x4 homogeneous transform, got shape {M.shape}")
    if not np.allclose(M[3], [0.0, 0.0, 0.0, 1.0], atol=tol):
        raise error(f"{name}'s bottom row must be [0, 0, 0, 1], got {M[3].tolist()}")
    R = M[:3, :3]
    err = float(np.abs(R.T @ R - np.eye(3)).max())
    if err > tol or np.linalg.det(R) < 0:
        raise error(f"{name}'s rotation block is not a rotation (orthonormality error {err:.2g}, "
                    f"det {np.linalg.det(R):.3g}); scaling, shear and mirroring are not rigid")
    return M


_SIMPLE_TYPES = (int, float, bool, str)


def check_keywords(fn: Any, kwargs: Mapping[str, Any], *, where: str | None = None) -> dict[str, Any]:
    """Keyword arguments for ``fn``: every key a parameter of ``fn``, simple annotated types respected.

    For a class, its ``__init__`` is inspected. Parameters annotated ``int``, ``float``,
    ``bool`` or ``str`` (optionally ``| None``) are type-checked as in :func:`check_options`;
    other values are left for ``fn`` to judge.

    Raises
    ------
    InvalidParameterError
        On an unknown keyword (closest known one suggested) or a value of the wrong simple type.
    """
    import inspect
    import typing

    target = fn.__init__ if isinstance(fn, type) else fn
    name = where or f"{getattr(fn, '__name__', 'function')}()"
    signature = inspect.signature(target)
    if any(p.kind == p.VAR_KEYWORD for p in signature.parameters.values()):
        return dict(kwargs)
    params = [n for n, p in signature.parameters.items()
              if n != "self" and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    try:
        hints = typing.get_type_hints(target)
    except Exception:  # annotations that do not resolve: check the keys only
        hints = {}
    allowed: dict[str, Any] = {}
    for key in params:
        hint = hints.get(key)
        args = [a for a in typing.get_args(hint) if a is not type(None)] or [hint]
        allowed[key] = tuple(args) if all(a in _SIMPLE_TYPES for a in args) else Anything()
    checked = check_options({k: v for k, v in kwargs.items() if v is not None or k not in allowed},
                            allowed, where=name)
    for key, value in checked.items():
        if _is_str_sequence_hint(hints.get(key)) and not _is_str_sequence(value):
            raise InvalidParameterError(f"{name}: {key} must be a string or a list of strings, got "
                                        f"{type(value).__name__} {value!r}"[:200])
    return {**{k: v for k, v in kwargs.items() if v is None}, **checked}


def _is_str_sequence_hint(hint: Any) -> bool:
    """True for annotations such as ``tuple[str, ...] | list[str]`` (every member a sequence of str)."""
    import typing

    members = [a for a in typing.get_args(hint) if a is not type(None)] if typing.get_origin(hint) is not None \
        and typing.get_origin(hint) not in (tuple, list) else [hint]
    return bool(members) and all(typing.get_origin(m) in (tuple, list)
                                 and {a for a in typing.get_args(m) if a is not Ellipsis} == {str} for m in members)


def _is_str_sequence(value: Any) -> bool:
    return isinstance(value, str) or (isinstance(value, list | tuple) and all(isinstance(v, str) for v in value))
