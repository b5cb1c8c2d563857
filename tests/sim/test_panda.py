"""The Franka Panda spec in physics: the arm reaches the demonstrated region and grasps, lifts and holds."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from kinesym.sim.camera import ChestCamera
from kinesym.sim.grasp_exec import grasp_lift_hold, grasp_target, perceived_top_z
from kinesym.sim.robot_spec import PANDA
from kinesym.sim.teacher import check_reachable
from kinesym.sim.world import TABLE_TOP_Z, ObjectSpec, Placement, World

BOX = ObjectSpec("box", (0.04, 0.04, 0.10), "blue")


@pytest.fixture(scope="module")
def panda():
    w = World("panda")
    yield w
    w.close()


@pytest.fixture
def clean_panda(panda):
    panda.clear()
    panda.reset_robot()
    return panda


def _reach_down(world, target, yaw):
    """Scripted approach: above the target, then straight down (IK + tracking)."""
    robot = world.robot
    above = target + np.array([0.0, 0.0, 0.15])
    path = [world.ready_q, robot.ik(above, robot.top_down(yaw), seed=world.ready_q)]
    for s in np.linspace(0, 1, 6)[1:]:
        path.append(robot.ik(above + s * (target - above), robot.top_down(yaw), seed=path[-1]))
    robot.track(np.array([0.0, 1.2] + [1.2 + 0.15 * k for k in range(1, 6)]), np.array(path), world.step, world.dt,
                settle_s=0.2)


def test_the_panda_is_built_from_its_spec(panda):
    robot = panda.robot
    assert robot.spec is PANDA and robot.n_joints == 7 == len(PANDA.arm_joints)
    assert panda.ready_q.shape == (robot.n_joints,)
    assert np.all(panda.ready_q >= robot.lower) and np.all(panda.ready_q <= robot.upper)
    assert np.linalg.norm(robot.fk(panda.ready_q)[0] - np.array(PANDA.ready_position)) < 1e-3
    # the first joint's axis stands on the base origin, 0.333 m above it (Panda URDF)
    shoulder = np.array(p.getLinkState(robot.body, robot.arm[0], physicsClientId=panda.client)[4])
    assert np.allclose(shoulder, np.array(PANDA.base_position) + [0.0, 0.0, 0.333], atol=1e-6)


@pytest.mark.parametrize("xy", [(0.56, -0.38), (0.72, -0.18), (0.56, -0.18), (0.72, -0.38), (0.50, 0.05)])
def test_the_demonstrated_region_is_reachable_top_down(clean_panda, xy):
    robot = clean_panda.robot
    for yaw in (PANDA.grasp_yaw_center_rad - 1.2, PANDA.grasp_yaw_center_rad + 1.2):
        q = robot.ik(np.array([*xy, TABLE_TOP_Z + 0.03]), robot.top_down(yaw), seed=clean_panda.ready_q)
        assert np.all(q >= robot.lower) and np.all(q <= robot.upper)
    check_reachable(robot, ObjectSpec(), Placement(*xy))


@pytest.mark.parametrize("spec,orientation", [(ObjectSpec(), "horizontal"), (BOX, "vertical")])
def test_a_perceived_top_down_grasp_lifts_and_holds(clean_panda, spec, orientation):
    world = clean_panda
    body = world.add_object(spec, Placement(0.64, -0.28, 0.5, orientation))
    world.settle(0.1)
    camera = ChestCamera.for_robot(PANDA, 320, 240)
    frame = camera.render(world.client)
    centre = world.object_pose(body)[0]
    top = perceived_top_z(frame, centre, 0.035)
    assert top == pytest.approx(TABLE_TOP_Z + (0.10 if orientation == "vertical" else 0.04), abs=0.01)
    # contacts straight across the object (what the planner would choose), world frame
    across = np.array([-np.sin(0.5), np.cos(0.5), 0.0]) * 0.02
    points = np.array([centre + across, centre - across])
    target, yaw = grasp_target(frame, points, centre, robot=PANDA)
    assert target[2] >= top - PANDA.palm_height_m  # the palm stays above the object's top
    _reach_down(world, target, yaw)
    result = grasp_lift_hold(world, body)
    assert result.success, result
    lo, hi = PANDA.finger_limits[0]
    assert all(result.contacts) and lo < result.finger_q[0] < hi
