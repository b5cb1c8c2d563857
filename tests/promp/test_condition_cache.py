"""Repeated conditioning reuses the value-independent factors and stays the exact posterior."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.promp import ProMP
from kinesym.promp import condition as _cond
from kinesym.promp.update_cache import MAX_ENTRIES
from kinesym.promp.validate import check_values


def uncached(model: ProMP, dims, phases, values, noise) -> tuple[np.ndarray, np.ndarray, float]:
    """The closed-form update computed from scratch (no cache), as before caching existed."""
    idx = np.asarray(dims)
    z = np.atleast_1d(np.asarray(phases, float))
    vals = np.broadcast_to(np.asarray(values, float), (z.shape[0], idx.shape[0]))
    phi = model.basis(z)
    a_dof, y_dof = _cond.compress_observations(phi, vals) if z.shape[0] > model.n_basis else (phi, vals)
    y, r = _cond.stack_observations(y_dof, np.broadcast_to(np.asarray(noise, float), idx.shape))
    return _cond.gaussian_update(model.weight_mean, model.weight_cov, idx, a_dof, y, r, with_evidence=True)


def _exact(post: ProMP, evidence: float, ref: tuple[np.ndarray, np.ndarray, float]) -> None:
    mean, cov, ref_evidence = ref
    np.testing.assert_allclose(post.weight_mean, mean, rtol=0, atol=1e-12 * max(1.0, np.abs(mean).max()))
    np.testing.assert_allclose(post.weight_cov, cov, rtol=0, atol=1e-12 * np.abs(cov).max())
    assert evidence == pytest.approx(ref_evidence, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize(("dims", "phases", "noise"), [
    ([0, 1], 0.0, 1e-4),
    ([2, 0], [0.2, 0.7], [1e-2, 1e-3]),
    ([1], np.linspace(0, 1, 30), 1e-3),  # more phases than basis functions: compressed
])
def test_repeated_conditioning_is_exact_for_every_new_value(random_promp, dims, phases, noise) -> None:
    model = random_promp(n_dims=3, n_basis=5, seed=2)
    rng = np.random.default_rng(3)
    n = np.atleast_1d(phases).shape[0]
    for _ in range(4):  # the first call fills the cache, the others hit it
        values = rng.normal(size=(n, len(dims)))
        post, evidence = model._condition_with_evidence(dims, values, phases, noise)
        _exact(post, evidence, uncached(model, dims, phases, values, noise))
    assert len(model._updates()) == 1


def test_context_conditioning_hits_its_own_entry(random_promp) -> None:
    model = random_promp(n_dims=3, n_basis=4, seed=4)
    a_dof = model._basis.mean_activation()[None, :]
    for values in ([0.1, -0.2], [0.3, 0.0]):
        post, evidence = model._condition_context_with_evidence(values, [0, 2], 1e-3)
        y, r = _cond.stack_observations(np.array([values]), np.full(2, 1e-3))
        ref = _cond.gaussian_update(model.weight_mean, model.weight_cov, np.array([0, 2]), a_dof, y, r,
                                    with_evidence=True)
        _exact(post, evidence, ref)
    model.condition([0, 2], [0.1, -0.2], 0.0, noise=1e-3)
    assert len(model._updates()) == 2  # context and trajectory modes are different entries


def test_a_new_key_a_new_fit_or_a_conditioned_model_never_reuse_stale_factors(random_promp) -> None:
    model = random_promp(n_dims=3, n_basis=4, seed=5)
    first = model.condition([0], [0.5], 0.0, noise=1e-4)
    other_phase = model.condition([0], [0.5], 0.5, noise=1e-4)
    other_noise = model.condition([0], [0.5], 0.0, noise=1e-2)
    assert len(model._updates()) == 3
    assert not np.allclose(first.weight_cov, other_phase.weight_cov)
    assert not np.allclose(first.weight_cov, other_noise.weight_cov)
    # conditioning the posterior again starts from the posterior, not from the prior's factors
    twice = first.condition([1], [0.2], 0.3, noise=1e-4)
    _exact(twice, 0.0, (*uncached(first, [1], 0.3, [0.2], 1e-4)[:2], 0.0))
    # a replaced weight distribution (a new fit, a load) empties the cache
    model.weight_cov = model.weight_cov + 0.1 * np.eye(model.weight_cov.shape[0])
    again = model.condition([0], [0.5], 0.0, noise=1e-4)
    _exact(again, 0.0, (*uncached(model, [0], 0.0, [0.5], 1e-4)[:2], 0.0))
    assert len(model._updates()) == 1


def test_posteriors_share_a_read_only_covariance_and_the_cache_is_bounded(random_promp) -> None:
    model = random_promp(n_dims=2, n_basis=3, seed=6)
    a, b = model.condition([0], [0.1], 0.0), model.condition([0], [0.9], 0.0)
    assert a.weight_cov is b.weight_cov and not a.weight_cov.flags.writeable
    assert not np.allclose(a.weight_mean, b.weight_mean)
    for z in np.linspace(0, 1, MAX_ENTRIES + 5):
        model.condition([1], [0.0], float(z))
    assert len(model._updates()) == MAX_ENTRIES


def test_bad_input_is_still_refused_on_a_cache_hit(random_promp) -> None:
    from kinesym.errors import ConditioningError

    model = random_promp(n_dims=2, n_basis=3, seed=7)
    model.condition([0], [0.1], 0.0)
    for values in ([np.nan], [np.inf], np.array([-np.inf])):
        with pytest.raises(ConditioningError, match="NaN or inf"):
            model.condition([0], values, 0.0)
    huge = check_values(np.array([1e308, 1e308]), 1, 2)  # huge but finite
    assert huge.shape == (1, 2)
    with pytest.raises(ConditioningError, match="shape"):
        model.condition([0], [0.1, 0.2], 0.0)
    with pytest.raises(ConditioningError):
        model.condition([0], [0.1], 1.5)
