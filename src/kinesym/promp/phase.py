"""Time normalization: demonstrations of any length and duration onto phase z in [0, 1].

A demonstration sampled at times ``t_0 < ... < t_{T-1}`` (seconds) gets phases
``z_t = (t - t_0) / (t_{T-1} - t_0)`` (Paraschos et al. 2013, §2.1: the phase variable
decouples the movement from its speed). Its duration ``t_{T-1} - t_0`` is kept, so the
model can report velocities per second (``dy/dt = dy/dz / duration``) and sample durations.
Nothing here modifies its input arrays.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from kinesym.errors import DemonstrationError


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
    t = np.asarray(t, dtype=float)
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
        dur = np.asarray(durations, dtype=float)
        if dur.shape != (n,):
            raise DemonstrationError(f"durations must have shape ({n},), got {dur.shape}")
        if not np.all(np.isfinite(dur)) or np.any(dur <= 0):
            bad = int(np.argmax(~np.isfinite(dur) | (dur <= 0)))
            raise DemonstrationError(f"durations must be positive and finite (demo {bad}: {dur[bad]!r})")
    return [uniform_phases(length) for length in lengths], dur
