"""Conditioning equals closed-form Gaussian conditioning of the joint Gaussian of (w, y)."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.promp import ProMP


def dense_posterior(model: ProMP, dims, phases, values, noise) -> tuple[np.ndarray, np.ndarray]:
    """Reference: joint Gaussian [w; y] with y = H w + eps, H dense, conditioned on y."""
    k, d = model.n_basis, model.n_dims_
    phi = model.basis(phases)
    rows, ys, rs = [], [], []
    noise = np.broadcast_to(np.asarray(noise, float), (len(dims),))
    values = np.broadcast_to(np.asarray(values, float), (len(phases), len(dims)))
    for j, dim in enumerate(dims):
        for t in range(len(phases)):
            h = np.zeros(d * k)
            h[dim * k:(dim + 1) * k] = phi[t]
            rows.append(h)
            ys.append(values[t, j])
            rs.append(noise[j])
    H, y, R = np.array(rows), np.array(ys), np.diag(rs)
    mu, sigma = model.weight_mean, model.weight_cov
    joint_mean = np.concatenate([mu, H @ mu])
    joint_cov = np.block([[sigma, sigma @ H.T], [H @ sigma, H @ sigma @ H.T + R]])
    p = mu.shape[0]
    s_ww, s_wy, s_yy = joint_cov[:p, :p], joint_cov[:p, p:], joint_cov[p:, p:]
    gain = np.linalg.solve(s_yy, s_wy.T).T
    return joint_mean[:p] + gain @ (y - joint_mean[p:]), s_ww - gain @ s_wy.T


def _close(post: ProMP, ref: tuple[np.ndarray, np.ndarray]) -> None:
    mean, cov = ref
    scale = np.abs(cov).max()
    np.testing.assert_allclose(post.weight_mean, mean, rtol=0, atol=1e-8 * max(1.0, np.abs(mean).max()))
    np.testing.assert_allclose(post.weight_cov, cov, rtol=0, atol=1e-8 * scale)


@pytest.mark.parametrize(
    ("dims", "phases", "noise"),
    [
        ([0], [0.0], 1e-4),
        ([0, 2], [0.3], 1e-3),
        ([1], [0.0, 0.5, 1.0], 1e-2),
        ([0, 1, 2], np.linspace(0, 1, 25), 1e-3),  # more phases than basis functions: info form
        ([2, 0], np.linspace(0.1, 0.9, 9), [1e-2, 1e-4]),  # per-dim noise
    ],
)
def test_condition_matches_closed_form_gaussian(dims, phases, noise, random_promp):
    model = random_promp(n_dims=3, n_basis=4, seed=1)
    rng = np.random.default_rng(7)
    values = rng.normal(size=(len(phases), len(dims)))
    post = model.condition(dims, values, phases=phases, noise=noise)
    _close(post, dense_posterior(model, dims, phases, values, noise))


def test_condition_on_the_object_of_a_16_dof_model_matches_closed_form(model, demos):
    state = demos[0].object_state + 0.01
    post = model.condition(range(9), state, phases=0.0, noise=1e-6)
    _close(post, dense_posterior(model, list(range(9)), [0.0], state, 1e-6))
    many = model.condition(range(9), state, phases=np.linspace(0, 1, 40), noise=1e-4)
    _close(many, dense_posterior(model, list(range(9)), np.linspace(0, 1, 40), state, 1e-4))


def test_static_context_is_one_observation_of_the_phase_average(model, demos):
    state = demos[1].object_state
    post = model.condition_context(state, noise=1e-5)
    avg = model._basis.mean_activation()
    k = model.n_basis
    H = np.zeros((9, 16 * k))
    for d in range(9):
        H[d, d * k:(d + 1) * k] = avg
    s = model.weight_cov
    gain = np.linalg.solve(H @ s @ H.T + 1e-5 * np.eye(9), H @ s).T
    np.testing.assert_allclose(post.weight_mean, model.weight_mean + gain @ (state - H @ model.weight_mean), atol=1e-8)
    np.testing.assert_allclose(post.weight_cov, s - gain @ H @ s, atol=1e-8 * np.abs(s).max())


def test_sequential_conditioning_equals_joint_conditioning(random_promp):
    model = random_promp(seed=3)
    a = model.condition([0], [0.4], phases=0.2, noise=1e-3).condition([2], [-0.1], phases=0.7, noise=1e-3)
    mean, cov = model.weight_mean.copy(), model.weight_cov.copy()
    k = model.n_basis
    H = np.zeros((2, mean.shape[0]))
    H[0, 0:k], H[1, 2 * k:3 * k] = model.basis(0.2)[0], model.basis(0.7)[0]
    gain = np.linalg.solve(H @ cov @ H.T + 1e-3 * np.eye(2), H @ cov).T
    np.testing.assert_allclose(a.weight_mean, mean + gain @ (np.array([0.4, -0.1]) - H @ mean), atol=1e-10)
    np.testing.assert_allclose(a.weight_cov, cov - gain @ H @ cov, atol=1e-10)


def test_condition_returns_a_new_model_and_leaves_the_prior_alone(model, demos):
    mean, cov = model.weight_mean.copy(), model.weight_cov.copy()
    post = model.condition(["obj_c_x", "obj_c_y"], [0.6, -0.1])
    assert post is not model
    np.testing.assert_array_equal(model.weight_mean, mean)
    np.testing.assert_array_equal(model.weight_cov, cov)
    assert model.conditioned_on == [] and post.conditioned_on[0]["dims"] == [0, 1]
    by_index = model.condition([0, 1], [0.6, -0.1])
    np.testing.assert_array_equal(post.weight_mean, by_index.weight_mean)


def test_conditioned_mean_passes_through_a_precise_observation(random_promp):
    model = random_promp(seed=5)
    post = model.condition([1], [2.5], phases=0.4, noise=1e-10)
    assert post.mean_trajectory(0.4)[0, 1] == pytest.approx(2.5, abs=1e-5)
    assert post.std_trajectory(0.4, include_noise=False)[0, 1] < 1e-4
    np.testing.assert_array_equal(post.weight_cov, post.weight_cov.T)


def test_dims_as_a_zero_d_array_and_one_dof_values_as_a_vector_over_phases(random_promp):
    """``dims=np.array(1)`` is dim 1; for one DOF a (n,) vector is one value per phase."""
    model = random_promp()
    z = np.array([0.1, 0.5, 0.9])
    vals = np.array([0.3, -0.2, 0.4])
    ref = model.condition([1], vals[:, None], phases=z, noise=1e-3)
    for post in (model.condition(np.array(1), vals, phases=z, noise=1e-3), model.condition(1, vals, phases=z, noise=1e-3)):
        np.testing.assert_allclose(post.weight_mean, ref.weight_mean, rtol=0, atol=1e-12)
        np.testing.assert_allclose(post.weight_cov, ref.weight_cov, rtol=0, atol=1e-12)
    _close(ref, dense_posterior(model, [1], z, vals[:, None], 1e-3))
