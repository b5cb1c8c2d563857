"""Time normalization: demonstrations of any length and duration onto phase z in [0, 1].

A demonstration sampled at times ``t_0 < ... < t_{T-1}`` (seconds) gets phases
``z_t = (t - t_0) / (t_{T-1} - t_0)`` (Paraschos et al. 2013, §2.1: the phase variable
decouples the movement from its speed). Its duration ``t_{T-1} - t_0`` is kept, so the
model can report velocities per second (``dy/dt = dy/dz / duration``) and sample durations.
:func:`estimate_duration` goes the other way for a movement in progress: from its first
observed steps (seconds) to the most probable total duration. Nothing here modifies its
input arrays.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from kinesym.errors import DemonstrationError

if TYPE_CHECKING:
    from kinesym.promp.model import ProMP


def phases_from_times(t: np.ndarray, *, where: str = "times") -> tuple[np.ndarray, float]:
    """Map strictly increasing time stamps to phases in [0, 1].

    Parameters
    ----------
    t : array-like, shape (T,)
        Time stamps in seconds.
    where : str
        Name used in error messages (e.g. ``"demo 3"``).

    Returns
    -------
    phases : ndarray, shape (T,)
        ``phases[0] == 0`` and ``phases[-1] == 1``.
    duration : float
        ``t[-1] - t[0]`` in seconds.
    """
    try:
        t = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise DemonstrationError(f"{where}: time stamps must be numbers of seconds") from None
    if t.ndim != 1 or t.shape[0] < 2:
        raise DemonstrationError(f"{where}: time stamps must be a 1-D array of >= 2 values, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise DemonstrationError(f"{where}: time stamps contain NaN or inf")
    steps = np.diff(t)
    if np.any(steps <= 0):
        bad = int(np.argmax(steps <= 0)) + 1
        raise DemonstrationError(f"{where}: time stamps must be strictly increasing (step {bad})")
    duration = float(t[-1] - t[0])
    z = (t - t[0]) / duration
    z[-1] = 1.0  # exact end point despite rounding
    return z, duration


def uniform_phases(n_steps: int) -> np.ndarray:
    """Evenly spaced phases ``linspace(0, 1, n_steps)`` for a uniformly sampled demo, shape (T,)."""
    return np.linspace(0.0, 1.0, int(n_steps))


def normalize_demonstrations(
    lengths: Sequence[int],
    durations: Sequence[float] | None = None,
    times: Sequence[np.ndarray] | None = None,
) -> tuple[list[np.ndarray], np.ndarray]:
    """Phases and durations for N demonstrations of the given lengths.

    Parameters
    ----------
    lengths : sequence of int, length N
        Number of steps T_i of each demonstration.
    durations : sequence of float, length N, optional
        Duration of each demo in seconds (uniform sampling assumed). Default: 1 s each,
        i.e. time and phase coincide.
    times : sequence of array, each shape (T_i,), optional
        Time stamps of each demo (seconds); overrides ``durations`` and allows
        non-uniform sampling.

    Returns
    -------
    phases : list of ndarray, each shape (T_i,)
    durations : ndarray, shape (N,)
        Seconds.
    """
    n = len(lengths)
    if times is not None:
        if len(times) != n:
            raise DemonstrationError(f"times has {len(times)} entries for {n} demonstrations")
        out = [phases_from_times(t, where=f"demo {i}") for i, t in enumerate(times)]
        for i, ((z, _), length) in enumerate(zip(out, lengths, strict=True)):
            if z.shape[0] != length:
                raise DemonstrationError(f"demo {i}: {z.shape[0]} time stamps for {length} steps")
        return [z for z, _ in out], np.array([d for _, d in out])
    if durations is None:
        dur = np.ones(n)
    else:
        try:
            dur = np.asarray(durations, dtype=float)
        except (TypeError, ValueError):
            raise DemonstrationError(f"durations must be {n} numbers of seconds") from None
        if dur.shape != (n,):
            raise DemonstrationError(f"durations must have shape ({n},), got {dur.shape}")
        if not np.all(np.isfinite(dur)) or np.any(dur <= 0):
            bad = int(np.argmax(~np.isfinite(dur) | (dur <= 0)))
            raise DemonstrationError(f"durations must be positive and finite (demo {bad}: {dur[bad]!r})")
    return [uniform_phases(length) for length in lengths], dur


def estimate_duration(
    model: ProMP,
    times: np.ndarray,
    values: np.ndarray,
    dims: Sequence[int | str] | None = None,
    *,
    n_grid: int = 81,
) -> tuple[float, np.ndarray, np.ndarray]:
    """Most probable duration of a movement observed from its start up to ``times[-1]``.

    Scores each candidate duration ``T`` by ``log p(values | phases = times / T)`` under the
    ProMP (:meth:`ProMP.log_likelihood`) plus ``log N(T | duration_mean_, duration_std_^2)``
    — maximum a posteriori over a grid (the phase estimation of Maeda et al. 2017,
    Auton. Robots 41, by likelihood over candidate speeds). Candidates span
    ``duration_mean_ ± 3 duration_std_`` but never end before the last observation.

    Parameters
    ----------
    model : ProMP
        A fitted model.
    times : array-like, shape (n,)
        Seconds since the movement started (``times[0] >= 0``), increasing.
    values : array-like, shape (n, q)
        Observed values of ``dims`` at ``times``.
    dims : sequence of int or str, optional
        Observed DOFs (default all).
    n_grid : int
        Number of candidate durations.

    Returns
    -------
    duration : float
        Seconds.
    candidates : ndarray, shape (n_grid,)
    log_posterior : ndarray, shape (n_grid,)
        Unnormalized, nats.
    """
    try:
        t = np.asarray(times, dtype=float)
    except (TypeError, ValueError):
        raise DemonstrationError("times must be numbers of seconds") from None
    if t.ndim != 1 or t.shape[0] < 1 or not np.all(np.isfinite(t)) or t[0] < 0 or np.any(np.diff(t) <= 0):
        raise DemonstrationError("times must be finite, non-negative and strictly increasing")
    mean, std = model.duration_mean_, max(model.duration_std_, 1e-3 * model.duration_mean_)
    lo = max(mean - 3 * std, float(t[-1]), 1e-9)
    hi = max(mean + 3 * std, lo * (1 + 1e-6))
    candidates = np.linspace(lo, hi, int(n_grid))
    scores = np.array([
        model.log_likelihood(values, t / c, dims) - 0.5 * ((c - mean) / std) ** 2 for c in candidates
    ])
    return float(candidates[int(np.argmax(scores))]), candidates, scores
