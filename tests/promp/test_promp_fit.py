"""Learning: weight recovery, Sigma_y, durations and velocities, covariance structure, coupling."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.promp import ProMP, RBFBasis
from kinesym.types import Demonstration


def test_noiseless_data_recovers_the_generating_weights():
    rng = np.random.default_rng(1)
    k, d = 6, 3
    basis = RBFBasis(k)
    true_w = rng.normal(size=(5, d, k)) + np.array([10.0, -3.0, 0.0])[None, :, None]
    trajs = [basis(np.linspace(0, 1, n)) @ w.T for w, n in zip(true_w, [40, 55, 70, 33, 90], strict=True)]
    model = ProMP(n_basis=k, ridge=0.0).fit(trajs)
    np.testing.assert_allclose(model.weight_mean, true_w.reshape(5, -1).mean(axis=0), atol=1e-8)
    assert np.all(model.noise_var_ < 1e-10)
    # the paper's eq. 5 with no hidden offset: mean trajectory is basis @ w_d
    z = np.linspace(0, 1, 11)
    expected = model.basis(z) @ model.weight_mean.reshape(d, k).T
    np.testing.assert_allclose(model.mean_trajectory(z), expected, atol=1e-12)


def test_residual_variance_estimates_the_observation_noise():
    rng = np.random.default_rng(2)
    z = np.linspace(0, 1, 200)
    sigma = np.array([0.01, 0.1])
    trajs = [np.stack([np.sin(3 * z) * a, z * a], 1) + sigma * rng.normal(size=(200, 2)) for a in rng.uniform(1, 2, 10)]
    model = ProMP(n_basis=12).fit(trajs)
    np.testing.assert_allclose(np.sqrt(model.noise_var_), sigma, rtol=0.1)


def test_weight_covariance_is_symmetric_positive_definite(model):
    cov = model.weight_cov
    assert cov.shape == (16 * 6, 16 * 6)
    np.testing.assert_array_equal(cov, cov.T)
    assert np.linalg.eigvalsh(cov).min() > 0


def test_durations_and_velocities_are_in_seconds():
    z = np.linspace(0, 1, 50)
    trajs = [np.stack([2.0 * z + a, np.full_like(z, a)], 1) for a in (0.0, 1.0, 2.0)]
    model = ProMP(n_basis=8, ridge=1e-10).fit(trajs, durations=[2.0, 4.0, 6.0])
    assert model.duration_mean_ == pytest.approx(4.0)
    assert model.duration_std_ == pytest.approx(2.0)
    # dy/dz = 2 per unit phase -> 0.5 per second over the mean 4 s duration
    vel = model.mean_velocity(np.linspace(0.2, 0.8, 7))
    np.testing.assert_allclose(vel[:, 0], 0.5, atol=0.02)  # RBF ripple ~1.5 %
    np.testing.assert_allclose(vel[:, 1], 0.0, atol=1e-6)


def test_demonstration_time_stamps_give_phase_and_duration():
    rng = np.random.default_rng(0)
    demos = []
    for i in range(4):
        t = np.cumsum(rng.uniform(0.01, 0.03, 60))  # non-uniform sampling
        z = (t - t[0]) / (t[-1] - t[0])
        demos.append(Demonstration(t=t, object_state=np.full(9, float(i)), joints=np.outer(z, np.ones(7))))
    model = ProMP(n_basis=8).fit(demos)
    np.testing.assert_allclose(model.durations_, [d.duration for d in demos])
    # joints are linear in *phase*, which is only recovered if the time stamps are used
    np.testing.assert_allclose(model.mean_trajectory([0.0, 0.5, 1.0])[:, 9], [0.0, 0.5, 1.0], atol=1e-2)
    assert model.dim_names_[9] == "q1" and model.dim_names_[0] == "obj_c_x"


def test_fit_does_not_modify_its_inputs(demos):
    arrays = [d.as_array().copy() for d in demos]
    before = [a.copy() for a in arrays]
    ProMP(n_basis=5).fit(arrays, durations=[d.duration for d in demos])
    for a, b in zip(arrays, before, strict=True):
        np.testing.assert_array_equal(a, b)


def _coupled_demos(n: int, seed: int) -> tuple[list[np.ndarray], np.ndarray]:
    """Object dims [c, c + o, c - o] (collinear grasp points); joint goal = 0.8 + 1.5 * c_x."""
    rng = np.random.default_rng(seed)
    z = np.linspace(0, 1, 60)
    s = 10 * z**3 - 15 * z**4 + 6 * z**5
    trajs, xs = [], []
    for _ in range(n):
        c = np.array([rng.uniform(0.4, 0.9), rng.uniform(-0.2, 0.2), 0.0])
        o = np.array([0.03, 0.0, 0.0])
        obj = np.concatenate([c, c + o, c - o])
        goal = np.array([0.8 + 1.5 * c[0], -0.5 + 0.7 * c[1]]) + rng.normal(0, 0.01, 2)
        joints = np.outer(s, goal)
        trajs.append(np.hstack([np.broadcast_to(obj, (60, 9)), joints]) + rng.normal(0, 1e-3, (60, 11)))
        xs.append(c[0])
    return trajs, np.array(xs)


def test_regularization_preserves_object_joint_coupling():
    trajs, _ = _coupled_demos(18, seed=4)
    model = ProMP(n_basis=8).fit(trajs)

    def predicted_goal(cx: float) -> np.ndarray:
        c = np.array([cx, 0.0, 0.0])
        o = np.array([0.03, 0.0, 0.0])
        post = model.condition(range(9), np.concatenate([c, c + o, c - o]), phases=0.0)
        return post.mean_trajectory(1.0)[0, 9:]

    low, high = predicted_goal(0.5), predicted_goal(0.8)
    slope = (high[0] - low[0]) / 0.3
    assert slope > 0  # right direction
    assert slope == pytest.approx(1.5, rel=0.15)  # and barely attenuated by the prior
    np.testing.assert_allclose(high[1], -0.5, atol=0.03)
    prior_std = model.std_trajectory(1.0)[0, 9]
    post = model.condition(range(9), np.r_[0.65, 0, 0, 0.68, 0, 0, 0.62, 0, 0], phases=0.0)
    assert post.std_trajectory(1.0)[0, 9] < 0.3 * prior_std


def test_fit_memory_stays_linear_in_the_data():
    import tracemalloc

    rng = np.random.default_rng(0)
    trajs = [rng.normal(size=(300, 16)) for _ in range(18)]
    data_mb = sum(t.nbytes for t in trajs) / 2**20
    tracemalloc.start()
    try:
        ProMP(n_basis=10).fit(trajs)
        peak_mb = tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()
    # a (D*T, D*K) block-diagonal design matrix alone would be 4800 * 160 * 8 B = 5.9 MB per demo
    assert peak_mb < 3 * data_mb + 2.0


def test_a_dof_that_never_varies_is_handled():
    rng = np.random.default_rng(3)
    z = np.linspace(0, 1, 40)
    trajs = [np.stack([np.full_like(z, 0.75), a * z, np.sin(z) + a], 1) for a in rng.normal(size=6)]
    model = ProMP(n_basis=6).fit(trajs)
    np.testing.assert_allclose(model.mean_trajectory(z)[:, 0], 0.75, atol=1e-9)
    assert np.all(np.isfinite(model.weight_cov)) and np.linalg.eigvalsh(model.weight_cov).min() > 0
    post = model.condition([0, 1], [0.8, 0.3], phases=0.5, noise=1e-6)
    assert np.all(np.isfinite(post.std_trajectory(z)))


def test_mean_is_basis_times_dim_major_weights_with_no_hidden_offset():
    """Eq. 5 on raw blocks despite internal standardization; block d is DOF d's own fit."""
    rng = np.random.default_rng(4)
    scale, offset = np.array([1e-3, 1.0, 50.0, 1e3]), np.array([0.0, -7.0, 300.0, 1e4])
    trajs = [rng.normal(size=(n, 4)).cumsum(axis=0) * scale + offset for n in (21, 26, 30, 35, 24)]
    k = 5
    model = ProMP(n_basis=k).fit(trajs, durations=[1.0, 1.5, 2.0, 2.5, 3.0])
    z = np.linspace(0.0, 1.0, 13)
    phi = model.basis(z)
    for d in range(4):
        block = slice(d * k, (d + 1) * k)
        np.testing.assert_allclose(model.mean_trajectory(z)[:, d], phi @ model.weight_mean[block],
                                   rtol=0, atol=1e-12 * (1 + abs(offset[d])))
        alone = ProMP(n_basis=k).fit([t[:, d:d + 1] for t in trajs])
        np.testing.assert_allclose(model.weight_mean[block], alone.weight_mean, rtol=1e-10, atol=1e-12 * scale[d])
        np.testing.assert_allclose(model.weight_cov[block, block], alone.weight_cov, rtol=1e-9,
                                   atol=1e-12 * scale[d] ** 2)
