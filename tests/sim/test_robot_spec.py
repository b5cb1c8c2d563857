"""Robot specs: lookup, validation, and that the loaded robot follows its spec."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import kinesym.sim as sim
from kinesym.errors import InvalidParameterError
from kinesym.robots import quaternion_from_rpy
from kinesym.sim.robot_spec import BAXTER, PANDA, ROBOT_SPECS, RobotSpec, get_robot_spec


def test_the_shipped_specs_are_found_by_name_and_exported():
    assert set(ROBOT_SPECS) == {"baxter", "panda"}
    assert get_robot_spec("baxter") is BAXTER and get_robot_spec("Panda") is PANDA
    assert get_robot_spec(PANDA) is PANDA
    assert sim.RobotSpec is RobotSpec and sim.get_robot_spec is get_robot_spec and sim.ROBOT_SPECS is ROBOT_SPECS
    assert BAXTER.n_joints == 7 and PANDA.n_joints == 7


@pytest.mark.parametrize("name", ["ur5", "", None, 3])
def test_unknown_robots_raise_invalid_parameter(name):
    with pytest.raises(InvalidParameterError, match="unknown robot"):
        get_robot_spec(name)


def test_a_spec_is_frozen_and_validated():
    with pytest.raises(AttributeError):
        BAXTER.finger_force_n = 5.0  # type: ignore[misc]
    with pytest.raises(InvalidParameterError, match="max_opening_m"):
        replace(BAXTER, max_opening_m=0.2)  # wider than the open gap
    with pytest.raises(InvalidParameterError, match="finger_friction"):
        replace(BAXTER, finger_friction=-1.0)
    with pytest.raises(InvalidParameterError, match="urdf_source"):
        replace(BAXTER, urdf_source="ros")
    with pytest.raises(InvalidParameterError, match="home_q"):
        replace(BAXTER, home_q=(0.0, 0.0))


def test_gripper_facts_follow_from_the_spec():
    # Baxter: fingers open in opposite directions, widened to 3 cm each, 4.5 mm closed gap
    assert BAXTER.finger_limits == ((0.0, 0.03), (-0.03, 0.0))
    assert BAXTER.open_gap_m == pytest.approx(0.0645)
    assert BAXTER.finger_targets(0.01) == [0.01, -0.01]
    assert BAXTER.finger_targets(1.0) == [0.03, -0.03]  # clipped to the travel
    assert PANDA.finger_limits == ((0.0, 0.04), (0.0, 0.04))
    assert PANDA.finger_targets(0.02) == [0.02, 0.02]
    for spec in ROBOT_SPECS.values():
        assert spec.max_opening_m <= spec.open_gap_m
        assert spec.planner_friction <= spec.finger_friction


@pytest.mark.parametrize("spec", [BAXTER, PANDA])
def test_grasp_yaws_wrap_into_the_half_turn_around_the_spec_centre(spec):
    for yaw in np.linspace(-7.0, 7.0, 29):
        wrapped = spec.wrap_grasp_yaw(yaw)
        assert abs(wrapped - spec.grasp_yaw_center_rad) <= np.pi / 2 + 1e-12
        assert np.isclose(np.sin(2 * (wrapped - yaw)), 0.0, atol=1e-9)  # same line of closing


def test_the_world_robot_reads_its_spec(world):
    robot = world.robot
    assert robot.spec == BAXTER and robot.n_joints == BAXTER.n_joints == len(robot.arm)
    assert robot.lower.shape == (robot.n_joints,) and world.ready_q.shape == (robot.n_joints,)
    pos, _ = robot.fk(world.ready_q)
    assert np.linalg.norm(pos - np.array(BAXTER.ready_position)) < 1e-3
    assert isinstance(robot, sim.Robot) and not hasattr(sim, "Baxter")


def test_robot_overrides_replace_spec_fields():
    with sim.World("panda", robot_kwargs={"finger_limit_m": 0.025, "finger_force_n": 15.0}) as w:
        assert w.robot.spec.finger_travel_m == 0.025 and w.robot.finger_limit_m == 0.025
        assert w.robot.spec.finger_force_n == 15.0
        assert w.robot.spec.max_opening_m <= w.robot.spec.open_gap_m
        w.robot.reset_gripper()
        w.step(10)
        assert w.robot.finger_positions()[0] == pytest.approx(0.025, abs=1e-3)


def test_the_camera_mount_and_the_demo_config_come_from_the_spec():
    from kinesym.pipeline import DemoConfig
    from kinesym.sim.camera import ChestCamera

    cam = ChestCamera.for_robot("panda", 64, 48)
    assert np.allclose(cam.T_world_camera[:3, 3], PANDA.camera_eye)
    axis = np.array(PANDA.camera_target) - np.array(PANDA.camera_eye)
    assert np.allclose(cam.T_world_camera[:3, 2], axis / np.linalg.norm(axis))  # optical z looks at the target
    assert DemoConfig(robot="panda").robot == "panda"
    with pytest.raises(InvalidParameterError, match="robot"):
        DemoConfig(robot="ur5")


def test_cli_demo_rejects_an_unknown_robot_in_one_line():
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-m", "kinesym", "demo", "--robot", "ur5"], capture_output=True, text=True,
                         timeout=60)
    assert res.returncode == 2
    assert "--robot" in res.stderr and "ur5" in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_the_palm_height_bounds_how_deep_a_standing_object_is_grasped():
    from kinesym.sim.grasp_exec import PALM_CLEARANCE_M, grasp_pose_from_points
    from kinesym.sim.world import TABLE_TOP_Z

    points = np.array([[0.64, -0.26, TABLE_TOP_Z + 0.05], [0.64, -0.30, TABLE_TOP_Z + 0.05]])
    top = TABLE_TOP_Z + 0.10  # a standing 10 cm object
    free, yaw = grasp_pose_from_points(points, robot="panda")
    assert free[2] == pytest.approx(TABLE_TOP_Z + 0.05)
    for spec in (BAXTER, PANDA):
        pos, yaw_top = grasp_pose_from_points(points, robot=spec, top_z=top)
        assert pos[2] == pytest.approx(max(free[2], top - spec.palm_height_m + PALM_CLEARANCE_M))
        assert yaw_top == pytest.approx(spec.wrap_grasp_yaw(yaw))
    assert grasp_pose_from_points(points, robot="baxter", top_z=top)[0][2] == pytest.approx(free[2])  # long fingers
    assert grasp_pose_from_points(points, robot="panda", top_z=top)[0][2] > free[2] + 0.02  # short fingers


@pytest.mark.parametrize("name", ["baxter", "panda"])
def test_opening_inverts_the_finger_targets(name):
    spec = get_robot_spec(name)
    for travel in (0.0, 0.4 * spec.finger_travel_m, spec.finger_travel_m):
        expected = spec.tip_gap_closed_m + 2.0 * travel
        assert abs(spec.opening_m(spec.finger_targets(travel)) - expected) < 1e-12


def test_a_spec_states_every_field_and_a_missing_one_is_an_error():
    from dataclasses import MISSING, fields

    assert all(f.default is MISSING and f.default_factory is MISSING for f in fields(RobotSpec))
    values = {f.name: getattr(PANDA, f.name) for f in fields(RobotSpec)}
    assert RobotSpec(**values) == PANDA
    for name in ("ready_position", "ready_yaw", "shoulder_xy", "reach_x", "camera_eye", "finger_force_n", "dt"):
        with pytest.raises(TypeError, match=name):
            RobotSpec(**{k: v for k, v in values.items() if k != name})


def test_reach_box_and_shoulder_are_validated():
    with pytest.raises(InvalidParameterError, match="reach_x"):
        replace(PANDA, reach_x=(0.8, 0.45))
    with pytest.raises(InvalidParameterError, match="shoulder_xy"):
        replace(PANDA, shoulder_xy=(0.1, float("nan")))
    assert PANDA.in_reach((0.6, -0.3)) and not PANDA.in_reach((0.95, -0.3))


def test_the_pure_top_down_quaternion_is_pybullets_euler_convention():
    import pybullet as p

    for rpy in [(np.pi, 0.0, 0.0), (0.3, -0.7, 1.9), (-2.0, 0.4, -0.1)]:
        ours = np.array(quaternion_from_rpy(*rpy))
        theirs = np.array(p.getQuaternionFromEuler(rpy))
        assert np.allclose(ours, theirs, atol=1e-12) or np.allclose(ours, -theirs, atol=1e-12)
    for spec in ROBOT_SPECS.values():
        R = np.array(p.getMatrixFromQuaternion(spec.top_down_quaternion(0.4))).reshape(3, 3)
        assert np.allclose(R[:, 2], [0.0, 0.0, -1.0], atol=1e-12)  # approach straight down
        assert np.allclose(R[:, 1], [np.sin(0.4), -np.cos(0.4), 0.0], atol=1e-12)  # closing direction


@pytest.mark.parametrize("name", ["baxter", "panda"])
def test_the_spec_shoulder_is_the_urdf_first_joint_axis_and_the_reach_box_is_reached(name):
    import pybullet as p

    spec = get_robot_spec(name)
    with sim.World(name) as w:
        robot = w.robot
        axis = p.getJointInfo(robot.body, robot.arm[0], physicsClientId=w.client)[13]
        origin = p.getLinkState(robot.body, robot.arm[0], physicsClientId=w.client)[4]
        assert np.allclose(axis, [0.0, 0.0, 1.0]) and np.allclose(origin[:2], spec.shoulder_xy, atol=1e-5)
        # the reach box's corners, top-down 3 cm above the table, over the wrist's half turn of yaws
        c = spec.grasp_yaw_center_rad
        for x in spec.reach_x:
            for y in spec.reach_y:
                for yaw in (c - np.pi / 2 + 0.01, c, c + np.pi / 2 - 0.01):
                    q = robot.ik(np.array([x, y, -0.17]), robot.top_down(yaw), seed=w.ready_q)
                    assert np.linalg.norm(robot.fk(q)[0] - [x, y, -0.17]) < 2e-3
