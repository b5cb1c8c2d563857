"""EFD model: pyefd's coefficients, analytic derivatives, outward normals, signed curvature."""

from __future__ import annotations

import numpy as np
import pyefd
import pytest
from grasp_shapes import box_mask, circle, ellipse, l_mask, mask_contour, rotation, star_mask
from hypothesis import given, settings
from hypothesis import strategies as st

from kinesym.grasp import EFD, fit_efd

T = np.arange(500) / 500


def test_coefficients_and_locus_equal_pyefd_on_raw_opencv_input():
    raw = mask_contour(box_mask(70, 30, angle_deg=20))  # (N, 1, 2) int32
    closed = np.vstack([raw[:, 0, :], raw[:1, 0, :], raw[:1, 0, :]])  # closed, with a duplicate
    model = fit_efd(closed, order=20)
    ref = pyefd.elliptic_fourier_descriptors(closed.astype(float), order=20, normalize=False)
    assert model.coeffs.shape == (20, 4)
    np.testing.assert_allclose(model.coeffs, ref, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(model.locus, pyefd.calculate_dc_coefficients(closed.astype(float)), atol=1e-9)
    np.testing.assert_allclose(model.points(np.linspace(0, 1, 50)),
                               pyefd.reconstruct_contour(ref, model.locus, 50), atol=1e-9)


@pytest.mark.parametrize("ccw", [True, False])
def test_circle_has_curvature_one_over_r_and_outward_normals_in_both_orientations(ccw):
    r, centre = 25.0, np.array([3.0, -7.0])
    model = fit_efd(circle(r, 400, centre, ccw=ccw))
    p, tangents, normals, kappa = model.frame(T)
    np.testing.assert_allclose(kappa, 1.0 / r, rtol=2e-3)
    radial = (p - centre) / np.linalg.norm(p - centre, axis=1, keepdims=True)
    np.testing.assert_allclose(np.sum(normals * radial, axis=1), 1.0, atol=1e-3)
    np.testing.assert_allclose(np.sum(normals * tangents, axis=1), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(tangents, axis=1), 1.0, atol=1e-12)
    assert model.orientation == (1 if ccw else -1)


def test_ellipse_curvature_extremes_are_a_over_b2_and_b_over_a2():
    a, b = 40.0, 20.0
    kappa20 = fit_efd(ellipse(a, b), order=20).curvature(np.arange(4000) / 4000)
    kappa10 = fit_efd(ellipse(a, b), order=10).curvature(np.arange(4000) / 4000)
    assert kappa20.max() == pytest.approx(a / b**2, rel=0.01)
    assert kappa20.min() == pytest.approx(b / a**2, rel=0.015)
    # low orders flatten the curvature extremes (the reason the default order is 20)
    assert a / b**2 - kappa10.max() > 3 * (a / b**2 - kappa20.max()) > 0


def test_analytic_derivatives_match_finite_differences():
    model = fit_efd(mask_contour(star_mask()))
    h = 1e-6
    r, r1, r2 = model.derivatives(T)
    np.testing.assert_allclose(r1, (model.points(T + h) - model.points(T - h)) / (2 * h), rtol=1e-5, atol=1e-3)
    _, r1p, _ = model.derivatives(T + h)
    _, r1m, _ = model.derivatives(T - h)
    np.testing.assert_allclose(r2, (r1p - r1m) / (2 * h), rtol=1e-5, atol=1.0)
    # tangents/normals/curvature agree with the combined evaluation
    p, tangents, normals, kappa = model.frame(T)
    np.testing.assert_allclose(model.tangents(T), tangents)
    np.testing.assert_allclose(model.normals(T), normals)
    np.testing.assert_allclose(model.curvature(T), kappa)


@pytest.mark.parametrize("make", [l_mask, star_mask, lambda: box_mask(60, 24, 35)])
def test_outward_normals_are_outward_in_pixel_coordinates(make):
    """Perception steps inward along −n from a contact to find the object's depth."""
    mask = make()
    model = fit_efd(mask_contour(mask))
    p, _, normals, kappa = model.frame(np.arange(200) / 200)
    gentle = np.abs(kappa) * np.sqrt(model.area / np.pi) < 3  # away from rounded corners
    inside = np.round(p - 3.0 * normals).astype(int)
    outside = np.round(p + 3.0 * normals).astype(int)
    assert mask[inside[gentle, 1], inside[gentle, 0]].mean() > 0.97
    assert mask[outside[gentle, 1], outside[gentle, 0]].mean() < 0.03


def test_curvature_is_negative_at_concavities_and_positive_at_convex_corners():
    model = fit_efd(mask_contour(l_mask()))
    t = np.arange(2000) / 2000
    p, kappa = model.points(t), model.curvature(t)
    inner = np.argmin(np.linalg.norm(p - [79.5, 119.5], axis=1))  # the L's re-entrant corner
    outer = np.argmin(np.linalg.norm(p - [159, 159], axis=1))
    assert kappa[inner] < -0.1 and kappa[outer] > 0.1
    assert model.area == pytest.approx(120 * 40 + 80 * 40, rel=0.05)


@settings(max_examples=15, deadline=None, derandomize=True)
@given(angle=st.floats(-np.pi, np.pi), scale=st.floats(0.01, 50.0),
       shift=st.tuples(st.floats(-500, 500), st.floats(-500, 500)), flip=st.booleans())
def test_geometry_is_equivariant_under_similarity_and_reflection(angle, scale, shift, flip):
    base = mask_contour(star_mask())[:, 0, :].astype(float)
    ref = fit_efd(base)
    A = scale * rotation(angle) @ (np.diag([1.0, -1.0]) if flip else np.eye(2))  # flip: image y-down
    moved = fit_efd(base @ A.T + np.asarray(shift))
    p0, _, n0, k0 = ref.frame(T)
    p1, _, n1, k1 = moved.frame(T)
    np.testing.assert_allclose(p1, p0 @ A.T + shift, atol=1e-7 * scale * 100 + 1e-6)
    np.testing.assert_allclose(n1, n0 @ (A / scale).T, atol=1e-7)
    np.testing.assert_allclose(k1 * scale, k0, rtol=1e-6, atol=1e-9)


def test_efd_is_a_frozen_model_with_documented_attributes():
    model = fit_efd(circle())
    assert isinstance(model, EFD) and model.order == 20 and model.locus.shape == (2,)
    with pytest.raises(AttributeError):
        model.orientation = 1  # type: ignore[misc]
