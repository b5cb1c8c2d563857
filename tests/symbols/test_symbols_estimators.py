"""The numpy evaluations of the estimators agree with their scikit-learn/scipy references."""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize
from sklearn.neighbors import KernelDensity
from sklearn.svm import SVC

from kinesym.symbols import fit_density
from kinesym.symbols.density import overlaps
from kinesym.symbols.learn import InitiationClassifier, fit_initiation, platt_fit


def test_kde_log_density_equals_sklearn_kernel_density():
    rng = np.random.default_rng(0)
    X = rng.normal([0.2, -1.0], [0.05, 0.3], size=(80, 2))
    d = fit_density(X, np.full(2, 1e-3), rng)
    ref = KernelDensity(kernel="gaussian", bandwidth=d.bandwidth).fit(d.samples)
    Q = rng.normal([0.2, -1.0], [0.1, 0.5], size=(20, 2))
    expected = ref.score_samples((Q - d.center) / d.scale) - np.log(d.scale).sum()
    np.testing.assert_allclose(d.logpdf(Q), expected, rtol=1e-9, atol=1e-9)
    assert d.contains(X).mean() > 0.95 and not d.contains(np.array([[5.0, 5.0]]))[0]


def test_overlap_merges_the_same_set_and_separates_distinct_ones():
    rng = np.random.default_rng(1)
    a = fit_density(rng.uniform(0.85, 1.0, (150, 1)), np.array([0.02]), rng)
    b = fit_density(rng.uniform(0.85, 1.0, (120, 1)), np.array([0.02]), rng)
    c = fit_density(rng.uniform(0.0, 0.15, (150, 1)), np.array([0.02]), rng)
    assert overlaps(a, b) and not overlaps(a, c)


def test_a_stray_sample_does_not_stretch_a_tight_effect_set_over_the_table():
    """Objects passed into reach land within a few cm; one that fell off the table is a stray."""
    rng = np.random.default_rng(3)
    landed = rng.normal([0.66, -0.25, -0.12], [0.015, 0.05, 0.004], size=(35, 3))
    fell = np.array([[0.93, -0.72, -0.89]])
    floor = np.array([0.015, 0.018, 0.03])
    d = fit_density(np.vstack([landed, fell]), floor, rng)
    assert d.contains(landed).mean() > 0.95
    far_spot = np.array([[0.965, -0.25, -0.135]])  # where the object was fetched from, 30 cm away
    assert not d.contains(far_spot)[0]
    assert not d.contains(fell)[0]
    # a set that is wide, not strayed (an eighth of it elsewhere), keeps all its samples
    wide = np.vstack([landed[:28], rng.normal([0.95, -0.2, -0.13], 0.01, size=(5, 3))])
    assert fit_density(wide, floor, rng).contains(wide[-5:]).all()


def test_svm_decision_equals_sklearn_and_platt_fit_is_the_maximum_likelihood():
    rng = np.random.default_rng(2)
    Z = rng.normal(size=(200, 3))
    y = (Z[:, 0] + 0.3 * rng.normal(size=200) > 0.4).astype(int)
    svc = SVC(C=3.0, gamma=0.7).fit(Z, y)
    clf = InitiationClassifier((0, 1, 2), (0,), np.zeros(3), np.ones(3), svc.support_vectors_,
                               svc.dual_coef_[0], float(svc.intercept_[0]), 0.7, -1.0, 0.0)
    Q = rng.normal(size=(30, 3))
    np.testing.assert_allclose(clf.decision(Q), svc.decision_function(Q), atol=1e-9)
    f = svc.decision_function(Z)
    a, b = platt_fit(f, y)
    n_pos, n_neg = y.sum(), (1 - y).sum()
    t = np.where(y == 1, (n_pos + 1) / (n_pos + 2), 1 / (n_neg + 2))

    def nll(p):
        z = p[0] * f + p[1]
        return np.sum(np.logaddexp(0, z) - (1 - t) * z)

    ref = minimize(nll, [0.0, 0.0], method="BFGS").x
    np.testing.assert_allclose([a, b], ref, atol=1e-4)


def test_initiation_classifier_learns_a_box_from_its_factor():
    rng = np.random.default_rng(3)
    X = rng.uniform(0, 1, size=(600, 3))
    y = (np.abs(X[:, 1] - 0.5) < 0.15).astype(int)
    clf = fit_initiation(X, y, [(0,), (1,), (2,)], X.mean(0), X.std(0), seed=0)
    assert 1 in clf.factors and clf.cv_score > 0.9
    p = clf.probability(np.array([[0.1, 0.5, 0.9], [0.1, 0.05, 0.9]]))
    assert p[0] > 0.8 and p[1] < 0.2
