"""The collaborative scene's chest camera draws only what moves, and sees what a full render sees."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from kinesym.collab import PartnerPolicy
from kinesym.collab.tasks import SORT_TARGETS
from kinesym.sim.backdrop import BackdropCamera, culled_links_drawn
from kinesym.sim.camera import ChestCamera
from kinesym.sim.collab_scene import CollabScene, Layout
from kinesym.sim.third_person import third_person_camera


@pytest.fixture(scope="module")
def scene():
    with CollabScene(Layout.random(3), robot="baxter", width=160, height=120) as sc:
        sc.partner.policy = PartnerPolicy("helpful", dict(SORT_TARGETS))
        yield sc


def test_frames_equal_full_renders_while_the_partner_and_the_arm_move(scene):
    backdrop = scene.camera.camera
    assert isinstance(backdrop, BackdropCamera)
    full = ChestCamera.for_robot(scene.spec, 160, 120)
    c, robot = scene.world.client, scene.world.robot
    rng = np.random.default_rng(0)
    q0 = robot.joint_positions()
    human = scene.partner.human
    start = human.hand_position()
    for k in range(4):
        scene.step(20)
        human.set_hand(start + np.array([-0.06 * k, 0.05 * (k % 2), 0.04 * k]), tol_m=0.02)
        robot.reset_arm(q0 + rng.normal(0.0, 0.1, robot.n_joints))
        got, want = scene.render(), full.render(c)
        np.testing.assert_array_equal(got.rgb, want.rgb)
        np.testing.assert_array_equal(got.depth, want.depth)
    assert np.linalg.norm(human.hand_position() - start) > 0.05  # the partner's arm moved
    assert backdrop.backdrops == 1  # the still scene was drawn once


def test_a_reset_draws_the_backdrop_anew_and_the_frames_stay_exact(scene):
    full = ChestCamera.for_robot(scene.spec, 160, 120)
    drawn = scene.camera.camera.backdrops
    scene.reset(Layout.random(8))
    scene.step(10)
    got, want = scene.render(), full.render(scene.world.client)
    np.testing.assert_array_equal(got.rgb, want.rgb)
    # a new episode's images depend on nothing an earlier episode drew (1 and 2 collection workers agree)
    assert scene.camera.camera.backdrops == drawn + 1
    scene.render()
    assert scene.camera.camera.backdrops == drawn + 1


def test_the_third_person_view_draws_the_links_the_robot_never_sees(scene):
    c, body = scene.world.client, scene.world.robot.body
    assert scene.culled  # Baxter's idle arm and head are out of the chest camera's view
    view = third_person_camera()
    hidden = view.render(c).rgb
    with culled_links_drawn(c, body, scene.culled):
        shown = view.render(c)
    assert np.mean(np.any(shown.rgb != hidden, axis=-1)) > 0.01
    alpha = {v[1]: v[7][3] for v in p.getVisualShapeData(body, physicsClientId=c)}
    assert all(alpha[link] == 0.0 for link in scene.culled)  # hidden again afterwards
