"""Input checks at the ProMP's boundary: every defect becomes a specific KinesymError.

Messages name the argument and the place (``"demo 3 has NaN at step 41, dim 'q2'"``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from kinesym.errors import ConditioningError, DemonstrationError
from kinesym.types import Demonstration

MIN_DEMOS = 2
MIN_STEPS = 3


def check_trajectories(trajectories: Any) -> tuple[list[np.ndarray], list[np.ndarray] | None]:
    """Validate demonstrations for ``ProMP.fit``.

    Parameters
    ----------
    trajectories : sequence of array-like (T_i, D) or Demonstration, or array (N, T, D)

    Returns
    -------
    arrays : list of ndarray, each shape (T_i, D), float
        Fresh arrays (never views of the caller's data).
    times : list of ndarray (T_i,) or None
        Time stamps when every item is a Demonstration.
    """
    if isinstance(trajectories, np.ndarray) and trajectories.ndim == 3:
        trajectories = list(trajectories)
    if isinstance(trajectories, str | bytes) or not isinstance(trajectories, Sequence):
        raise DemonstrationError(
            f"trajectories must be a list of (T_i, D) arrays, got {type(trajectories).__name__}"
        )
    if len(trajectories) < MIN_DEMOS:
        raise DemonstrationError(f"need at least {MIN_DEMOS} demonstrations, got {len(trajectories)}")
    arrays: list[np.ndarray] = []
    times: list[np.ndarray] = []
    all_demos = all(isinstance(item, Demonstration) for item in trajectories)
    for i, item in enumerate(trajectories):
        if isinstance(item, Demonstration):
            times.append(item.t)
            item = item.as_array()
        if np.iscomplexobj(item):
            raise DemonstrationError(f"demo {i} holds complex numbers; demonstrations must be real-valued")
        try:
            arr = np.array(item, dtype=float)
        except (TypeError, ValueError):
            raise DemonstrationError(f"demo {i} is not a numeric (T, D) array") from None
        if arr.ndim != 2:
            raise DemonstrationError(f"demo {i} must have shape (T, D), got {arr.shape}")
        if arr.shape[0] < MIN_STEPS:
            raise DemonstrationError(f"demo {i} has {arr.shape[0]} steps; need at least {MIN_STEPS}")
        if arrays and arr.shape[1] != arrays[0].shape[1]:
            raise DemonstrationError(f"demo {i} has {arr.shape[1]} dims, demo 0 has {arrays[0].shape[1]}")
        if arr.shape[1] < 1:
            raise DemonstrationError(f"demo {i} has no dims")
        bad = ~np.isfinite(arr)
        if bad.any():
            step, dim = (int(v) for v in np.argwhere(bad)[0])
            raise DemonstrationError(f"demo {i} has NaN or inf at step {step}, dim {dim}")
        arrays.append(arr)
    return arrays, (times if all_demos else None)


def demo_dim_names(trajectories: Sequence[Any]) -> tuple[str, ...] | None:
    """The channel names shared by every item when all are Demonstrations, else None.

    Raises
    ------
    DemonstrationError
        If the Demonstrations name their channels differently.
    """
    if isinstance(trajectories, np.ndarray) or not len(trajectories) or not all(isinstance(item, Demonstration) for item in trajectories):
        return None
    names = trajectories[0].dim_names
    for i, demo in enumerate(trajectories):
        if demo.dim_names != names:
            raise DemonstrationError(f"demo {i} has channels {list(demo.dim_names)}, demo 0 has {list(names)}")
    return names


def check_dims(dims: Any, names: Sequence[str]) -> np.ndarray:
    """Observed DOFs as unique int indices, shape (q,); names are looked up in ``names``."""
    n = len(names)
    if isinstance(dims, range) and len(dims) > 0 and dims.step > 0:  # fast path: range(9)
        if dims.start < 0 or dims[-1] >= n:
            raise ConditioningError(f"dims {dims} is out of range for {n} dims")
        return np.arange(dims.start, dims.stop, dims.step, dtype=np.intp)
    if isinstance(dims, np.ndarray) and dims.ndim == 0:
        dims = dims.item()
    if isinstance(dims, str | int | np.integer):
        items = [dims]
    else:
        try:
            items = list(dims)
        except TypeError:
            raise ConditioningError(f"dims must be an index, a name or a sequence of them, got {dims!r}") from None
    if not items:
        raise ConditioningError("dims is empty")
    out = np.empty(len(items), dtype=np.intp)
    for j, d in enumerate(items):
        if isinstance(d, str):
            try:
                out[j] = names.index(d)
            except ValueError:
                raise ConditioningError(f"dims[{j}] = {d!r} is not a dim name ({', '.join(names)})") from None
        elif isinstance(d, int | np.integer) and not isinstance(d, bool):
            if not 0 <= d < n:
                raise ConditioningError(f"dims[{j}] = {d} is out of range for {n} dims")
            out[j] = d
        else:
            raise ConditioningError(f"dims[{j}] = {d!r} is neither an index nor a name")
    if np.unique(out).shape[0] != out.shape[0]:
        raise ConditioningError(f"dims contains duplicates: {out.tolist()}")
    return out


def check_values(values: Any, n_phases: int, n_dims: int) -> np.ndarray:
    """Observed values as shape (n_phases, n_dims); a (n_dims,) vector is repeated per phase.

    For a single observed DOF a (n_phases,) vector is read as one value per phase.
    """
    if type(values) is np.ndarray and values.dtype == np.float64:
        v = values  # fast path: a float array needs no conversion
    else:
        if np.iscomplexobj(values):
            raise ConditioningError("values must be real numbers, got complex ones")
        try:
            v = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise ConditioningError("values must be numeric") from None
    if n_dims == 1 and n_phases > 1 and v.shape == (n_phases,):  # one DOF observed at n phases
        v = v.reshape(n_phases, 1)
    elif v.shape == (n_dims,) or (v.ndim == 0 and n_dims == 1):
        v = v.reshape(1, n_dims)
        if n_phases > 1:
            v = np.broadcast_to(v, (n_phases, n_dims))
    elif v.shape != (n_phases, n_dims):
        raise ConditioningError(
            f"values must have shape ({n_dims},) or ({n_phases}, {n_dims}) for "
            f"{n_phases} phase(s) and {n_dims} dim(s), got {v.shape}"
        )
    if not np.isfinite(v).all():
        raise ConditioningError("values contain NaN or inf")
    return v


def check_noise(noise: Any, n_dims: int) -> np.ndarray:
    """Observation noise variances (> 0, finite) per observed DOF, shape (n_dims,)."""
    if isinstance(noise, float | int) and not isinstance(noise, bool) and 0 < noise < np.inf:
        return np.full(n_dims, float(noise))  # fast path for the common scalar
    try:
        v = np.asarray(noise, dtype=float)
    except (TypeError, ValueError):
        raise ConditioningError("noise must be a positive number (a variance)") from None
    if v.ndim == 0:
        v = np.full(n_dims, float(v))
    elif v.shape != (n_dims,):
        raise ConditioningError(f"noise must be a scalar or shape ({n_dims},), got {v.shape}")
    if not np.all(np.isfinite(v)) or np.any(v <= 0):
        raise ConditioningError(f"noise must be a positive finite variance, got {noise!r}")
    return v
