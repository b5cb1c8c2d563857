"""A mixture of (Interaction) ProMPs: several linear-Gaussian ProMPs gated by responsibility.

A single ProMP conditions the joints *linearly* on the object; over a large workspace the
joints curve (the IK is nonlinear), so one Gaussian over the weights is too coarse. The
mixture of Interaction Primitives (Ewerton et al., ICRA 2015; Maeda et al., Auton. Robots
2017) fits ``p(w) = sum_k pi_k N(w | mu_k, Sigma_k)`` by EM (:mod:`.mixture_em`) and conditions
each component ProMP on the observation, gating them by their responsibility for it:

    p(w | y) = sum_k pi'_k N(w | mu'_k, Sigma'_k),
    pi'_k ∝ pi_k N(y | H mu_k, H Sigma_k H^T + R)       (Bayes; normalized by log-sum-exp)

where ``(mu'_k, Sigma'_k)`` is exactly :meth:`ProMP.condition` of component k (the same code).
The conditioned result is again a :class:`ProMPMixture`; its trajectory moments are the
mixture's moments (``mean = sum pi'_k m_k``, ``var = sum pi'_k (v_k + m_k^2) - mean^2``), and
:meth:`most_probable` returns the best component's posterior ProMP. With one component the
mixture *is* the ProMP (same weights, same posterior).

**Posture families** (``partition="trajectories"``, and a candidate of ``"auto"``): the
components are the clusters of the demos' standardized trajectories of the non-context dims
(:mod:`.mixture_cluster`), and conditioning on exactly the context dims (the object) first asks
the *context gate* for the responsibilities, ``pi'_k = p(k | context)`` (a softmax fitted to
the clusters, :mod:`.mixture_gate`: a family switch is sharp, which Gaussian evidence is not),
then conditions each component as above. Any other observation, or a second one, is gated by
its evidence as above.

**Choosing K** (``n_components="auto"``): cross-validated held-out *predictive* likelihood,
not BIC — see :mod:`.mixture_select` (with ``context_dims`` the held-out log density of the
other dims given the context, i.e. what the model is used for). Every (M, partition) pair
competes; ``selection_`` of a fitted model holds the scores, the BIC and the winner.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from kinesym.blas import small_blas
from kinesym.errors import DemonstrationError, InvalidParameterError, ModelNotFittedError
from kinesym.promp import mixture_em as _em
from kinesym.promp import mixture_select as _select
from kinesym.promp.fit import prior_target
from kinesym.promp.mixture_cluster import family_responsibilities, trajectory_features
from kinesym.promp.mixture_em import log_sum_exp
from kinesym.promp.mixture_gate import fit_gate
from kinesym.promp.mixture_select import select_components
from kinesym.promp.mixture_store import PARTITION_CHOICES
from kinesym.promp.model import DEFAULT_NOISE, ProMP
from kinesym.promp.validate import check_dims

#: Upper bounds on the sizes that drive the EM's work (checked in the constructor, before any fit).
MAX_COMPONENTS = 100
MAX_INIT = 1000
MAX_ITER = 100_000


class ProMPMixture:
    """Gaussian mixture of ProMPs over the stacked basis weights (module docstring).

    Parameters
    ----------
    n_components : int or "auto"
        Number of components M >= 1, or chosen by held-out likelihood.
    n_basis, width, ridge, prior_strength, dim_names
        As for :class:`ProMP` (shared by all components; ``prior_strength`` regularizes each
        component's covariance).
    context_dims : int, str or sequence, optional
        The dims the model will be conditioned on (e.g. ``range(9)``, the object). Then
        ``"auto"`` scores held-out demos by ``log p(w_rest | w_context)`` (the prediction the
        model is for) instead of ``log p(w)``.
    pooling : float
        Pseudo-demonstrations of the all-demo ProMP covariance a component borrows per demo it
        does not own (>= 0; see :mod:`.mixture_em`). 0 = independent components.
    max_components : int
        Largest M tried by ``"auto"``.
    n_init : int
        Seeded k-means++ initializations of EM (the best penalized likelihood wins).
    max_iter : int
        EM iterations per initialization.
    seed : int
        Seed of the initializations and of the cross-validation folds.
    partition : {"auto", "weights", "trajectories"}
        How the components are found: ``"weights"``, EM over the standardized weights
        (:mod:`.mixture_em`); ``"trajectories"``, posture families clustered on the standardized
        trajectories of the non-context dims, then one ProMP M-step (:mod:`.mixture_cluster`);
        ``"auto"``, with ``n_components="auto"`` every (M, partition) pair competes on the
        held-out score (:mod:`.mixture_select`), with a fixed M the weights' EM.

    Attributes
    ----------
    gate_ : ContextGate or None
        After fitting: the context gate of a family mixture with ``context_dims``
        (:mod:`.mixture_gate`), else None (gating by the evidence).
    selection_ : dict or None
        The scores of ``"auto"`` (``heldout_loglik_per_demo``, ``..._by_partition``, ``bic``,
        ``chosen``, ``partition``).
    """

    def __init__(
        self,
        n_components: int | str = "auto",
        n_basis: int = 10,
        *,
        width: float = 1.0,
        ridge: float = 1e-6,
        prior_strength: float = 2.0,
        dim_names: Sequence[str] | None = None,
        context_dims: Any = None,
        pooling: float = 0.2,
        max_components: int = 4,
        n_init: int = 5,
        max_iter: int = 300,
        seed: int = 0,
        partition: str = "auto",
    ) -> None:
        if not (n_components == "auto" or _is_count(n_components)):
            raise InvalidParameterError(f"n_components must be an integer >= 1 or 'auto', got {n_components!r}")
        for name, value, most in (("max_components", max_components, MAX_COMPONENTS), ("n_init", n_init, MAX_INIT),
                                  ("max_iter", max_iter, MAX_ITER)):
            if not _is_count(value) or value > most:
                raise InvalidParameterError(f"{name} must be an integer in 1..{most}, got {value!r}"[:200])
        if n_components != "auto" and n_components > MAX_COMPONENTS:
            raise InvalidParameterError(f"n_components must be at most {MAX_COMPONENTS}, got {n_components}")
        if isinstance(pooling, bool) or not isinstance(pooling, int | float | np.number) or not 0 <= pooling < np.inf:
            raise InvalidParameterError(f"pooling must be a finite number >= 0, got {pooling!r}")
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
            raise InvalidParameterError(f"seed must be an integer, got {seed!r}")
        if partition not in PARTITION_CHOICES:
            raise InvalidParameterError(f"partition must be one of {', '.join(PARTITION_CHOICES)}, got {partition!r}"[:200])
        self.partition = partition
        self._template = ProMP(n_basis, width=width, ridge=ridge, prior_strength=prior_strength, dim_names=dim_names)
        self.n_components = n_components if n_components == "auto" else int(n_components)
        self.n_basis, self.width = self._template.n_basis, self._template.width
        self.ridge, self.prior_strength = self._template.ridge, self._template.prior_strength
        self.context_dims = None if context_dims is None else (
            list(context_dims) if not isinstance(context_dims, str | int) else [context_dims])
        self.pooling = float(pooling)
        self.max_components, self.n_init, self.max_iter, self.seed = int(max_components), int(n_init), int(max_iter), int(seed)
        self.conditioned_on: list[dict[str, Any]] = []

    # ------------------------------------------------------------------ fitting
    @small_blas  # hundreds of small factorizations: BLAS threads only contend on a busy machine
    def fit(
        self,
        trajectories: Sequence[Any],
        durations: Sequence[float] | None = None,
        *,
        times: Sequence[np.ndarray] | None = None,
    ) -> ProMPMixture:
        """Learn the mixture from N demonstrations (same inputs as :meth:`ProMP.fit`).

        Raises
        ------
        DemonstrationError
            Bad demonstrations, or fewer demos than ``n_components``.
        """
        data = self._template._standardized_weights(trajectories, durations, times)
        if self.context_dims is not None:  # names -> indices (validated; stored so in files)
            self.context_dims = check_dims(self.context_dims, data.dim_names).tolist()
        n, d, k = data.weights.shape
        flat = data.weights.reshape(n, d * k)
        rng = np.random.default_rng(self.seed)
        if self.n_components == "auto":
            m, fit, gate, sub, self.selection_ = select_components(
                data.weights, data.dim_names, self._template._basis, data.noise_var / data.scale**2,
                context_dims=self.context_dims, prior_strength=self.prior_strength, pooling=self.pooling,
                max_components=self.max_components, n_init=self.n_init, max_iter=self.max_iter, rng=rng,
                partitions=_select.PARTITIONS if self.partition == "auto" else (self.partition,),
                cluster_rng=np.random.default_rng([self.seed, 1]), scale=data.scale)
        else:
            m = self.n_components
            if m > n:
                raise DemonstrationError(f"{m} components need at least {m} demonstrations, got {n}")
            self.selection_, gate = None, None
            sub = _em.make_subspace(flat, prior_target(data.weights), k)
            if self.partition == "trajectories":
                dims = np.setdiff1d(np.arange(d), self.context_dims or [])
                features = trajectory_features(data.weights, self._template._basis, dims)
                resp = family_responsibilities(features, m, np.random.default_rng([self.seed, 1]), n_init=self.n_init)
                fit = _em.from_responsibilities(sub.coordinates(flat), resp, sub, self.prior_strength, self.pooling)
                if self.context_dims:
                    ctx = np.asarray(self.context_dims)
                    gate = fit_gate(ctx, data.weights[:, ctx, :] @ self._template._basis(0.0)[0], resp,
                                    data.scale[ctx])
            else:
                fit = _em.fit_mixture(sub.coordinates(flat), sub, m, self.prior_strength, pooling=self.pooling,
                                      rng=rng, n_init=self.n_init, max_iter=self.max_iter)
        means, covs = fit.full(sub)
        components = []
        for j in range(m):
            comp = copy.copy(self._template)
            comp._set_distribution(*data.to_original(means[j], covs[j]), *data.bookkeeping())
            components.append(comp)
        self.gate_ = None if gate is None else gate.rescaled(data.offset[gate.dims], data.scale[gate.dims])
        self._install(components, fit.gating, [])
        self.em_ = {"n_iter": fit.n_iter, "converged": fit.converged, "log_likelihood": fit.log_likelihood}
        return self

    def _install(self, components: list[ProMP], gating: np.ndarray, records: list[dict[str, Any]]) -> None:
        first = components[0]
        self.components_ = components
        self.gating_ = np.asarray(gating, dtype=float)
        self.n_components_ = len(components)
        for name in ("noise_var_", "durations_", "duration_mean_", "duration_std_", "n_demos_", "n_dims_", "dim_names_"):
            setattr(self, name, getattr(first, name))
        self.conditioned_on = records

    def _require_fitted(self) -> None:
        if not hasattr(self, "components_"):
            raise ModelNotFittedError("this ProMPMixture is not fitted yet; call fit() or ProMPMixture.load()")

    def _copy_with(self, components: list[ProMP], gating: np.ndarray, record: dict[str, Any]) -> ProMPMixture:
        new = object.__new__(ProMPMixture)
        new.__dict__.update(self.__dict__)
        new._install(components, gating, [*self.conditioned_on, record])
        return new

    # ------------------------------------------------------------------ conditioning
    def condition(self, dims: Any, values: Any, phases: Any = 0.0, noise: Any = DEFAULT_NOISE) -> ProMPMixture:
        """Posterior mixture given observations of some DOFs at some phases.

        Each component is conditioned by :meth:`ProMP.condition`; the gating becomes
        ``pi'_k ∝ pi_k p(y | component k)`` (module docstring). Arguments as for
        :meth:`ProMP.condition`.

        Returns
        -------
        ProMPMixture
            A new mixture; this one is unchanged.
        """
        self._require_fitted()
        results = [c._condition_with_evidence(dims, values, phases, noise) for c in self.components_]
        gated = np.size(phases) == 1 and self._gates(dims)
        return self._gate(results, results[0][0].conditioned_on[-1], values if gated else None)

    def condition_context(self, values: Any, dims: Any = range(9), noise: Any = DEFAULT_NOISE) -> ProMPMixture:
        """Static-context conditioning of every component (:meth:`ProMP.condition_context`), gated."""
        self._require_fitted()
        results = [c._condition_context_with_evidence(values, dims, noise) for c in self.components_]
        return self._gate(results, results[0][0].conditioned_on[-1], values if self._gates(dims) else None)

    def _gates(self, dims: Any) -> bool:
        """Whether an observation of ``dims`` is the context gate's: exactly its dims, on the unconditioned model."""
        gate = getattr(self, "gate_", None)
        if gate is None or self.conditioned_on:
            return False
        idx = self.dim_index(dims)
        return idx.shape == gate.dims.shape and bool(np.all(idx == gate.dims))

    def _gate(self, results: list[tuple[ProMP, float]], record: dict[str, Any], context: Any = None) -> ProMPMixture:
        if context is not None:  # p(k | context) of the gate (mixture_gate), then each component's conditional
            values = np.asarray(context, dtype=float).reshape(-1)
            log_post = self.gate_.log_probs(values)
        else:
            log_post = np.log(np.maximum(self.gating_, 1e-300)) + np.array([ev for _, ev in results])
        gating = np.exp(log_post - log_sum_exp(log_post))
        return self._copy_with([p for p, _ in results], gating, {**record, "gating": gating.tolist()})

    def responsibilities(self, dims: Any, values: Any, phases: Any = 0.0, noise: Any = DEFAULT_NOISE) -> np.ndarray:
        """Posterior component probabilities ``p(k | y)`` for an observation, shape (M,), sum 1."""
        return self.condition(dims, values, phases, noise).gating_

    def most_probable(self) -> ProMP:
        """The component with the largest gating weight (after conditioning: its posterior)."""
        self._require_fitted()
        return self.components_[int(np.argmax(self.gating_))]

    # ------------------------------------------------------------------ trajectories
    def mean_trajectory(self, phases: Any) -> np.ndarray:
        """Mixture mean ``sum_k pi_k E_k[y(z)]``, shape (n, D)."""
        self._require_fitted()
        return np.einsum("k,knd->nd", self.gating_, np.array([c.mean_trajectory(phases) for c in self.components_]))

    def std_trajectory(self, phases: Any, *, include_noise: bool = True) -> np.ndarray:
        """Moment-matched std ``sqrt(sum_k pi_k (v_k + m_k^2) - m^2)`` per DOF, shape (n, D)."""
        self._require_fitted()
        means = np.array([c.mean_trajectory(phases) for c in self.components_])
        var = np.array([c.std_trajectory(phases, include_noise=include_noise) ** 2 for c in self.components_])
        mean = np.einsum("k,knd->nd", self.gating_, means)
        spread = np.einsum("k,knd->nd", self.gating_, (means - mean) ** 2)
        return np.sqrt(np.einsum("k,knd->nd", self.gating_, var) + spread)

    def cov_trajectory(self, phases: Any, *, include_noise: bool = True) -> np.ndarray:
        """Moment-matched cross-DOF covariance at each phase, shape (n, D, D)."""
        self._require_fitted()
        means = np.array([c.mean_trajectory(phases) for c in self.components_])
        mean = np.einsum("k,knd->nd", self.gating_, means)
        out = np.zeros((*mean.shape, mean.shape[1]))
        for g, comp, m in zip(self.gating_, self.components_, means, strict=True):
            dev = m - mean
            out += g * (comp.cov_trajectory(phases, include_noise=include_noise) + dev[:, :, None] * dev[:, None, :])
        return out

    def mean_velocity(self, phases: Any, duration: float | None = None) -> np.ndarray:
        """Mixture mean velocity (units/s), shape (n, D); see :meth:`ProMP.mean_velocity`."""
        self._require_fitted()
        return np.einsum("k,knd->nd", self.gating_,
                         np.array([c.mean_velocity(phases, duration) for c in self.components_]))

    def log_likelihood(self, values: Any, phases: Any = None, dims: Any = None) -> float:
        """``log sum_k pi_k p_k(values)`` (nats); arguments as :meth:`ProMP.log_likelihood`."""
        self._require_fitted()
        terms = [np.log(max(g, 1e-300)) + c.log_likelihood(values, phases, dims)
                 for g, c in zip(self.gating_, self.components_, strict=True)]
        return float(log_sum_exp(terms))

    def basis(self, phases: np.ndarray | float) -> np.ndarray:
        """Basis activations at ``phases``, shape (n, K) (shared by the components)."""
        return self._template.basis(phases)

    def dim_index(self, dims: Any) -> np.ndarray:
        """Indices of ``dims`` (ints or names), shape (q,); validated."""
        self._require_fitted()
        return self.components_[0].dim_index(dims)

    # ------------------------------------------------------------------ files
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the mixture as a versioned ``.npz`` (kind ``"promp-mixture"``), atomically."""
        from kinesym.promp.mixture_store import save_mixture

        self._require_fitted()
        return save_mixture(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> ProMPMixture:
        """Read a mixture written by :meth:`save`; any defect raises ``ModelFileError``."""
        from kinesym.promp.mixture_store import load_mixture

        return load_mixture(path)

    def __repr__(self) -> str:
        if not hasattr(self, "components_"):
            return f"ProMPMixture(n_components={self.n_components!r}, n_basis={self.n_basis}, unfitted)"
        gating = ", ".join(f"{g:.2f}" for g in self.gating_)
        return (f"ProMPMixture(M={self.n_components_}, n_basis={self.n_basis}, D={self.n_dims_}, "
                f"N={self.n_demos_}, gating=[{gating}], conditioned={len(self.conditioned_on)})")


def _is_count(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | np.integer) and value >= 1
