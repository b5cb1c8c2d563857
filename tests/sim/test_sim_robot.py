"""Baxter's right arm: IK within limits, unreachable targets, wrapping, tracking."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.errors import InvalidParameterError, UnreachableTarget
from kinesym.sim.robot import top_down_quaternion
from kinesym.sim.world import TABLE_TOP_Z


def test_arm_has_the_seven_right_joints_with_urdf_limits(world):
    robot = world.robot
    assert len(robot.arm) == len(robot.spec.arm_joints) == 7 and robot.spec.name == "baxter"
    assert np.all(robot.lower < robot.upper)
    # right_e1 is the only joint whose range excludes large negative angles (-0.05 .. 2.618)
    assert robot.lower[3] == pytest.approx(-0.05) and robot.upper[3] == pytest.approx(2.618)


@pytest.mark.parametrize("xyz,yaw", [((0.6, -0.3, TABLE_TOP_Z + 0.05), np.pi), ((0.75, -0.15, -0.05), 2.5),
                                     ((0.52, -0.45, TABLE_TOP_Z + 0.02), 4.0)])
def test_ik_reaches_top_down_poses_within_a_millimetre_and_the_limits(clean_world, xyz, yaw):
    robot = clean_world.robot
    before = robot.joint_positions()
    q = robot.ik(np.array(xyz), top_down_quaternion(yaw), seed=clean_world.ready_q)
    assert np.all(q >= robot.lower) and np.all(q <= robot.upper)
    pos, R = robot.fk(q)
    assert np.linalg.norm(pos - np.array(xyz)) < 1e-3
    assert R[:, 2] @ np.array([0.0, 0.0, -1.0]) > 0.999  # approach axis points down
    np.testing.assert_allclose(robot.joint_positions(), before)  # IK left the state alone


@pytest.mark.parametrize("xyz", [(2.0, -0.3, 0.0), (0.0, -0.26, 0.13), (0.6, 1.2, -0.1)])
def test_unreachable_targets_raise_unreachable_target(clean_world, xyz):
    with pytest.raises(UnreachableTarget, match="no arm configuration"):
        clean_world.robot.ik(np.array(xyz), top_down_quaternion(np.pi))


def test_ik_rejects_malformed_positions(clean_world):
    with pytest.raises(InvalidParameterError, match="position"):
        clean_world.robot.ik(np.array([0.6, np.nan, 0.0]), top_down_quaternion(0.0))


def test_wrap_brings_angles_into_limits_by_full_turns(world):
    robot = world.robot
    q = (robot.lower + robot.upper) / 2 + 0.3
    shifted = q + np.array([2 * np.pi, 0, -2 * np.pi, 0, 2 * np.pi, 0, -2 * np.pi])
    np.testing.assert_allclose(robot.wrap(shifted), q, atol=1e-12)


def test_tracking_follows_a_joint_trajectory(clean_world):
    robot = clean_world.robot
    q0 = clean_world.ready_q
    q1 = robot.ik(np.array([0.6, -0.35, 0.0]), top_down_quaternion(np.pi), seed=q0)
    s = np.linspace(0, 1, 30)[:, None]
    path = q0 + (10 * s**3 - 15 * s**4 + 6 * s**5) * (q1 - q0)
    times, joints = robot.track(np.linspace(0, 1.5, 30), path, clean_world.step, clean_world.dt, settle_s=0.2)
    assert times[-1] == pytest.approx(1.7, abs=clean_world.dt)
    assert joints.shape == (times.size, 7)
    assert np.max(np.abs(joints[-1] - q1)) < 0.01
    with pytest.raises(InvalidParameterError, match="track"):
        robot.track(np.array([0.0, 0.0]), path[:2], clean_world.step, clean_world.dt)
