"""Close-lift-hold judged from physics: a held object succeeds, a dropped or missed one fails."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.errors import InvalidParameterError
from kinesym.sim.grasp_exec import (
    close_gripper,
    grasp_lift_hold,
    grasp_pose_from_points,
    judge_hold,
    lift,
)
from kinesym.sim.robot import top_down_quaternion
from kinesym.sim.world import TABLE_TOP_Z, ObjectSpec, Placement


def _reach_down(world, target, yaw):
    """Scripted approach: above the target, then straight down (IK + tracking)."""
    robot = world.robot
    above = target + np.array([0.0, 0.0, 0.15])
    q_above = robot.ik(above, top_down_quaternion(yaw), seed=world.ready_q)
    path = [world.ready_q, q_above]
    for s in np.linspace(0, 1, 6)[1:]:
        path.append(robot.ik(above + s * (target - above), top_down_quaternion(yaw), seed=path[-1]))
    robot.track(np.array([0.0, 1.2] + [1.2 + 0.15 * k for k in range(1, 6)]), np.array(path), world.step, world.dt,
                settle_s=0.2)


@pytest.mark.parametrize("orientation,height", [("vertical", 0.05), ("horizontal", 0.02)])
def test_a_lifted_and_held_cylinder_counts_as_success(clean_world, orientation, height):
    body = clean_world.add_object(ObjectSpec(), Placement(0.63, -0.30, 0.4, orientation))
    clean_world.settle(0.1)
    target = np.array([0.63, -0.30, TABLE_TOP_Z + height])
    _reach_down(clean_world, target, 0.4 + np.pi)
    result = grasp_lift_hold(clean_world, body)
    assert result.success, result
    assert result.lift_m >= 0.05 and all(result.contacts)
    assert 0.0 < result.finger_q[0] < clean_world.robot.finger_limit_m


def test_a_dropped_object_is_a_failure(clean_world):
    body = clean_world.add_object(ObjectSpec(), Placement(0.63, -0.30, 0.0, "vertical"))
    clean_world.settle(0.1)
    rest_z = clean_world.object_pose(body)[0][2]
    _reach_down(clean_world, np.array([0.63, -0.30, TABLE_TOP_Z + 0.05]), np.pi)
    close_gripper(clean_world)
    lift(clean_world, height_m=0.10)
    clean_world.robot.command_gripper(clean_world.robot.finger_limit_m)  # let go during the hold
    result = judge_hold(clean_world, body, rest_z)
    assert not result.success
    assert result.reason in {"dropped", "not lifted"}
    assert result.lift_m < 0.05


def test_closing_beside_the_object_is_a_failure(clean_world):
    body = clean_world.add_object(ObjectSpec(), Placement(0.63, -0.30, 0.0, "vertical"))
    clean_world.settle(0.1)
    _reach_down(clean_world, np.array([0.63, -0.18, TABLE_TOP_Z + 0.05]), np.pi)  # 12 cm to the side
    result = grasp_lift_hold(clean_world, body)
    assert not result.success and result.reason == "not lifted"
    assert result.contacts == (False, False)


def test_grasp_pose_from_points_centres_the_fingers_and_wraps_the_yaw():
    pts = np.array([[0.6, -0.28, -0.15], [0.6, -0.32, -0.15]])  # across world y
    pos, yaw = grasp_pose_from_points(pts, robot="baxter")
    np.testing.assert_allclose(pos, [0.6, -0.30, -0.15])
    assert np.pi / 2 <= yaw < 3 * np.pi / 2
    # fingers close along ±(sin ψ, −cos ψ) = ±y here
    assert abs(np.cos(yaw)) == pytest.approx(1.0)
    swapped_pos, swapped_yaw = grasp_pose_from_points(pts[::-1], robot="baxter")
    assert swapped_yaw == pytest.approx(yaw) and np.allclose(swapped_pos, pos)
    low = grasp_pose_from_points(np.array([[0.6, -0.28, TABLE_TOP_Z], [0.6, -0.32, TABLE_TOP_Z]]), robot="baxter")[0]
    assert low[2] == pytest.approx(TABLE_TOP_Z + 0.015)
    with pytest.raises(InvalidParameterError, match="coincide"):
        grasp_pose_from_points(np.array([[0.6, -0.3, -0.1], [0.6, -0.3, -0.15]]), robot="baxter")
