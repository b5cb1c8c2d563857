"""Reference checks of the key formulas, written so that a mutated formula fails here
(see ``mutants.py``): the NIW covariance, outcome renormalisation, the friction cone."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinesym.domains import make_domain
from kinesym.grasp.planner import plan_grasp
from kinesym.promp import ProMP
from kinesym.promp import fit as promp_fit
from kinesym.promp.synthetic import reach_demos
from kinesym.symbols import build, collect, learn_model


def test_map_covariance_is_the_niw_posterior_mode():
    """``(S + nu0 T) / (N + nu0)`` (module docstring of kinesym.promp.fit, step 3)."""
    rng = np.random.default_rng(0)
    weights = rng.normal(size=(7, 3, 4))
    flat = weights.reshape(7, 12)
    centred = flat - flat.mean(axis=0)
    scatter = centred.T @ centred
    target = promp_fit.prior_target(weights)
    for nu0 in (0.5, 2.0, 50.0):
        want = (scatter + nu0 * np.diag(target)) / (7 + nu0)
        got = promp_fit.map_covariance(scatter.copy(), 7, target, nu0)
        np.testing.assert_allclose(got, want, rtol=1e-12)
        _, cov = promp_fit.weight_distribution(weights, nu0)
        np.testing.assert_allclose(cov, want, rtol=1e-12)


def test_a_strong_prior_pulls_the_covariance_to_its_target_not_past_it():
    demos = reach_demos(6, steps=(40, 50), seed=2)
    weak, strong = ProMP(6, prior_strength=1e-3).fit(demos), ProMP(6, prior_strength=1e6).fit(demos)
    # as nu0 -> inf the MAP covariance tends to T (bounded), never to nu0 T / N
    ratio = np.diag(strong.weight_cov).max() / np.diag(weak.weight_cov).max()
    assert ratio < 10.0


@pytest.fixture(scope="module")
def treasure_model():
    return learn_model(collect(make_domain("treasure"), 600, seed=4), seed=0)


def test_nearly_certain_outcomes_are_renormalised_to_one(treasure_model):
    """Outcome probabilities summing to >= SUCCESS_CERTAIN are rescaled to sum to 1 exactly."""
    totals = [sum(o.probability for o in op.outcomes) for op in treasure_model.operators]
    assert totals and all(0.0 < t <= 1.0 + 1e-12 for t in totals)
    in_band = [t for t in totals if build.SUCCESS_CERTAIN <= t < 1.0 - 1e-9]
    assert not in_band, in_band
    assert any(abs(t - 1.0) < 1e-9 for t in totals)


def _angles(pair):
    u = (pair.p2 - pair.p1) / np.linalg.norm(pair.p2 - pair.p1)
    return (math.acos(np.clip(np.dot(-pair.n1, u), -1, 1)), math.acos(np.clip(np.dot(-pair.n2, -u), -1, 1)))


def _triangle(apex_deg=55.0, height=100.0, n=600):
    """Isosceles triangle with apex angle ``apex_deg`` pointing up, as a dense polygon."""
    half = height * math.tan(math.radians(apex_deg) / 2)
    corners = np.array([[-half, 0.0], [half, 0.0], [0.0, height]])
    edges = [np.linspace(corners[i], corners[(i + 1) % 3], n // 3, endpoint=False) for i in range(3)]
    return np.vstack(edges)


@pytest.mark.parametrize("ranking", ["width", "curvature"])
@pytest.mark.parametrize("mu", [0.5, 0.1])
def test_force_closure_needs_both_contacts_inside_the_cone_of_half_angle_atan_mu(mu, ranking):
    """Nguyen 1988: both angles between the contact line and the inward normals < atan(mu).

    Across the 55 deg apex of the triangle the two angles sum to at least 55 deg, so no pair
    there is force closure for atan(mu) < 27.5 deg; the planner must take a wider pair (the
    tip against the base). A cone of half-angle mu instead of atan(mu) would accept the apex
    pairs at mu = 0.5 (atan 26.6 < 27.5 < 28.6 deg), a test of one contact only at mu = 0.1
    (seen with the paper's curvature ranking, which does not restrict itself to antipodal pairs).
    """
    contour = _triangle(55.0)
    pair = plan_grasp(contour, friction=mu, threshold=1.0, ranking=ranking)
    assert pair.force_closure and max(_angles(pair)) < math.atan(mu) + 1e-9
    loose = plan_grasp(contour, friction=mu, threshold=1.0, require_force_closure=False)
    assert loose.width < 0.9 * plan_grasp(contour, friction=mu, threshold=1.0).width and not loose.force_closure  # narrower apex pairs exist: the case has teeth
    assert loose.force_closure == (max(_angles(loose)) < math.atan(mu))
