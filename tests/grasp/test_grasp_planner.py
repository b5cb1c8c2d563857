"""plan_grasp: Algorithm 1's cost, Nguyen's friction-cone test, widths, shapes, invariance."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from grasp_shapes import box_mask, circle, ellipse, l_mask, mask_contour, rigid, star_mask

from kinesym.errors import NoGraspFound
from kinesym.grasp import fit_efd, plan_grasp
from kinesym.types import GraspPair


def paper_cost(pair: GraspPair) -> float:
    """Algorithm 1 lines 8–10 written literally: A, B angles between normals and P1 − P2."""
    d = (pair.p1 - pair.p2) / np.linalg.norm(pair.p1 - pair.p2)
    A = math.acos(np.clip(np.dot(pair.n1, d), -1, 1))
    B = math.acos(np.clip(np.dot(pair.n2, d), -1, 1))
    return A**2 + (math.pi - B) ** 2


def wrench_closure(pair: GraspPair, mu: float) -> bool:
    """Independent force-closure check: the origin strictly inside the convex hull of the four
    primitive wrenches (cone-edge forces and their torques) spans the planar wrench space."""
    half = math.atan(mu)
    centre = 0.5 * (pair.p1 + pair.p2)
    scale = pair.width
    wrenches = []
    for p, n in ((pair.p1, pair.n1), (pair.p2, pair.n2)):
        for s in (-half, half):
            c, si = math.cos(s), math.sin(s)
            f = np.array([[c, -si], [si, c]]) @ (-n)
            r = p - centre
            wrenches.append([f[0], f[1], (r[0] * f[1] - r[1] * f[0]) / scale])
    W = np.array(wrenches).T  # (3, 4)
    system = np.vstack([W, np.ones(4)])
    if abs(np.linalg.det(system)) < 1e-12:
        return False
    lam = np.linalg.solve(system, np.array([0, 0, 0, 1.0]))
    return bool(np.all(lam > 1e-12))


def on_contour(point: np.ndarray, contour: np.ndarray) -> float:
    pts = np.asarray(contour, float).reshape(-1, 2)
    return float(np.min(np.linalg.norm(pts - point, axis=1)))


def test_circle_grasp_is_a_diameter_with_opposed_outward_normals():
    pair = plan_grasp(circle(30.0, 400, centre=(5, 5)))
    assert pair.width == pytest.approx(60.0, rel=1e-3)
    np.testing.assert_allclose(pair.n1, -pair.n2, atol=1e-3)
    np.testing.assert_allclose(pair.n1, (pair.p1 - [5, 5]) / 30.0, atol=1e-3)
    assert pair.force_closure and pair.margin_rad == pytest.approx(math.atan(0.5), abs=1e-3)
    assert pair.curvature1 == pytest.approx(1 / 30.0, rel=1e-2)
    assert 0 <= pair.t1 < 1 and 0 <= pair.t2 < 1 and pair.i == round(pair.t1 * 200)


def test_score_is_the_papers_cost_and_force_closure_matches_an_independent_wrench_test():
    rng = np.random.default_rng(3)
    contour = mask_contour(star_mask())
    for mu in (0.05, 0.2, 0.5, 1.0):
        for ranking in ("width", "curvature"):
            # accept everything so that poor pairs are examined too
            pair = plan_grasp(contour, friction=mu, threshold=20.0, require_force_closure=False,
                              ranking=ranking, n_samples=int(rng.integers(40, 200)))
            assert pair.score == pytest.approx(paper_cost(pair), abs=1e-9)
            assert pair.force_closure == (pair.margin_rad > 0) == wrench_closure(pair, mu)


def test_force_closure_verdict_agrees_with_wrench_test_on_random_pairs_of_noisy_shapes():
    rng = np.random.default_rng(7)
    verdicts = []
    for k in range(16):
        contour = ellipse(40, 15 + 2 * k, 300) + rng.normal(0, 0.4, (300, 2))
        mu = float(rng.uniform(0.01, 0.3))
        pair = plan_grasp(contour, friction=mu, threshold=float(rng.uniform(0.05, 1.0)),
                          require_force_closure=False, ranking=("width", "curvature")[k % 2])
        verdicts.append(pair.force_closure)
        assert pair.force_closure == wrench_closure(pair, mu)
    assert any(verdicts) and not all(verdicts)  # both outcomes exercised


def test_ellipse_is_grasped_across_its_minor_axis():
    pair = plan_grasp(ellipse(40, 20))
    assert pair.width == pytest.approx(40.0, rel=2e-3)
    assert abs(pair.p1[0]) < 0.5 and abs(pair.p2[0]) < 0.5


@pytest.mark.parametrize(("w", "h", "angle"), [(80, 40, 0), (100, 30, 30), (60, 45, -70), (120, 24, 90)])
def test_long_boxes_are_grasped_across_their_short_side(w, h, angle):
    pair = plan_grasp(mask_contour(box_mask(w, h, angle)))
    assert pair.force_closure
    assert pair.width == pytest.approx(h, abs=2.5)
    axis = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])  # long side
    squeeze = (pair.p2 - pair.p1) / pair.width
    assert abs(np.dot(squeeze, axis)) < 0.15
    centre = np.array([100.0, 100.0])
    along = [abs(np.dot(p - centre, axis)) for p in (pair.p1, pair.p2)]
    assert max(along) < 0.5 * w - 4  # contacts on the long faces, clear of the corners


def test_random_boxes_in_the_perception_size_range_are_grasped_across_the_short_side():
    rng = np.random.default_rng(5)
    for _ in range(30):
        length = rng.uniform(20, 150)
        short = int(max(8, length / rng.uniform(1.3, 4.0)))
        pair = plan_grasp(mask_contour(box_mask(int(length), short, rng.uniform(-90, 90))))
        assert pair.force_closure
        assert pair.width == pytest.approx(short, abs=max(2.5, 0.1 * short))


@pytest.mark.parametrize("r", [10, 15, 20, 40])
def test_small_pixel_discs_are_grasped_near_a_diameter(r):
    """Order-20 ripple on a 20–80 px disc's pixel steps must not fake a short antipodal chord."""
    mask = np.zeros((200, 200), np.uint8)
    cv2.circle(mask, (100, 100), r, 1, -1)
    pair = plan_grasp(mask_contour(mask))
    assert pair.force_closure and pair.width >= 0.94 * 2 * r
    d, c = pair.p2 - pair.p1, np.array([100.0, 100.0]) - pair.p1
    offset = (d[0] * c[1] - d[1] * c[0]) / pair.width  # distance of the squeeze line from the centre
    assert abs(offset) < 0.2 * r


