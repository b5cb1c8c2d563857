"""Trajectory distributions, sampling and the log-likelihood agree with dense references."""

from __future__ import annotations

import numpy as np
from scipy.stats import multivariate_normal


def _dense_H(model, phases, dims):
    k, d = model.n_basis, model.n_dims_
    phi = model.basis(phases)
    rows = []
    for dim in dims:
        for t in range(len(phases)):
            h = np.zeros(d * k)
            h[dim * k:(dim + 1) * k] = phi[t]
            rows.append(h)
    return np.array(rows)


def test_std_and_cov_trajectories_match_dense_propagation(random_promp):
    model = random_promp(n_dims=3, n_basis=5, seed=2)
    z = np.array([0.0, 0.3, 1.0])
    cov = model.cov_trajectory(z)
    for t, zt in enumerate(z):
        H = _dense_H(model, [zt], range(3))
        dense = H @ model.weight_cov @ H.T + np.diag(model.noise_var_)
        np.testing.assert_allclose(cov[t], dense, rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(model.std_trajectory([zt])[0], np.sqrt(np.diag(dense)), rtol=1e-10)


def test_log_likelihood_matches_dense_multivariate_normal(random_promp):
    model = random_promp(n_dims=3, n_basis=4, seed=4)
    rng = np.random.default_rng(0)
    z = np.linspace(0, 1, 12)
    for dims in ([0, 1, 2], [2], [1, 0]):
        values = model.mean_trajectory(z)[:, dims] + 0.05 * rng.normal(size=(12, len(dims)))
        H = _dense_H(model, z, dims)
        cov = H @ model.weight_cov @ H.T + np.diag(np.repeat(model.noise_var_[dims], 12))
        ref = multivariate_normal(H @ model.weight_mean, cov).logpdf(values.T.ravel())
        assert np.isclose(model.log_likelihood(values, z, dims), ref, rtol=1e-8, atol=1e-6)


def test_demonstrations_are_more_likely_than_shuffled_ones(model, demos):
    demo = demos[0].as_array()
    good = model.log_likelihood(demo)
    bad = model.log_likelihood(demo[::-1])
    assert good > bad


def test_samples_reproduce_mean_and_covariance(model):
    z = np.array([0.0, 0.5, 1.0])
    samples = model.sample(z, n_samples=4000, seed=1)
    assert samples.shape == (4000, 3, 16)
    std = model.std_trajectory(z, include_noise=False)
    np.testing.assert_allclose(samples.mean(axis=0), model.mean_trajectory(z), atol=4 * std.max() / np.sqrt(4000) * 2)
    np.testing.assert_allclose(samples.std(axis=0), std, rtol=0.1)
    again = model.sample(z, n_samples=5, seed=1)
    np.testing.assert_array_equal(again, model.sample(z, n_samples=5, seed=1))
