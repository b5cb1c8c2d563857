"""The backdrop camera gives the image a full render gives, and redraws its backdrop when a still link moves."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from kinesym.pipeline.handover_run import HandoverConfig, motions
from kinesym.sim.backdrop import BackdropCamera, links_moving_with, still_links
from kinesym.sim.handover_sim import HandoverScene


@pytest.fixture(scope="module")
def scene():
    sc = HandoverScene.create("baxter", width=96, height=72)
    yield sc
    sc.close()


def test_moving_links_are_those_below_a_driven_joint(scene):
    robot = scene.robot
    moving = links_moving_with(scene.world.client, robot.body, robot.arm)
    assert set(robot.arm) <= moving
    parents = {j: p.getJointInfo(robot.body, j, physicsClientId=scene.world.client)[16] for j in moving}
    assert all(parents[j] in moving or j in robot.arm for j in moving)  # closed under children
    assert links_moving_with(scene.world.client, robot.body, []) == set()


@pytest.mark.parametrize("direction", ["give", "take"])
def test_composited_frames_equal_full_renders(scene, direction):
    cam = scene.camera
    assert isinstance(cam, BackdropCamera)
    motion = motions(HandoverConfig(seed=3), direction, 1, unseen=True)[0]
    scene.reset(direction, motion)
    c = scene.world.client
    rng = np.random.default_rng(0)
    for s in (0.0, 0.4, 0.8, 1.0):
        scene.human._reset(scene.human.ik(motion.position(s * motion.arrival_s)))
        scene.robot.reset_arm(scene.q_start + rng.normal(0.0, 0.15, scene.robot.n_joints))
        got, want = cam.render(c), cam.camera.render(c)
        # the backdrop may be of still links jittered by up to STILL_TOL: an edge pixel may differ
        assert np.mean(np.any(got.rgb != want.rgb, axis=-1)) < 1e-3
        assert np.max(np.abs(got.depth - want.depth)) < 1e-4
        cam._poses = None  # a backdrop drawn now: pixel for pixel
        got = cam.render(c)
        np.testing.assert_array_equal(got.rgb, want.rgb)
        np.testing.assert_array_equal(got.depth, want.depth)


def test_a_moved_still_link_redraws_the_backdrop(scene):
    c, cam = scene.world.client, scene.camera
    cam.render(c)
    drawn = cam.backdrops
    cam.render(c)
    assert cam.backdrops == drawn  # nothing still moved
    table = scene.world.table
    pos, orn = p.getBasePositionAndOrientation(table, physicsClientId=c)
    try:
        p.resetBasePositionAndOrientation(table, [pos[0] - 0.3, pos[1], pos[2]], orn, physicsClientId=c)
        got = cam.render(c)
        assert cam.backdrops == drawn + 1
        np.testing.assert_array_equal(got.rgb, cam.camera.render(c).rgb)
    finally:
        p.resetBasePositionAndOrientation(table, pos, orn, physicsClientId=c)


def test_still_links_leave_out_the_driven_chain(scene):
    c, human = scene.world.client, scene.human
    still = still_links(c, [scene.world.table], {human.body: human.arm})
    assert (scene.world.table, -1) in still and (human.body, -1) in still
    assert not {(human.body, j) for j in human.arm} & set(still)
