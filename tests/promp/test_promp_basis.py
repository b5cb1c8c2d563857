"""The normalized RBF basis and time normalization."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.errors import DemonstrationError, InvalidParameterError
from kinesym.promp import RBFBasis, phases_from_times


@pytest.mark.parametrize("k", [1, 2, 5, 12])
def test_basis_is_a_partition_of_unity(k):
    phi = RBFBasis(k)(np.linspace(-0.2, 1.2, 57))
    assert phi.shape == (57, k)
    np.testing.assert_allclose(phi.sum(axis=1), 1.0, atol=1e-12)


def test_basis_derivative_matches_finite_differences():
    basis = RBFBasis(7, width=0.8)
    z = np.linspace(0.05, 0.95, 19)
    h = 1e-6
    numeric = (basis(z + h) - basis(z - h)) / (2 * h)
    np.testing.assert_allclose(basis.derivative(z), numeric, atol=1e-5)


def test_basis_far_extrapolation_stays_finite():
    phi = RBFBasis(10)(np.array([-50.0, 60.0]))
    assert np.all(np.isfinite(phi))
    np.testing.assert_allclose(phi[0, 0], 1.0)


def test_mean_activation_is_the_phase_average():
    basis = RBFBasis(6)
    avg = basis.mean_activation()
    np.testing.assert_allclose(avg.sum(), 1.0)
    np.testing.assert_allclose(avg, basis(np.linspace(0, 1, 20001)).mean(axis=0), atol=1e-4)


@pytest.mark.parametrize("bad", [0, -3, 2.5, True])
def test_bad_n_basis_is_rejected(bad):
    with pytest.raises(InvalidParameterError, match="n_basis"):
        RBFBasis(bad)


def test_phases_from_times_normalizes_without_touching_input():
    t = np.array([1.0, 1.5, 2.5, 3.0])
    before = t.copy()
    z, duration = phases_from_times(t)
    np.testing.assert_array_equal(t, before)
    np.testing.assert_allclose(z, [0.0, 0.25, 0.75, 1.0])
    assert duration == pytest.approx(2.0)


def test_non_increasing_times_are_rejected():
    with pytest.raises(DemonstrationError, match="strictly increasing"):
        phases_from_times(np.array([0.0, 1.0, 1.0, 2.0]))


def test_duration_is_recovered_from_the_first_part_of_a_movement():
    from kinesym.promp import ProMP
    from kinesym.promp.phase import estimate_duration

    z = np.linspace(0, 1, 60)
    rng = np.random.default_rng(0)
    durations = rng.uniform(1.5, 2.5, 10)
    trajs = [np.stack([np.sin(np.pi * z) * a, z**2], 1) for a in rng.uniform(0.9, 1.1, 10)]
    model = ProMP(n_basis=10).fit(trajs, durations=durations)
    true_duration = 2.3
    t = np.linspace(0, 0.6 * true_duration, 25)  # first 60 % observed
    values = np.stack([np.sin(np.pi * t / true_duration), (t / true_duration) ** 2], 1)
    estimate, _, scores = estimate_duration(model, t, values)
    assert estimate == pytest.approx(true_duration, rel=0.05)
    assert np.all(np.isfinite(scores))
