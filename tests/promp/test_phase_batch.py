"""estimate_phases: the batched search equals estimate_phase model by model."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.errors import PhaseEstimationError
from kinesym.promp import ProMP, estimate_phase
from kinesym.promp.phase_batch import estimate_phases


def _demos(seed: int, scale: float, n: int = 8):
    rng = np.random.default_rng(seed)
    out, times = [], []
    for _ in range(n):
        dur = rng.uniform(0.8, 1.4)
        t = np.linspace(0.0, dur, 30)
        s = 10 * (t / dur) ** 3 - 15 * (t / dur) ** 4 + 6 * (t / dur) ** 5
        end = rng.normal([scale, -scale, 0.5 * scale], 0.02)
        out.append(s[:, None] * end[None, :] + rng.normal(0, 0.002, (30, 3)))
        times.append(t)
    return ProMP(6).fit(out, times=times)


@pytest.fixture(scope="module")
def models():
    return [_demos(0, 0.3), _demos(1, 0.5), _demos(2, 0.2).condition([0], [0.1], phases=1.0)]


def test_batched_estimates_equal_single_ones(models):
    rng = np.random.default_rng(5)
    t = np.linspace(0.0, 0.6, 10)
    sets = rng.normal(0.0, 0.05, (3, 10, 3)).cumsum(axis=1)
    sets[:, 3] = np.nan  # a missed frame in every set
    batch = estimate_phases(models, [0, 1, 2], t, sets, noise=1e-4, speeds=(0.5, 2.0), n_grid=11, n_refine=5)
    for m, v, b in zip(models, sets, batch, strict=True):
        one = estimate_phase(m, [0, 1, 2], t, v, noise=1e-4, speeds=(0.5, 2.0), n_grid=11, n_refine=5)
        assert b.speed == pytest.approx(one.speed, rel=1e-9)
        assert b.log_likelihood == pytest.approx(one.log_likelihood, rel=1e-9, abs=1e-9)
        np.testing.assert_allclose(b.candidate_log_likelihoods, one.candidate_log_likelihoods, rtol=1e-9, atol=1e-9)
        np.testing.assert_array_equal(b.used, one.used)


def test_shared_values_are_used_for_every_model(models):
    t = np.linspace(0.0, 0.5, 8)
    y = np.linspace([0, 0, 0], [0.1, -0.1, 0.05], 8)
    a = estimate_phases(models, [0, 1, 2], t, y)
    b = estimate_phases(models, [0, 1, 2], t, np.stack([y] * 3))
    assert [e.speed for e in a] == [e.speed for e in b]


def test_bad_batches_are_phase_errors(models):
    t = np.linspace(0.0, 0.5, 8)
    y = np.zeros((8, 3))
    with pytest.raises(PhaseEstimationError):
        estimate_phases([], [0, 1, 2], t, y)
    with pytest.raises(PhaseEstimationError):
        estimate_phases([models[0], ProMP(4).fit([np.zeros((5, 3)) + k for k in range(3)])], [0, 1, 2], t, y)
    with pytest.raises(PhaseEstimationError):
        estimate_phases(models, [0, 1, 2], t, np.zeros((2, 8, 3)))
    uneven = np.zeros((3, 8, 3))
    uneven[0, 2] = np.nan
    with pytest.raises(PhaseEstimationError):
        estimate_phases(models, [0, 1, 2], t, uneven)
    with pytest.raises(PhaseEstimationError):
        estimate_phases(models, [0, 1, 2], t, np.full((8, 3), np.nan))
