"""The motion model of ``kinesym demo``: one ProMP or a mixture of ProMPs over ``[context, joints]``.

``model="promp"`` fits one :class:`~kinesym.promp.ProMP`. ``model="mixture"`` fits a
:class:`kinesym.promp.ProMPMixture` with ``n_components="auto"`` (the mixture of
Interaction Primitives, Ewerton et al. 2015). ``model="auto"`` fits the mixture and keeps it
only when its own held-out-likelihood choice of the number of components is more than one;
otherwise (one component, or no mixture implementation available) the single ProMP is used.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from kinesym.errors import InvalidParameterError
from kinesym.promp import ProMP


@dataclass(frozen=True)
class MotionModelInfo:
    """Which model was fitted and why (written into report.json as ``model``).

    Attributes
    ----------
    requested : str
        ``"promp"``, ``"mixture"`` or ``"auto"``.
    kind : str
        ``"promp"`` or ``"mixture"``: the model the reaches were conditioned on.
    n_components : int
    reason : str
    """

    requested: str
    kind: str
    n_components: int
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _mixture_class() -> Any:
    try:
        from kinesym.promp.mixture import ProMPMixture
    except ImportError:
        return None
    return ProMPMixture


def _n_components(mixture: Any) -> int:
    for name in ("n_components_", "n_components"):
        value = getattr(mixture, name, None)
        if isinstance(value, int | np.integer):
            return int(value)
    weights = getattr(mixture, "weights_", None)
    return int(np.size(weights)) if weights is not None else 1


def fit_motion_model(trajectories: list[np.ndarray], times: list[np.ndarray], *, kind: str, n_basis: int,
                     dim_names: tuple[str, ...], n_context: int, prior_strength: float = 2.0, seed: int = 0) -> tuple[Any, ProMP, MotionModelInfo]:
    """Fit the motion model of ``kind`` to ``[context, joints]`` trajectories.

    Parameters
    ----------
    trajectories : list of ndarray, each (T_i, c + J)
    times : list of ndarray, each (T_i,)
        Time stamps (s).
    kind : str
        ``"promp"``, ``"mixture"`` or ``"auto"``.
    n_basis : int
    dim_names : tuple of str
    prior_strength : float
        ``nu_0`` of the covariance prior (of each component, for a mixture).
    n_context : int
        The first ``n_context`` dims are the context the model will be conditioned on (the
        mixture scores its held-out demos by the joints' likelihood given them).
    seed : int
        Seed of the mixture's initializations and cross-validation folds.

    Returns
    -------
    model : ProMP or ProMPMixture
        The model to reach with.
    single : ProMP
        The single ProMP (fitted in every case: the prior drawn in ``demos.png``, a peer).
    info : MotionModelInfo
    """
    if kind not in ("promp", "mixture", "auto"):
        raise InvalidParameterError(f"model must be 'promp', 'mixture' or 'auto', got {kind!r}")
    single = ProMP(n_basis, prior_strength=prior_strength, dim_names=dim_names).fit(trajectories, times=times)
    if kind == "promp":
        return single, single, MotionModelInfo(kind, "promp", 1, "requested")
    Mixture = _mixture_class()
    if Mixture is None:
        if kind == "mixture":
            raise InvalidParameterError("model 'mixture' needs kinesym.promp.ProMPMixture, which is not available")
        return single, single, MotionModelInfo(kind, "promp", 1, "no mixture implementation available")
    mixture = Mixture(n_components="auto", n_basis=n_basis, prior_strength=prior_strength, dim_names=dim_names,
                      context_dims=list(range(n_context)), seed=seed).fit(trajectories, times=times)
    k = _n_components(mixture)
    if kind == "mixture":
        return mixture, single, MotionModelInfo(kind, "mixture", k, "requested; components by held-out likelihood")
    if k > 1:
        return mixture, single, MotionModelInfo(kind, "mixture", k, f"held-out likelihood prefers {k} components")
    return single, single, MotionModelInfo(kind, "promp", 1, "held-out likelihood prefers one component")


def loo_end_errors(trajectories: list[np.ndarray], times: list[np.ndarray], targets: np.ndarray, n_context: int, *,
                   n_basis: int, fk: Callable[[np.ndarray], np.ndarray], lower: np.ndarray, upper: np.ndarray,
                   noise: float, prior_strength: float = 2.0) -> np.ndarray:
    """Leave-one-out kinematic end errors of a single ProMP over ``[context, joints]``.

    For each demonstration i the ProMP is fitted on the others and conditioned on demo i's
    context (its first ``n_context`` dims); the error is the distance of the forward kinematics
    of the conditioned final joints (clipped to the limits) from demo i's grasp target.

    Parameters
    ----------
    trajectories, times : list, length N
        As for :func:`fit_motion_model`.
    targets : array, shape (N, 3)
        Grasp targets (world, m).
    n_context : int
    n_basis : int
    fk : callable
        ``fk(q (J,)) -> grasp point (3,)``.
    lower, upper : array, shape (J,)
        Joint limits (rad).
    noise : float
        Conditioning noise variance.
    prior_strength : float

    Returns
    -------
    errors : ndarray, shape (N,)
        Metres.
    """
    errors = np.empty(len(trajectories))
    for i in range(len(trajectories)):
        rest = [k for k in range(len(trajectories)) if k != i]
        model = ProMP(n_basis, prior_strength=prior_strength).fit([trajectories[k] for k in rest], times=[times[k] for k in rest])
        post = model.condition_context(trajectories[i][0, :n_context], dims=range(n_context), noise=noise)
        q_end = post.mean_trajectory(np.array([1.0]))[0, n_context:]
        errors[i] = float(np.linalg.norm(fk(np.clip(q_end, lower, upper)) - targets[i]))
    return errors
