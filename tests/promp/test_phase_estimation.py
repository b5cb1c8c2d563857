"""Phase/speed estimation of a partially observed movement, conditioning at the estimated phases,
and the trajectory blend (Interaction ProMP, Maeda et al. IJRR 2017)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from kinesym.errors import (
    ConditioningError,
    InvalidParameterError,
    KinesymError,
    PhaseEstimationError,
)
from kinesym.promp import ProMP, estimate_phase
from kinesym.promp.online import (
    blend_trajectory,
    condition_on_estimate,
    trajectory_at_times,
    update,
)
from kinesym.promp.synthetic_handover import DIM_NAMES, HAND_DIMS, handover_demos, handover_motion

HAND = list(HAND_DIMS)


@pytest.fixture(scope="module")
def model() -> ProMP:
    demos = handover_demos(18, seed=1)
    return ProMP(n_basis=8, dim_names=DIM_NAMES).fit([d.states for d in demos], times=[d.t for d in demos])


def _motion(model: ProMP, speed: float, seed: int):
    return handover_motion(np.random.default_rng(seed), speed, nominal_s=model.duration_mean_, noise_std=2e-3)


@pytest.mark.parametrize("speed", [0.7, 1.0, 1.45])
@pytest.mark.parametrize("missing", ["none", "half", "sparse"])
def test_recovers_known_time_scaling(model, speed, missing):
    """Six unseen motions at a known speed, 60 % observed; some frames lost."""
    phase_err, speed_err, nominal_err = [], [], []
    for seed in range(6):
        motion = _motion(model, speed, seed=100 + seed)
        n = int(0.6 * motion.t.shape[0])
        t, hand = motion.t[:n], motion.states[:n, :3].copy()
        if missing == "half":  # half the frames lost at random
            hand[np.random.default_rng(seed).permutation(n)[: n // 2]] = np.nan
        elif missing == "sparse":  # every 4th frame seen
            keep = np.zeros(n, bool)
            keep[::4] = True
            hand[~keep] = np.nan
        est = estimate_phase(model, HAND, t, hand)
        true_now = t[-1] / motion.duration_s
        phase_err.append(abs(est.phase_now - true_now))
        speed_err.append(abs(est.speed / speed - 1.0))
        nominal_err.append(abs(t[-1] / model.duration_mean_ - true_now))
        np.testing.assert_allclose(est.phases, np.clip(t / est.duration_s, 0, 1))
        assert est.used.sum() == np.isfinite(hand[:, 0]).sum()
        assert est.duration_s == pytest.approx(model.duration_mean_ / est.speed)
    assert np.median(phase_err) < 0.03
    assert np.median(speed_err) < 0.05
    if speed != 1.0:  # far better than assuming the nominal speed
        assert np.median(phase_err) < 0.25 * np.median(nominal_err)


def test_candidate_likelihoods_equal_the_dense_gaussian_density(model):
    motion = _motion(model, 1.2, seed=9)
    t, hand = motion.t[:20], motion.states[:20, :3].copy()
    hand[[3, 7, 8]] = np.nan
    est = estimate_phase(model, HAND, t, hand, noise=2e-4)
    k = model.n_basis
    cols = np.concatenate([np.arange(d * k, (d + 1) * k) for d in HAND])
    mu, sigma = model.weight_mean[cols], model.weight_cov[np.ix_(cols, cols)]
    used = np.isfinite(hand[:, 0])
    for speed, ll in list(zip(est.candidate_speeds, est.candidate_log_likelihoods, strict=True))[::5]:
        phi = model.basis(np.minimum(speed * t[used] / model.duration_mean_, 1.0))
        H = np.kron(np.eye(3), phi)  # dim-major rows: all phases of dim 0, then dim 1, ...
        R = np.diag(np.repeat(model.noise_var_[HAND] + 2e-4, phi.shape[0]))
        y = hand[used].T.reshape(-1)
        ref = multivariate_normal(H @ mu, H @ sigma @ H.T + R).logpdf(y)
        assert ll == pytest.approx(ref, rel=1e-9, abs=1e-6)
    assert est.log_likelihood == pytest.approx(est.candidate_log_likelihoods.max())


def test_method_equals_function_and_update_combines_both_steps(model):
    motion = _motion(model, 0.9, seed=2)
    t, hand = motion.t[:25], motion.states[:25, :3]
    a = model.estimate_phase(HAND, t, hand, speeds=(0.7, 1.3))
    b = estimate_phase(model, ["hand_x", "hand_y", "hand_z"], t, hand, speeds=(0.7, 1.3))
    assert a.speed == b.speed and a.phase_now == b.phase_now
    est, post = update(model, HAND, t, hand)
    ref = condition_on_estimate(model, HAND, hand, est)
    np.testing.assert_array_equal(post.weight_mean, ref.weight_mean)


def test_t0_shifts_the_clock(model):
    motion = _motion(model, 1.3, seed=3)
    t, hand = motion.t[:30], motion.states[:30, :3]
    a = estimate_phase(model, HAND, t, hand)
    b = estimate_phase(model, HAND, t + 2.5, hand, t0_s=2.5)
    assert a.speed == pytest.approx(b.speed, abs=1e-9) and b.t0_s == 2.5
    np.testing.assert_allclose(a.phases, b.phases, atol=1e-9)


def test_conditioning_at_estimated_phases_equals_closed_form_gaussian(model):
    """Robot dims given a partial human trajectory: information-form posterior, dense inverses."""
    motion = _motion(model, 1.1, seed=5)
    n = 18
    t, hand = motion.t[:n], motion.states[:n, :3].copy()
    hand[::3] = np.nan
    est = estimate_phase(model, HAND, t, hand, noise=1e-4)
    post = condition_on_estimate(model, HAND, hand, est, noise=1e-4)
    used = np.isfinite(hand[:, 0])
    phi = model.basis(est.phases[used])
    k, d = model.n_basis, model.n_dims_
    H = np.zeros((3 * phi.shape[0], d * k))
    for j, dim in enumerate(HAND):
        H[j * phi.shape[0]:(j + 1) * phi.shape[0], dim * k:(dim + 1) * k] = phi
    r_inv = np.diag(1.0 / np.repeat(model.noise_var_[HAND] + 1e-4, phi.shape[0]))
    y = hand[used].T.reshape(-1)
    prec = np.linalg.inv(model.weight_cov)
    cov = np.linalg.inv(prec + H.T @ r_inv @ H)
    mean = cov @ (prec @ model.weight_mean + H.T @ r_inv @ y)
    np.testing.assert_allclose(post.weight_mean, mean, atol=1e-6 * np.abs(mean).max())
    np.testing.assert_allclose(post.weight_cov, cov, atol=1e-6 * np.abs(cov).max())
    # and the conditioned robot plan is closer to the truth than the prior mean
    z = motion.phases
    truth = motion.states[:, 3:]
    plan = trajectory_at_times(post, est, motion.t, list(range(3, 10)))
    prior = model.mean_trajectory(z)[:, 3:]
    assert np.sqrt(np.mean((plan - truth) ** 2)) < np.sqrt(np.mean((prior - truth) ** 2))


def test_blend_is_continuous_in_position_and_velocity():
    new_t = np.linspace(0.0, 2.0, 401)
    new_q = np.stack([np.sin(new_t), 0.3 * new_t**2, np.cos(2 * new_t)], axis=1)
    new_qd = np.stack([np.cos(new_t), 0.6 * new_t, -2 * np.sin(2 * new_t)], axis=1)
    t_now, blend = 0.73, 0.3
    q_old, qd_old = np.array([0.9, -0.2, 0.1]), np.array([-1.0, 0.5, 2.0])
    t, q, qd = blend_trajectory(t_now, q_old, qd_old, new_t, new_q, blend, new_qd=new_qd, return_velocity=True)
    assert t[0] == t_now and np.all(np.diff(t) > 0)
    np.testing.assert_array_equal(q[0], q_old)
    np.testing.assert_array_equal(qd[0], qd_old)
    # the one-sided finite difference at t_now matches the old velocity (no velocity jump)
    dt = t[1] - t[0]
    np.testing.assert_allclose((q[1] - q[0]) / dt, qd_old, atol=0.05)
    # the returned velocity is the derivative of the returned positions everywhere
    np.testing.assert_allclose(np.gradient(q, t, axis=0)[1:-1], qd[1:-1], atol=0.02)
    # and the steps never jump: no position increment larger than the velocities allow
    assert np.max(np.abs(np.diff(q, axis=0))) < 1.1 * np.max(np.abs(qd)) * np.max(np.diff(t))
    after = t >= t_now + blend
    np.testing.assert_allclose(q[after], np.stack([np.interp(t[after], new_t, c) for c in new_q.T], 1), atol=1e-12)
    np.testing.assert_allclose(qd[after], np.stack([np.interp(t[after], new_t, c) for c in new_qd.T], 1), atol=1e-12)


def test_blend_after_the_new_trajectory_ended_holds_its_end():
    new_t = np.linspace(0.0, 1.0, 11)
    new_q = np.linspace(0.0, 1.0, 11)[:, None]
    t, q, qd = blend_trajectory(1.5, [0.5], [0.2], new_t, new_q, 0.4, return_velocity=True)
    assert t[-1] == pytest.approx(1.9)
    assert q[0, 0] == 0.5 and qd[0, 0] == 0.2
    assert q[-1, 0] == pytest.approx(1.0) and qd[-1, 0] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"speeds": (0.0, 1.6)}, PhaseEstimationError),
        ({"speeds": (1.6, 0.6)}, PhaseEstimationError),
        ({"speeds": (0.6, np.nan)}, PhaseEstimationError),
        ({"speeds": (0.6, 1.0, 1.6)}, PhaseEstimationError),
        ({"speeds": "fast"}, PhaseEstimationError),
        ({"n_grid": 2}, PhaseEstimationError),
        ({"t0_s": np.inf}, PhaseEstimationError),
        ({"noise": -1.0}, ConditioningError),
        ({"noise": [1e-4, 1e-4]}, ConditioningError),
    ],
)
def test_bad_parameters_raise(model, kwargs, error):
    t = np.linspace(0, 0.5, 10)
    with pytest.raises(error):
        estimate_phase(model, HAND, t, np.zeros((10, 3)), **kwargs)


def test_bad_observations_raise(model):
    t = np.linspace(0, 0.5, 10)
    hand = np.zeros((10, 3))
    with pytest.raises(ConditioningError):
        estimate_phase(model, HAND, t, hand[:, :2])  # wrong width
    with pytest.raises(ConditioningError):
        estimate_phase(model, HAND, t[:9], hand)  # rows != times
    with pytest.raises(ConditioningError):
        estimate_phase(model, [0, 99], t, hand[:, :2])  # dim out of range
    with pytest.raises(PhaseEstimationError):
        estimate_phase(model, HAND, t[::-1], hand)  # time runs backwards
    with pytest.raises(PhaseEstimationError):
        estimate_phase(model, HAND, np.r_[t[:-1], np.nan], hand)
    with pytest.raises(PhaseEstimationError):
        estimate_phase(model, HAND, t, np.full((10, 3), np.nan))  # no frame observed
    inf = hand.copy()
    inf[2, 1] = np.inf
    with pytest.raises(ConditioningError):
        estimate_phase(model, HAND, t, inf)
    with pytest.raises(KinesymError):
        ProMP(4).estimate_phase(HAND, t, hand)  # not fitted


@pytest.mark.parametrize(
    "args",
    [
        (0.5, [0.0], [0.0], [0.0, 1.0], [[0.0], [1.0]], 0.0),  # no blend time
        (-0.5, [0.0], [0.0], [0.0, 1.0], [[0.0], [1.0]], 0.2),  # before the new trajectory
        (0.5, [0.0, 1.0], [0.0], [0.0, 1.0], [[0.0], [1.0]], 0.2),  # q_old width
        (0.5, [0.0], [0.0], [1.0, 0.0], [[0.0], [1.0]], 0.2),  # time not increasing
        (0.5, [0.0], [0.0], [0.0, 1.0, 2.0], [[0.0], [1.0]], 0.2),  # rows != times
        (0.5, [np.nan], [0.0], [0.0, 1.0], [[0.0], [1.0]], 0.2),
        (np.nan, [0.0], [0.0], [0.0, 1.0], [[0.0], [1.0]], 0.2),
    ],
)
def test_bad_blend_input_raises(args):
    with pytest.raises(InvalidParameterError):
        blend_trajectory(*args)


def test_observations_on_the_mean_give_a_finite_estimate_not_a_linalg_error():
    """Observing exactly the model mean makes e^T S^-1 e ~ 0: the bordered Cholesky must still factor."""
    from kinesym.promp import ProMP, estimate_phase
    from kinesym.promp.synthetic import reach_demos

    promp = ProMP(n_basis=10).fit(reach_demos(12, seed=0))
    t = np.linspace(0.0, 0.4 * promp.duration_mean_, 20)
    on_mean = promp.mean_trajectory(t / promp.duration_mean_)[:, :3]  # static object dims
    est = estimate_phase(promp, [0, 1, 2], t, on_mean)
    assert np.isfinite(est.log_likelihood) and 0.6 <= est.speed <= 1.6
