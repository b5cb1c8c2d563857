"""The API validates its arguments: unknown keys, wrong types, non-rigid poses, complex demos,
self-crossing contours, full masks and absurd sizes are specific KinesymErrors."""

from __future__ import annotations

import numpy as np
import pytest

import kinesym.types
from kinesym.domains import make_domain
from kinesym.errors import (
    ContourError,
    DemonstrationError,
    FrameError,
    InvalidParameterError,
    TransformError,
)
from kinesym.grasp.contour import as_contour, contour_from_mask
from kinesym.grasp.planner import plan_grasp
from kinesym.perception.segment import segment
from kinesym.pipeline.domains import make_domain as make_registry_domain
from kinesym.promp import ProMP, fit_demonstrations
from kinesym.promp.synthetic import reach_demos
from kinesym.symbols import collect
from kinesym.types import Demonstration, RGBDFrame
from kinesym.validate import Limits, check_options, check_rigid_transform


def test_unknown_option_keys_and_wrong_types_are_invalid_parameters():
    with pytest.raises(InvalidParameterError, match="did you mean 'width'"):
        check_options({"widht": 1.0}, {"width": float})
    with pytest.raises(InvalidParameterError, match="must be float"):
        check_options({"width": "1"}, {"width": float})
    with pytest.raises(InvalidParameterError, match="must be int"):
        check_options({"n": 2.0}, {"n": int})
    with pytest.raises(InvalidParameterError, match="must be int"):
        check_options({"n": True}, {"n": int})
    assert check_options({"width": 2, "n": 3}, {"width": float, "n": int}) == {"width": 2.0, "n": 3}
    with pytest.raises(InvalidParameterError, match="unknown option 'colour'"):
        make_registry_domain("tabletop", colour="red")
    with pytest.raises(InvalidParameterError, match="must be str"):
        make_registry_domain("tabletop", task=3)
    with pytest.raises(InvalidParameterError, match="unknown option"):
        fit_demonstrations(reach_demos(3, steps=(20, 30)), 5, prior=2.0)


def _rot(a):
    T = np.eye(4)
    T[:2, :2] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    T[:3, 3] = [0.1, -0.2, 0.9]
    return T


@pytest.mark.parametrize("bad", ["scaled", "sheared", "mirrored", "projective", "complex"])
def test_t_world_camera_must_be_rigid(bad):
    T = _rot(0.4)
    if bad == "scaled":
        T[:3, :3] *= 1.01
    elif bad == "sheared":
        T[0, 1] += 0.05
    elif bad == "mirrored":
        T[:3, 0] *= -1
    elif bad == "projective":
        T[3, 0] = 0.1
    else:
        T = T + 0j
    frame = dict(rgb=np.zeros((4, 5, 3), np.uint8), depth=np.ones((4, 5), np.float32), K=np.eye(3))
    with pytest.raises(FrameError if bad == "complex" else TransformError, match="T_world_camera"):
        RGBDFrame(**frame, T_world_camera=T)
    assert issubclass(TransformError, InvalidParameterError) and issubclass(TransformError, FrameError)
    check_rigid_transform(_rot(0.4))  # a real rotation and translation passes
    RGBDFrame(**frame, T_world_camera=_rot(-2.0))


def test_demonstrations_must_be_real_valued():
    demo = reach_demos(1, steps=(10, 12))[0]
    with pytest.raises(DemonstrationError, match="complex"):
        Demonstration(demo.t, demo.object_state, demo.joints + 1e-3j)
    arrays = [d.as_array() for d in reach_demos(3, steps=(20, 30))]
    with pytest.raises(DemonstrationError, match="complex"):
        ProMP(5).fit([arrays[0] + 0j, *arrays[1:]])


def test_self_crossing_contours_and_full_masks_are_contour_errors():
    bow_tie = np.array([[0, 0], [60, 30], [60, 0], [0, 30], [0, 20], [-1, 10]], float)
    pentagram = 50 * np.array([[np.cos(a), np.sin(a)] for a in np.pi / 2 + np.arange(5) * 4 * np.pi / 5])
    for contour in (bow_tie, pentagram):
        with pytest.raises(ContourError, match="self-intersecting"):
            as_contour(contour)
        with pytest.raises(ContourError, match="self-intersecting"):
            plan_grasp(contour)
    with pytest.raises(ContourError, match="fills the whole image"):
        contour_from_mask(np.ones((30, 40), bool))
    with pytest.raises(ContourError, match="complex"):
        as_contour(bow_tie + 1j)
    # the few-pixel zig-zag of sensor noise is not a crossing worth refusing
    t = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    noisy = np.c_[40 * np.cos(t), 20 * np.sin(t)] + np.random.default_rng(0).normal(0, 0.4, (300, 2))
    assert as_contour(noisy).shape == (300, 2)


def test_sizes_are_checked_before_allocating(monkeypatch):
    with pytest.raises(InvalidParameterError, match="n_basis"):
        ProMP(10**7)
    with pytest.raises(DemonstrationError, match="basis functions"):
        ProMP(60).fit(reach_demos(3, steps=(20, 30)))
    with pytest.raises(InvalidParameterError, match="n_samples"):
        collect(make_domain("treasure"), 10**12)
    with pytest.raises(InvalidParameterError, match="kernel_px"):
        segment(np.zeros((8, 8, 3), np.uint8), "green", kernel_px=10**6)
    monkeypatch.setattr(kinesym.types, "LIMITS", Limits(max_pixels=100))
    with pytest.raises(FrameError, match="pixels"):
        RGBDFrame(rgb=np.zeros((20, 20, 3), np.uint8), depth=np.ones((20, 20), np.float32), K=np.eye(3))
