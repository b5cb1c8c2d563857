"""The (Interaction) ProMP: a Gaussian over basis weights of all DOFs, conditioned on any subset.

The paper's eq. 4–6: the state ``y_t`` stacks k context dims (the paper: 9 object dims) and n
trajectory dims (7 joints); each DOF d follows
``y_d(z) = phi(z)^T w_d`` and the stacked weights ``w = [w_1; ...; w_D]`` (dim-major, DOF d in
``[d*K, (d+1)*K)``) are Gaussian, ``N(mu_w, Sigma_w)``, with a *full* covariance whose
object–joint blocks carry the interaction. Conditioning on the object's dims (eq. 5–6 of
Paraschos et al. 2013) yields the robot's trajectory distribution for a new object.

Stable public names (other stages rely on them):

- ``ProMP(n_basis=..., width=..., ridge=..., prior_strength=..., dim_names=...)``
- ``.fit(trajectories, durations=None, times=None) -> self``; items may be (T_i, D) arrays or
  :class:`~kinesym.types.Demonstration` (then ``as_array()`` and ``t`` are used).
- ``.condition(dims, values, phases=0.0, noise=1e-6) -> ProMP``; ``.condition_context(values, dims)``
- ``.mean_trajectory(z)``, ``.std_trajectory(z)``, ``.cov_trajectory(z)``, ``.mean_velocity(z)``
- ``.sample(z, n_samples, seed)``, ``.log_likelihood(values, phases, dims)``, ``.basis(z)``
- ``.weight_mean`` (D*K,), ``.weight_cov`` (D*K, D*K), ``.noise_var_`` (D,) = diag Sigma_y,
  ``.duration_mean_`` / ``.duration_std_`` (s), ``.durations_`` (N,), ``.dim_names_``
- ``.save(path)``, ``ProMP.load(path)``

Which conditioning to use for a perceived object (measured; see the package docstring):
``condition(range(9), state9, phases=0.0)`` — better calibrated than the static-context
mode :meth:`ProMP.condition_context` at equal regularization.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from kinesym.errors import (
    ConditioningError,
    DemonstrationError,
    InvalidParameterError,
    ModelNotFittedError,
)
from kinesym.promp import fit as _fit
from kinesym.promp import trajectory as _traj
from kinesym.promp.basis import RBFBasis, as_phases
from kinesym.promp.dataset import default_dim_names
from kinesym.promp.phase import normalize_demonstrations
from kinesym.promp.update_cache import UpdateCache, build_update
from kinesym.promp.validate import (
    check_dims,
    check_noise,
    check_trajectories,
    check_values,
    demo_dim_names,
)

if TYPE_CHECKING:
    from kinesym.promp.phase_estimation import PhaseEstimate

DEFAULT_NOISE = 1e-6  #: observation noise variance used by :meth:`ProMP.condition` (units^2)


class ProMP:
    """Probabilistic Movement Primitive over D DOFs with full cross-DOF weight covariance.

    Parameters
    ----------
    n_basis : int
        Basis functions per DOF, K >= 1.
    width : float
        RBF width in centre spacings (see :class:`~kinesym.promp.basis.RBFBasis`).
    ridge : float
        Per-sample ridge coefficient of the per-demo weight fit (standardized units), >= 0.
    prior_strength : float
        ``nu_0``: pseudo-demonstrations of the Normal–inverse-Wishart covariance prior (> 0).
        The default 2 gave ±2σ leave-one-out coverage closest to nominal on synthetic
        reach-to-grasp data (1 is sharper: lower NLL, coverage ~0.92; 4 is wider, ~0.96).
    dim_names : sequence of str, optional
        One name per DOF; default: the Demonstrations' channel names
        (:attr:`~kinesym.types.Demonstration.dim_names`), else
        :func:`~kinesym.promp.dataset.default_dim_names`.
    """

    def __init__(
        self,
        n_basis: int = 10,
        *,
        width: float = 1.0,
        ridge: float = 1e-6,
        prior_strength: float = 2.0,
        dim_names: Sequence[str] | None = None,
    ) -> None:
        self._basis = RBFBasis(n_basis, width)
        for name, value in (("ridge", ridge), ("prior_strength", prior_strength)):
            if isinstance(value, bool) or not isinstance(value, int | float | np.number) or not np.isfinite(value) or value < 0:
                raise InvalidParameterError(f"{name} must be a finite number >= 0, got {value!r}")
        if prior_strength == 0:
            raise InvalidParameterError("prior_strength must be > 0 (the covariance is rank-deficient otherwise)")
        self.n_basis = self._basis.n_basis
        self.width = self._basis.width
        self.ridge = float(ridge)
        self.prior_strength = float(prior_strength)
        self.dim_names = None if dim_names is None else tuple(str(n) for n in dim_names)
        self.conditioned_on: list[dict[str, Any]] = []

    # ------------------------------------------------------------------ fitting
    def fit(
        self,
        trajectories: Sequence[Any],
        durations: Sequence[float] | None = None,
        *,
        times: Sequence[np.ndarray] | None = None,
    ) -> ProMP:
        """Learn ``N(mu_w, Sigma_w)`` and ``Sigma_y`` from N demonstrations.

        Parameters
        ----------
        trajectories : sequence of array-like (T_i, D) or Demonstration, length N >= 2
            Each demo is mapped to phase [0, 1]; T_i >= 3 and may differ between demos.
        durations : sequence of float, length N, optional
            Duration of each demo in seconds (uniformly sampled). Default 1 s each.
        times : sequence of array (T_i,), optional
            Time stamps in seconds (overrides ``durations``). Taken from ``Demonstration.t``
            when the items are Demonstrations and neither is given.

        Returns
        -------
        self
        """
        data = self._standardized_weights(trajectories, durations, times)
        mean_std, cov_std = _fit.weight_distribution(data.weights, self.prior_strength)
        self._set_distribution(*data.to_original(mean_std, cov_std), *data.bookkeeping())
        return self

    def _standardized_weights(
        self, trajectories: Sequence[Any], durations: Sequence[float] | None, times: Sequence[np.ndarray] | None
    ) -> _fit.StandardizedWeights:
        """Validate demonstrations and fit their per-demo weights (steps 1–2 of :mod:`.fit`)."""
        arrays, demo_times = check_trajectories(trajectories)
        if times is None and durations is None and demo_times is not None:
            times = demo_times
        phases, dur = normalize_demonstrations([a.shape[0] for a in arrays], durations, times)
        n_dims = arrays[0].shape[1]
        names = self.dim_names or demo_dim_names(trajectories) or default_dim_names(n_dims)
        if len(names) != n_dims:
            raise DemonstrationError(f"dim_names has {len(names)} names for {n_dims} dims")
        return _fit.standardized_weights(self._basis, arrays, phases, self.ridge, dur, tuple(names))

    def _set_distribution(
        self,
        mean: np.ndarray,
        cov: np.ndarray,
        noise_var: np.ndarray,
        durations: np.ndarray,
        dim_names: Sequence[str],
        n_demos: int,
    ) -> None:
        """Install a weight distribution (original units) and its bookkeeping (a prior: unconditioned)."""
        self.weight_mean = mean
        self.weight_cov = 0.5 * (cov + cov.T)
        self.noise_var_ = noise_var
        self.durations_ = durations
        self.duration_mean_ = float(durations.mean())
        self.duration_std_ = float(durations.std(ddof=1)) if durations.shape[0] > 1 else 0.0
        self.n_demos_ = int(n_demos)
        self.n_dims_ = len(dim_names)
        self.dim_names_ = tuple(dim_names)
        self.conditioned_on = []

    def _require_fitted(self) -> None:
        if not hasattr(self, "weight_mean"):
            raise ModelNotFittedError("this ProMP is not fitted yet; call fit() or ProMP.load()")

    # ------------------------------------------------------------------ basics
    def basis(self, phases: np.ndarray | float) -> np.ndarray:
        """Basis activations at ``phases``, shape (n, K)."""
        return self._basis(phases)

    def dim_index(self, dims: Any) -> np.ndarray:
        """Indices of ``dims`` (ints or names from ``dim_names_``), shape (q,); validated."""
        self._require_fitted()
        return check_dims(dims, self.dim_names_)

    def _copy_with(self, mean: np.ndarray, cov: np.ndarray, record: dict[str, Any]) -> ProMP:
        new = object.__new__(ProMP)
        new.__dict__.update(self.__dict__)
        new.weight_mean, new.weight_cov = mean, cov
        new.conditioned_on = [*self.conditioned_on, record]
        new._update_cache = None
        return new

    def _updates(self) -> UpdateCache:
        """This model's cache of conditioning factors (:mod:`kinesym.promp.update_cache`)."""
        cache = self.__dict__.get("_update_cache")
        if cache is None:
            cache = self._update_cache = UpdateCache()
        return cache

    # ------------------------------------------------------------------ conditioning
    def condition(
        self,
        dims: Any,
        values: Any,
        phases: Any = 0.0,
        noise: Any = DEFAULT_NOISE,
    ) -> ProMP:
        """Posterior ProMP given observations of some DOFs at some phases.

        Exactly the Gaussian posterior of w under ``y = H w + eps``, ``eps ~ N(0, noise I)``,
        where each row of H is ``phi(z_j)^T`` in the block of one observed DOF.

        Parameters
        ----------
        dims : int, str or sequence of them
            Observed DOFs (indices or names).
        values : array-like, shape (q,) or (n, q)
            Observed values, q = len(dims); a (q,) vector is used at every phase.
        phases : float or array-like, shape (n,)
            Phases in [0, 1] of the observations.
        noise : float or array-like, shape (q,)
            Observation noise *variance* (> 0), per DOF if an array (units^2).

        Returns
        -------
        ProMP
            A new model; this one is unchanged.
        """
        return self._condition_with_evidence(dims, values, phases, noise)[0]

    def _condition_with_evidence(self, dims: Any, values: Any, phases: Any, noise: Any) -> tuple[ProMP, float]:
        """:meth:`condition` plus the log evidence of the observation (see ``gaussian_update``)."""
        self._require_fitted()
        idx = check_dims(dims, self.dim_names_)
        z = check_phases_in_range(phases)
        vals = check_values(values, z.shape[0], idx.shape[0])
        var = check_noise(noise, idx.shape[0])
        key = ("trajectory", idx.tobytes(), z.tobytes(), var.tobytes())
        update = self._updates().get(self.weight_mean, self.weight_cov, key, lambda: build_update(
            self.weight_mean, self.weight_cov, idx, self._basis(z), var, compress=z.shape[0] > self.n_basis))
        mean, evidence = update.apply(vals)
        record = {"mode": "trajectory", "dims": idx.tolist(), "n_phases": int(z.shape[0])}
        return self._copy_with(mean, update.cov_post, record), evidence

    def condition_context(self, values: Any, dims: Any = range(9), noise: Any = DEFAULT_NOISE) -> ProMP:
        """Static-context conditioning: each observed DOF as one number, not a trajectory.

        The context value of DOF d is its phase average ``c_d = integral_0^1 y_d(z) dz =
        phi_bar^T w_d`` (``phi_bar`` = :meth:`RBFBasis.mean_activation`); observing
        ``c = values`` with noise variance ``noise`` is one linear observation per DOF,
        independent of any phase. For a constant object state (the paper's 9 object dims)
        ``c_d`` is the object coordinate itself.

        Parameters
        ----------
        values : array-like, shape (q,)
        dims : int, str or sequence, default the 9 object dims
        noise : float or array-like, shape (q,)

        Returns
        -------
        ProMP
        """
        return self._condition_context_with_evidence(values, dims, noise)[0]

    def _condition_context_with_evidence(self, values: Any, dims: Any, noise: Any) -> tuple[ProMP, float]:
        """:meth:`condition_context` plus the log evidence of the context observation."""
        self._require_fitted()
        idx = check_dims(dims, self.dim_names_)
        vals = check_values(values, 1, idx.shape[0])
        var = check_noise(noise, idx.shape[0])
        key = ("context", idx.tobytes(), var.tobytes())
        update = self._updates().get(self.weight_mean, self.weight_cov, key, lambda: build_update(
            self.weight_mean, self.weight_cov, idx, self._basis.mean_activation()[None, :], var, compress=False))
        mean, evidence = update.apply(vals)
        record = {"mode": "context", "dims": idx.tolist(), "n_phases": 0}
        return self._copy_with(mean, update.cov_post, record), evidence

    def estimate_phase(self, dims: Any, times_s: Any, values: Any, **kwargs: Any) -> PhaseEstimate:
        """Speed factor and phase of a partially observed movement.

        Same as :func:`kinesym.promp.phase_estimation.estimate_phase` with ``promp=self``
        (keywords ``noise``, ``speeds``, ``t0_s``, ``n_grid``, ``n_refine``).
        """
        from kinesym.promp.phase_estimation import estimate_phase

        return estimate_phase(self, dims, times_s, values, **kwargs)

    # ------------------------------------------------------------------ trajectories
    def mean_trajectory(self, phases: Any) -> np.ndarray:
        """Mean ``y_d(z) = phi(z)^T mu_{w,d}`` per DOF (the paper's eq. 5), shape (n, D)."""
        self._require_fitted()
        return _traj.mean(self._basis(phases), self.weight_mean, self.n_dims_)

    def std_trajectory(self, phases: Any, *, include_noise: bool = True) -> np.ndarray:
        """Predictive standard deviation per DOF, shape (n, D); Sigma_y included by default."""
        self._require_fitted()
        var = _traj.variance(self._basis(phases), self.weight_cov, self.n_dims_)
        return np.sqrt(var + self.noise_var_ if include_noise else var)

    def cov_trajectory(self, phases: Any, *, include_noise: bool = True) -> np.ndarray:
        """Cross-DOF covariance of ``y(z)`` at each phase, shape (n, D, D)."""
        self._require_fitted()
        cov = _traj.covariance(self._basis(phases), self.weight_cov, self.n_dims_)
        if include_noise:
            cov[:, np.arange(self.n_dims_), np.arange(self.n_dims_)] += self.noise_var_
        return cov

    def mean_velocity(self, phases: Any, duration: float | None = None) -> np.ndarray:
        """Mean velocity in units per *second*, shape (n, D): ``dphi/dz @ mu_w / duration``.

        ``duration`` defaults to ``duration_mean_`` (s).
        """
        self._require_fitted()
        try:
            dur = self.duration_mean_ if duration is None else float(duration)
        except (TypeError, ValueError):
            dur = float("nan")
        if not np.isfinite(dur) or dur <= 0:
            raise InvalidParameterError(f"duration must be a positive number of seconds, got {duration!r}")
        return _traj.mean(self._basis.derivative(phases), self.weight_mean, self.n_dims_) / dur

    def sample(self, phases: Any, n_samples: int = 1, seed: int | None = 0, *, include_noise: bool = False) -> np.ndarray:
        """Draw trajectories ``y = Phi w``, ``w ~ N(mu_w, Sigma_w)``; shape (n_samples, n, D).

        With ``include_noise`` each step also gets independent ``N(0, Sigma_y)`` noise.
        """
        self._require_fitted()
        if isinstance(n_samples, bool) or not isinstance(n_samples, int | np.integer) or n_samples < 1:
            raise InvalidParameterError(f"n_samples must be an integer >= 1, got {n_samples!r}")
        rng = np.random.default_rng(seed)
        phi = self._basis(phases)
        root = _traj.psd_root(self.weight_cov)
        w = self.weight_mean + rng.standard_normal((n_samples, root.shape[1])) @ root.T
        out = np.einsum("nk,sdk->snd", phi, w.reshape(n_samples, self.n_dims_, self.n_basis))
        if include_noise:
            out += rng.standard_normal(out.shape) * np.sqrt(self.noise_var_)
        return out

    def log_likelihood(self, values: Any, phases: Any = None, dims: Any = None) -> float:
        """Log density (nats) of a (partial) trajectory under the predictive model.

        ``y = H w + eps`` with ``w ~ N(mu_w, Sigma_w)``, ``eps ~ N(0, Sigma_y)``, marginalized
        over w; evaluated with the matrix determinant lemma, so the cost does not grow with
        the number of steps beyond O(n K D).

        Parameters
        ----------
        values : array-like, shape (n, q)
        phases : array-like, shape (n,), optional
            Default ``linspace(0, 1, n)``.
        dims : sequence, optional
            The q DOFs in ``values``; default all D.
        """
        self._require_fitted()
        idx = np.arange(self.n_dims_) if dims is None else check_dims(dims, self.dim_names_)
        try:
            y = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise ConditioningError("values must be a numeric (n, q) array") from None
        if y.ndim != 2 or y.shape[1] != idx.shape[0]:
            raise ConditioningError(f"values must have shape (n, {idx.shape[0]}), got {y.shape}")
        z = np.linspace(0.0, 1.0, y.shape[0]) if phases is None else check_phases_in_range(phases)
        vals = check_values(y, z.shape[0], idx.shape[0])
        return _traj.log_likelihood(
            self._basis(z), vals, idx, self.weight_mean, self.weight_cov, self.noise_var_, self.n_basis
        )

    # ------------------------------------------------------------------ files
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the model as a versioned ``.npz`` (kind ``"promp"``), atomically."""
        from kinesym.promp.store import save_model

        self._require_fitted()
        return save_model(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> ProMP:
        """Read a model written by :meth:`save`; any defect raises ``ModelFileError``."""
        from kinesym.promp.store import load_model

        return load_model(path)

    def __repr__(self) -> str:
        state = f"D={self.n_dims_}, N={self.n_demos_}" if hasattr(self, "weight_mean") else "unfitted"
        return f"ProMP(n_basis={self.n_basis}, {state}, conditioned={len(self.conditioned_on)})"


def check_phases_in_range(phases: Any) -> np.ndarray:
    """Validate observation phases: finite, 1-D, within [0, 1]; shape (n,)."""
    if isinstance(phases, float | int) and not isinstance(phases, bool) and 0.0 <= phases <= 1.0:
        return np.array([float(phases)])  # fast path for one phase
    try:
        z = as_phases(phases)
    except InvalidParameterError as exc:
        raise ConditioningError(str(exc)) from None
    if np.any(z < 0.0) or np.any(z > 1.0):
        raise ConditioningError(f"phases must lie in [0, 1], got range [{z.min():.3g}, {z.max():.3g}]")
    return z