def test_sim_sized_box_in_metres_respects_the_gripper_opening():
    # a 4 × 10 cm box lying on the table, contour in metres, gripper opening 6 cm
    mask = box_mask(200, 80, 25, size=400)  # 0.5 mm pixels
    contour = mask_contour(mask)[:, 0, :] * 5e-4
    pair = plan_grasp(contour, max_width=0.06)
    assert pair.width == pytest.approx(0.04, abs=1.5e-3) and pair.width <= 0.06


def test_width_limits_filter_pairs_and_no_pair_raises():
    contour = ellipse(40, 20)
    wide = plan_grasp(contour, min_width=60.0)
    assert wide.width >= 60.0 and wide.width == pytest.approx(80.0, rel=2e-3)  # the major axis
    with pytest.raises(NoGraspFound, match=r"width in \[0, 30\]"):
        plan_grasp(contour, max_width=30.0)


@pytest.mark.parametrize("make", [l_mask, star_mask])
def test_concave_shapes_give_force_closure_pairs_on_the_contour(make):
    contour = mask_contour(make())
    for order in (12, 20, 30):
        pair = plan_grasp(contour, order=order, friction=0.5)
        assert pair.force_closure and pair.margin_rad > 0 and wrench_closure(pair, 0.5)
        assert pair.score <= 0.1
        assert on_contour(pair.p1, contour) < 2.0 and on_contour(pair.p2, contour) < 2.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_noisy_contours_give_force_closure_pairs(seed):
    rng = np.random.default_rng(seed)
    for contour in (circle(40, 500), mask_contour(box_mask(90, 40, 15))[:, 0, :].astype(float)):
        noisy = contour + rng.normal(0, 0.8, contour.shape)
        pair = plan_grasp(noisy, friction=0.5)
        assert pair.force_closure and wrench_closure(pair, 0.5)


def test_rigid_motion_moves_the_grasp_with_the_shape():
    rng = np.random.default_rng(11)
    base = ellipse(45, 25, 600) * (1 + 0.08 * np.sin(3 * np.arange(600) * 2 * np.pi / 600))[:, None]
    base += rng.normal(0, 0.2, base.shape)  # no symmetry, so the choice is unique
    ref = plan_grasp(base)
    for angle, shift in ((0.7, (120, -40)), (-2.1, (3, 4)), (math.pi, (0, 0))):
        moved = plan_grasp(rigid(base, angle, shift))
        expected = rigid(np.vstack([ref.p1, ref.p2]), angle, shift)
        np.testing.assert_allclose(np.vstack([moved.p1, moved.p2]), expected, atol=1e-6)
        np.testing.assert_allclose(np.vstack([moved.n1, moved.n2]), rigid(np.vstack([ref.n1, ref.n2]), angle, (0, 0)),
                                   atol=1e-9)
        assert moved.score == pytest.approx(ref.score, abs=1e-9)


def test_frictionless_pairs_are_never_force_closure():
    """Two frictionless point contacts cannot resist every wrench (4 are needed in the plane)."""
    contour = mask_contour(box_mask(80, 40))
    with pytest.raises(NoGraspFound, match="frictionless"):
        plan_grasp(contour, friction=0.0)
    pair = plan_grasp(contour, friction=0.0, require_force_closure=False)
    assert not pair.force_closure and pair.margin_rad <= 0
    assert not wrench_closure(pair, 0.0)
    assert pair.score < 1e-3  # still the best antipodal pair of Algorithm 1
    assert pair.width == pytest.approx(39.0, abs=1.5)


@pytest.mark.parametrize("ccw", [True, False])
def test_frictionless_is_never_force_closure_even_for_exactly_opposed_normals(ccw):
    """On a circle cos θ rounds to 1 (+1 ulp): that must not pass ``θ < atan 0``."""
    contour = circle(25.0, 400, centre=(100.0, 90.0), ccw=ccw)
    with pytest.raises(NoGraspFound, match="frictionless"):
        plan_grasp(contour, friction=0.0)
    pair = plan_grasp(contour, friction=0.0, require_force_closure=False)
    assert not pair.force_closure and pair.margin_rad <= 0


def test_literal_paper_ranking_prefers_curvature_and_picks_corners():
    contour = mask_contour(box_mask(80, 40))
    literal = plan_grasp(contour, ranking="curvature")
    default = plan_grasp(contour)
    assert literal.curvature1 + literal.curvature2 > 5 * (default.curvature1 + default.curvature2)
    assert literal.width > 80  # a diagonal: the widest, rotationally unstable squeeze
    assert literal.score <= 0.1 and literal.force_closure


def test_reusing_a_fitted_model_gives_the_same_grasp():
    contour = mask_contour(l_mask())
    a = plan_grasp(contour, order=16)
    b = plan_grasp(contour, efd=fit_efd(contour, 16))
    assert (a.i, a.j) == (b.i, b.j)
