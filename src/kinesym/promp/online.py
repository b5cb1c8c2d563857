"""Per-frame Interaction-ProMP update: estimate phase, condition the robot, blend trajectories.

Each camera frame of a collaboration (Maeda et al., IJRR 2017, §3–4):

1. :func:`~kinesym.promp.phase_estimation.estimate_phase` — speed and phase of the human's
   movement from the observations so far;
2. :func:`condition_on_estimate` — condition the whole ProMP on the observed human dims *at
   their estimated phases*; the robot dims of the posterior are the robot's trajectory;
3. :func:`trajectory_at_times` — that trajectory on the wall clock (phase -> seconds with the
   estimated duration);
4. :func:`blend_trajectory` — switch the running robot command to the new trajectory without
   a jump in position or velocity.

:func:`update` runs steps 1–2 in one call.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from kinesym.errors import InvalidParameterError
from kinesym.promp.phase_estimation import DEFAULT_OBS_NOISE, PhaseEstimate, estimate_phase
from kinesym.promp.validate import check_dims, check_noise

if TYPE_CHECKING:
    from kinesym.promp.model import ProMP


def condition_on_estimate(
    promp: ProMP, dims: Any, values: Any, estimate: PhaseEstimate, *, noise: Any = DEFAULT_OBS_NOISE
) -> ProMP:
    """Posterior ProMP given the observed rows of ``values`` at ``estimate.phases``.

    Exactly :meth:`ProMP.condition` on the used (non-NaN) rows, with observation noise
    variance ``Sigma_y[dims] + noise`` — the same noise model the phase likelihood used.

    Parameters
    ----------
    promp : ProMP
    dims : int, str or sequence
        The q observed DOFs.
    values : array-like, shape (n_obs, q)
        The same array passed to :func:`estimate_phase` (NaN rows are skipped).
    estimate : PhaseEstimate
    noise : float or array-like, shape (q,)
        Perception noise variance (units^2) added to Sigma_y.

    Returns
    -------
    ProMP
        The conditioned model (``mean_trajectory(z)[:, robot_dims]`` is the robot's plan).
    """
    idx = check_dims(dims, promp.dim_names_)
    y = np.asarray(values, dtype=float)
    if y.ndim == 1 and idx.shape[0] == 1:
        y = y.reshape(-1, 1)
    if y.shape != (estimate.used.shape[0], idx.shape[0]):
        raise InvalidParameterError(
            f"values must have shape ({estimate.used.shape[0]}, {idx.shape[0]}) like the estimate, got {y.shape}"
        )
    var = promp.noise_var_[idx] + check_noise(noise, idx.shape[0])
    return promp.condition(idx, y[estimate.used], phases=estimate.phases[estimate.used], noise=var)


def update(
    promp: ProMP,
    dims: Any,
    times_s: Any,
    values: Any,
    *,
    noise: Any = DEFAULT_OBS_NOISE,
    **estimate_kwargs: Any,
) -> tuple[PhaseEstimate, ProMP]:
    """Phase estimate and conditioned ProMP for the observations so far (steps 1–2).

    ``estimate_kwargs`` go to :func:`estimate_phase` (``speeds``, ``t0_s``, ...).
    """
    estimate = estimate_phase(promp, dims, times_s, values, noise=noise, **estimate_kwargs)
    return estimate, condition_on_estimate(promp, dims, values, estimate, noise=noise)


def trajectory_at_times(posterior: ProMP, estimate: PhaseEstimate, t_s: Any, dims: Any = None) -> np.ndarray:
    """Mean of ``posterior`` at wall-clock times, shape (n, q): phase ``(t - t0_s) / duration_s``.

    Times after the estimated end hold the final pose (phase clipped to [0, 1]).
    """
    t = np.asarray(t_s, dtype=float).reshape(-1)
    if t.shape[0] == 0 or not np.all(np.isfinite(t)):
        raise InvalidParameterError("t_s must be a non-empty array of finite seconds")
    z = np.clip((t - estimate.t0_s) / estimate.duration_s, 0.0, 1.0)
    mean = posterior.mean_trajectory(z)
    return mean if dims is None else mean[:, check_dims(dims, posterior.dim_names_)]


def _quintic(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Hermite quintics on [0, 1] and their derivatives: h0 (value 1 -> 0), h1 (slope 1 -> 0).

    Both have zero second derivative at 0 and zero value, slope and curvature at 1.
    """
    t2, t3 = tau * tau, tau * tau * tau
    h0 = 1.0 - t3 * (10.0 - 15.0 * tau + 6.0 * t2)
    dh0 = -30.0 * t2 * (1.0 - tau) ** 2
    h1 = tau - t3 * (6.0 - 8.0 * tau + 3.0 * t2)
    dh1 = 1.0 - t2 * (18.0 - 32.0 * tau + 15.0 * t2)
    return h0, dh0, h1, dh1


def blend_trajectory(
    t_now: float,
    q_old: Any,
    qd_old: Any,
    new_t: Any,
    new_q: Any,
    blend_s: float,
    *,
    new_qd: Any = None,
    return_velocity: bool = False,
) -> tuple[np.ndarray, np.ndarray] | tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Switch from the running command to a new trajectory, continuous in q and qd.

    The output is ``q(t) = q_new(t) + delta(t)`` where the correction ``delta`` is a quintic
    (minimum-jerk family) in ``tau = (t - t_now) / blend_s``:
    ``delta = d0 h0(tau) + blend_s v0 h1(tau)`` with ``d0 = q_old - q_new(t_now)`` and
    ``v0 = qd_old - qd_new(t_now)``; ``delta`` is 0 for ``t >= t_now + blend_s``. So at
    ``t_now`` the output has exactly the old position and velocity (and the new trajectory's
    acceleration), and after the blend it is the new trajectory with matching position,
    velocity and acceleration.

    Parameters
    ----------
    t_now : float
        Current time (s), on the same clock as ``new_t``; ``new_t[0] <= t_now``.
    q_old, qd_old : array-like, shape (J,)
        Commanded position and velocity (units, units/s) at ``t_now``.
    new_t : array-like, shape (m,)
        Strictly increasing times (s) of the new trajectory, m >= 2.
    new_q : array-like, shape (m, J)
        New trajectory; held constant (zero velocity) after ``new_t[-1]``.
    blend_s : float
        Blend duration (s, > 0).
    new_qd : array-like, shape (m, J), optional
        Velocity of the new trajectory; default ``np.gradient(new_q, new_t)``.
    return_velocity : bool
        Also return the output velocity.

    Returns
    -------
    t : ndarray, shape (n,)
        The blend window ``[t_now, t_now + blend_s]`` sampled at the new trajectory's median
        step, then the new trajectory's later times.
    q : ndarray, shape (n, J)
    qd : ndarray, shape (n, J)
        Only with ``return_velocity``.
    """
    t_now, blend_s = _finite_scalar(t_now, "t_now"), _finite_scalar(blend_s, "blend_s")
    if blend_s <= 0:
        raise InvalidParameterError(f"blend_s must be > 0 seconds, got {blend_s!r}")
    times = _finite_array(new_t, "new_t", ndim=1)
    if times.shape[0] < 2 or np.any(np.diff(times) <= 0):
        raise InvalidParameterError("new_t must hold >= 2 strictly increasing times")
    q_new = _finite_array(new_q, "new_q", ndim=2)
    n_joints = q_new.shape[1]
    if q_new.shape[0] != times.shape[0]:
        raise InvalidParameterError(f"new_q must have shape ({times.shape[0]}, J), got {q_new.shape}")
    q0 = _finite_array(q_old, "q_old", ndim=1)
    v_old = _finite_array(qd_old, "qd_old", ndim=1)
    if q0.shape != (n_joints,) or v_old.shape != (n_joints,):
        raise InvalidParameterError(f"q_old and qd_old must have shape ({n_joints},), got {q0.shape}, {v_old.shape}")
    qd_new = np.gradient(q_new, times, axis=0) if new_qd is None else _finite_array(new_qd, "new_qd", ndim=2)
    if qd_new.shape != q_new.shape:
        raise InvalidParameterError(f"new_qd must have shape {q_new.shape}, got {qd_new.shape}")
    if t_now < times[0] - 1e-9:
        raise InvalidParameterError(f"t_now = {t_now:.6g} s is before the new trajectory starts ({times[0]:.6g} s)")

    step = float(np.median(np.diff(times)))
    window = t_now + blend_s * np.linspace(0.0, 1.0, max(2, int(np.ceil(blend_s / step)) + 1))
    out_t = np.concatenate([window, times[times > window[-1] + 1e-6 * step]])
    q_at = _interp_rows(out_t, times, q_new)
    qd_at = _interp_rows(out_t, times, qd_new)
    qd_at[out_t > times[-1]] = 0.0
    q_at[out_t > times[-1]] = q_new[-1]
    d0 = q0 - q_at[0]
    v0 = v_old - qd_at[0]
    tau = np.clip((out_t - t_now) / blend_s, 0.0, 1.0)
    h0, dh0, h1, dh1 = _quintic(tau)
    q_out = q_at + h0[:, None] * d0 + blend_s * h1[:, None] * v0
    q_out[0] = q0  # exact, free of interpolation round-off
    if not return_velocity:
        return out_t, q_out
    qd_out = qd_at + (dh0[:, None] * d0) / blend_s + dh1[:, None] * v0
    qd_out[0] = v_old
    return out_t, q_out, qd_out


def _interp_rows(t: np.ndarray, times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Column-wise linear interpolation, held constant outside ``times``; shape (len(t), J)."""
    return np.stack([np.interp(t, times, values[:, j]) for j in range(values.shape[1])], axis=1)


def _finite_scalar(value: Any, name: str) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(out):
        raise InvalidParameterError(f"{name} must be finite, got {value!r}")
    return out


def _finite_array(value: Any, name: str, *, ndim: int) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name} must be numeric") from None
    if arr.ndim != ndim:
        raise InvalidParameterError(f"{name} must be a {ndim}-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"{name} contains NaN or inf")
    return arr
