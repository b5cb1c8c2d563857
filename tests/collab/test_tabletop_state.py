"""The tabletop's state vector comes from rendered frames and the gripper's sensors."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from kinesym.collab.state import SENTINEL
from kinesym.errors import KinesymError
from kinesym.pipeline.domains import make_domain


@pytest.fixture(scope="module")
def domain():
    d = make_domain("tabletop", skills_dir="unused-by-perception")
    yield d
    d.close()


def test_centroids_are_perceived_near_the_objects(domain):
    s = domain.reset(3)
    L = domain.layout_vars
    for color in domain.colors:
        assert L.visible(s, color)
        truth = domain.scene.object_position(color)
        # the camera sees the front surface: within a few cm of the centre, never exact
        err = np.linalg.norm(L.position(s, color)[:2] - truth[:2])
        assert 0.0 < err < 0.04, (color, err)
    assert not L.gripper_held(s) and not L.hand_holding(s)
    assert s[L.opening] > 0.05  # the gripper starts open
    with domain.scene.judging():
        palm = domain.scene.partner.human.hand_position()
    assert np.linalg.norm(L.hand_position(s) - palm) < 0.08  # the glove, seen by the camera


def test_object_moved_behind_the_robot_is_not_visible(domain):
    s0 = domain.reset(4)
    L = domain.layout_vars
    body = domain.scene.body("blue")
    p.resetBasePositionAndOrientation(body, [-0.6, 0.4, 0.1], [0, 0, 0, 1], physicsClientId=domain.scene.world.client)
    s = domain.perceive()
    assert not L.visible(s, "blue")
    assert np.allclose(L.position(s, "blue"), SENTINEL)
    assert L.visible(s, "green") and L.visible(s, "yellow")
    # the others did not move: the dead band keeps their estimates exactly
    i = 4 * domain.colors.index("green")
    assert np.array_equal(s[i:i + 4], s0[i:i + 4])
    # pick_blue is no longer available: availability follows the perceived state
    assert domain.available(s0)[domain.option_index("pick_blue")] == domain.reachable(s0, "blue")
    assert not domain.available(s)[domain.option_index("pick_blue")]


def test_object_in_the_hand_is_perceived_as_held_by_the_human(domain):
    domain.reset(5)
    domain.scene.hold_out("yellow", domain.scene.layout.hand)
    s = domain.perceive()
    L = domain.layout_vars
    assert L.hand_holding(s) and L.near_hand(s, "yellow") and not L.near_hand(s, "green")
    avail = dict(zip(domain.options, domain.available(s), strict=True))
    assert not avail["give_human"] and not avail["pick_yellow"]  # nothing held; yellow is in the partner's hand


@pytest.mark.parametrize("kwargs", [{"task": "tidy"}, {"colors": ("green", "red")}, {"colors": ()},
                                    {"task": "serve", "serve": "purple"}, {"colors": ("blue", "blue")}])
def test_bad_input_is_a_kinesym_error(kwargs):
    with pytest.raises(KinesymError):
        make_domain("tabletop", **kwargs)
