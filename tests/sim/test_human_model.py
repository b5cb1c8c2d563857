"""The simulated human: IK reaches its targets, the glove is seen, grasping needs touch, bad input fails."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from kinesym.errors import InvalidParameterError, KinesymError, UnreachableTarget
from kinesym.perception import locate
from kinesym.sim.camera import ChestCamera
from kinesym.sim.hand_motion import SPEED_RANGE, HandMotion, sample_hand_motion
from kinesym.sim.handover_sim import HAND_START, HANDOVER_BOX, HANDOVER_OBJECT
from kinesym.sim.human import GLOVE_COLOR, Human, HumanPlacementError
from kinesym.sim.world import Placement


@pytest.fixture(scope="module")
def human(world):
    h = Human(world)
    yield h
    h.remove()


def test_glove_colour_is_not_an_object_colour():
    from kinesym.sim.world import COLORS

    assert GLOVE_COLOR == "orange" and GLOVE_COLOR in COLORS
    assert HANDOVER_OBJECT.color != GLOVE_COLOR


@pytest.mark.parametrize("target", [HANDOVER_BOX[0], HANDOVER_BOX[1], 0.5 * (HANDOVER_BOX[0] + HANDOVER_BOX[1]),
                                    HAND_START])
def test_ik_puts_the_palm_on_the_target(human, target):
    err = human.set_hand(np.asarray(target, float))
    assert err < 0.005
    assert np.linalg.norm(human.hand_position() - target) < 0.005  # measured by forward kinematics


def test_unreachable_hand_target_raises(human):
    with pytest.raises(UnreachableTarget):
        human.ik(np.array([0.30, -0.25, 0.0]))  # 0.9 m in front of the shoulder


def test_glove_is_perceived_near_the_palm(world, human):
    target = 0.5 * (HANDOVER_BOX[0] + HANDOVER_BOX[1])
    human.set_hand(target)
    frame = ChestCamera.for_robot("baxter", 160, 120).render(world.client)
    obs = locate(frame, GLOVE_COLOR, plan=False)
    T = frame.T_world_camera
    glove = T[:3, :3] @ obs.centroid + T[:3, 3]
    assert np.linalg.norm(glove - target) < 0.05  # the visible surface, a few cm from the palm point
    for color in ("green", "blue", "yellow", "purple"):  # the body and the robot match no object colour
        with pytest.raises(KinesymError):
            locate(frame, color, plan=False)


def test_grasp_needs_touch_and_release_frees(world, human):
    human.reset_pose()
    human.set_hand(HAND_START)
    body = world.add_object(HANDOVER_OBJECT, Placement(0.6, -0.3))
    try:
        assert not human.grasp(body) and human.holding is None  # 0.5 m away: no constraint
        human.attach(body)
        assert human.holding == body and human.touching(body)
        human.set_hand(HAND_START + np.array([-0.05, 0.0, 0.05]))
        world.step(60)
        assert human.touching(body)  # carried along
        human.release()
        assert human.holding is None and human.constraint is None
    finally:
        human.release()
        world.remove(body)


def test_min_distance_to_the_robot_is_positive_and_shrinks(world, human):
    human.reset_pose()
    far = human.min_distance(world.robot.body)
    human.set_hand(np.array([0.72, -0.40, 0.0]))
    near = human.min_distance(world.robot.body)
    assert 0.0 < near < far


@pytest.mark.parametrize("position", [(0.8, -0.2), (3.0, 0.0), (0.3, -0.1)])
def test_human_outside_the_workspace_raises(world, position):
    with pytest.raises(HumanPlacementError) as info:
        Human(world, position=position)
    assert isinstance(info.value, KinesymError)


def test_hand_motion_is_minimum_jerk_curved_and_seeded():
    m = sample_hand_motion(3, start=HAND_START, target_box=HANDOVER_BOX)
    again = sample_hand_motion(3, start=HAND_START, target_box=HANDOVER_BOX)
    assert np.allclose(m.target, again.target) and m.speed_factor == again.speed_factor
    assert SPEED_RANGE[0] <= m.speed_factor <= SPEED_RANGE[1]
    assert np.allclose(m.position(0.0), m.start) and np.allclose(m.position(m.arrival_s + 1.0), m.target)
    assert np.linalg.norm(m.velocity(m.onset_s + 1e-3)) < 0.01 and np.linalg.norm(m.velocity(m.arrival_s - 1e-3)) < 0.01
    mid = m.position(m.onset_s + m.duration_s / 2)
    line = m.target - m.start
    off = mid - m.start - line * np.dot(mid - m.start, line) / np.dot(line, line)
    assert np.linalg.norm(off) > 0.01  # the path bows away from the straight line
    speeds = [sample_hand_motion(s, start=HAND_START, target_box=HANDOVER_BOX).speed_factor for s in range(40)]
    assert min(speeds) < 0.8 and max(speeds) > 1.4


@pytest.mark.parametrize("speed", [0.5, 1.7, float("nan")])
def test_speed_out_of_range_raises(speed):
    with pytest.raises(InvalidParameterError):
        HandMotion(start=HAND_START, target=HANDOVER_BOX[0], speed_factor=speed)


def test_constraint_is_made_only_on_touch(world, human):
    human.reset_pose()
    human.set_hand(HAND_START)
    body = world.add_object(HANDOVER_OBJECT, Placement(0.6, -0.3))
    try:
        n = p.getNumConstraints(physicsClientId=world.client)
        assert not human.grasp(body)
        assert p.getNumConstraints(physicsClientId=world.client) == n
    finally:
        world.remove(body)
