"""kinesym.promp — demonstrations → Interaction ProMP → conditioned robot trajectory.

The paper's §II-A (eq. 4–6): a multi-dimensional ProMP over the 16-D object–robot state
``y_t = [obj_c_xyz, obj_g1_xyz, obj_g2_xyz, q1..q7]``; conditioning the weight distribution on
a perceived object gives the arm's trajectory distribution.

Typical use (names are stable; other stages rely on them)::

    from kinesym.promp import ProMP, load_demonstrations

    demos = load_demonstrations("demos.npz")            # list[Demonstration]
    model = ProMP(n_basis=10).fit(demos)                 # or (T_i, 16) arrays + durations=
    post = model.condition(range(9), state9, phases=0.0, noise=1e-6)
    z = np.linspace(0, 1, 200)
    joints = post.mean_trajectory(z)[:, 9:]              # (200, 7) rad
    band = post.std_trajectory(z)[:, 9:]                 # predictive std (Sigma_y included)
    seconds = model.duration_mean_                       # ± model.duration_std_

**Default conditioning for a perceived (static) object:** observe its 9 dims once, at phase 0
(``condition(range(9), state9, phases=0.0)``). Measured leave-one-out (fit on 17 demos,
predict the held-out demo's joints from its object) on synthetic reach-to-grasp data
(``benchmarks/promp_bench.py``; 18 demos, 3 seeds, default ``prior_strength=2``): ±2σ
coverage of the held-out joints 0.94 (nominal 0.954) and mean Gaussian NLL -1.56 nats for
phase-0 conditioning, versus 0.91 / -1.54 for the static-context mode
:meth:`ProMP.condition_context`, and 0.91 for the same state observed at 100 phases with
independent noise (which over-counts one measurement). Static context is ~3 % more accurate
(RMSE 0.083 vs 0.086 rad) but over-confident, so the calibrated phase-0 mode is the default.

**Interaction ProMP with phase estimation** (human dims observed while they move; Maeda et
al., IJRR 2017). Each camera frame::

    from kinesym.promp import estimate_phase
    from kinesym.promp.online import blend_trajectory, condition_on_estimate, trajectory_at_times

    est = estimate_phase(model, hand_dims, times_s, hand_xyz, noise=1e-4)   # NaN rows = missed
    post = condition_on_estimate(model, hand_dims, hand_xyz, est, noise=1e-4)
    t_plan = est.t0_s + est.duration_s * np.linspace(0, 1, 100)
    q_plan = trajectory_at_times(post, est, t_plan, robot_dims)            # (100, 7)
    t, q = blend_trajectory(t_now, q_cmd, qd_cmd, t_plan, q_plan, blend_s=0.2)

``est.speed`` is the speed factor (searched in 0.6–1.6x of ``model.duration_mean_``),
``est.phase_now`` the phase at the last time stamp, ``est.phases`` one per row.
``kinesym.promp.online.update`` does the first two lines in one call.

**Mixture of ProMPs for a large workspace** (Ewerton et al. 2015; Maeda et al. 2017: a
Gaussian mixture over the weights, each component conditioned and gated by its
responsibility for the observed dims). Same shape of API as :class:`ProMP`::

    from kinesym.promp import ProMPMixture, load_motion_model

    mix = ProMPMixture("auto", n_basis=10, context_dims=range(9), seed=0).fit(demos)  # or an int M
    mix.n_components_, mix.gating_, mix.selection_   # chosen M, mixing weights, the scores behind "auto"
    post = mix.condition(range(9), state9, phases=0.0, noise=1e-6)   # a ProMPMixture again
    joints = post.mean_trajectory(z)[:, 9:]          # mixture mean
    band = post.std_trajectory(z)[:, 9:]             # moment-matched std (Sigma_y included)
    best = post.most_probable()                      # ProMP: the best component's posterior
    p_k = mix.responsibilities(range(9), state9)     # (M,) = post.gating_
    mix.save("mix.npz"); model = load_motion_model("mix.npz")   # ProMP or ProMPMixture, by file kind

``"auto"`` picks M by 5-fold held-out likelihood, not BIC (BIC always chose M = 1 with 36
demos; see :mod:`kinesym.promp.mixture_select`); pass ``context_dims`` = the dims you will
condition on so the held-out score is the *prediction* of the other dims. A one-component
mixture is the ProMP (equal to 1e-8). ``condition_context``, ``cov_trajectory``,
``mean_velocity`` and ``log_likelihood`` work as on :class:`ProMP`.
"""

from collections.abc import Sequence
from typing import Any

from kinesym.promp.basis import RBFBasis
from kinesym.promp.dataset import (
    OBJECT_ROBOT_DIM_NAMES,
    default_dim_names,
    load_demonstrations,
    save_demonstrations,
)
from kinesym.promp.mixture import ProMPMixture
from kinesym.promp.mixture_store import load_motion_model
from kinesym.promp.model import DEFAULT_NOISE, ProMP
from kinesym.promp.phase import estimate_duration, phases_from_times
from kinesym.promp.phase_estimation import PhaseEstimate, estimate_phase
from kinesym.types import Demonstration
from kinesym.validate.params import check_keywords


def fit_demonstrations(demos: Sequence[Demonstration], n_basis: int = 10, **kwargs: Any) -> ProMP:
    """Fit a :class:`ProMP` to a list of :class:`~kinesym.types.Demonstration`.

    Uses ``Demonstration.as_array()`` (T, 9 + J) and the demos' time stamps ``t`` (seconds);
    extra keyword arguments go to the :class:`ProMP` constructor.
    """
    return ProMP(n_basis, **check_keywords(ProMP, kwargs, where="ProMP()")).fit(demos)


__all__ = [
    "DEFAULT_NOISE",
    "OBJECT_ROBOT_DIM_NAMES",
    "PhaseEstimate",
    "ProMP",
    "ProMPMixture",
    "RBFBasis",
    "default_dim_names",
    "estimate_duration",
    "estimate_phase",
    "fit_demonstrations",
    "load_demonstrations",
    "load_motion_model",
    "phases_from_times",
    "save_demonstrations",
]
