"""Recognition in the loop: box symmetries, the 9 dims a recognised pose implies, a rendered box."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kinesym.cli import main
from kinesym.errors import InvalidParameterError, NoGraspFound
from kinesym.perception.camera import camera_to_world
from kinesym.pipeline import DemoConfig
from kinesym.pipeline.recognition import (
    box_symmetries,
    closing_axes,
    perceive_recognized,
    perception_errors,
    rotation_error_deg,
    state9_from_pose,
)
from kinesym.sim.grasp_exec import grasp_pose_from_points
from kinesym.sim.robot_spec import get_robot_spec
from kinesym.sim.world import ObjectSpec, Placement

BOX = ObjectSpec("box", (0.04, 0.04, 0.10), "blue")
HALF = np.array([0.02, 0.02, 0.05])


@pytest.fixture(scope="module")
def world():
    from kinesym.sim.world import World

    w = World("baxter")
    yield w
    w.close()


@pytest.mark.parametrize(("half", "n"), [((0.01, 0.02, 0.03), 4), ((0.02, 0.02, 0.05), 8), ((0.03, 0.03, 0.03), 24)])
def test_box_symmetries_are_the_rotations_that_keep_the_box(half, n: int) -> None:
    syms = box_symmetries(np.array(half))
    assert len(syms) == n
    for S in syms:
        np.testing.assert_allclose(S.T @ S, np.eye(3))
        assert np.linalg.det(S) == pytest.approx(1.0)
        np.testing.assert_allclose(np.abs(S) @ np.array(half), half)


def test_rotation_error_is_zero_up_to_symmetry_and_measures_other_turns() -> None:
    R = Rotation.from_euler("xyz", [0.3, -0.2, 1.1]).as_matrix()
    for S in box_symmetries(HALF):
        assert rotation_error_deg(R @ S, R, HALF) == pytest.approx(0.0, abs=1e-5)
    turned = R @ Rotation.from_euler("z", 30, degrees=True).as_matrix()
    assert rotation_error_deg(turned, R, HALF) == pytest.approx(30.0, abs=1e-6)
    tilted = R @ Rotation.from_euler("x", 50, degrees=True).as_matrix()  # x turns 90° are no symmetry here
    assert rotation_error_deg(tilted, R, HALF) == pytest.approx(50.0, abs=1e-6)


def test_state9_from_pose_puts_the_grasp_at_the_recognised_centre() -> None:
    robot = get_robot_spec("baxter")
    T_world_camera = np.eye(4)
    T_world_camera[:3, :3] = Rotation.from_euler("x", -150, degrees=True).as_matrix()
    T_world_camera[:3, 3] = [0.2, -0.1, 0.6]
    for yaw, lying in [(0.4, False), (-1.0, False), (0.7, True)]:
        T = np.eye(4)
        R = Rotation.from_euler("z", yaw).as_matrix()
        if lying:
            R = R @ Rotation.from_euler("y", 90, degrees=True).as_matrix()
        T[:3, :3], T[:3, 3] = R, [0.65, -0.3, 0.02 if lying else 0.05]
        s9 = state9_from_pose(T, HALF, T_world_camera, robot)
        points = camera_to_world(T_world_camera, s9[3:].reshape(2, 3))
        centroid = camera_to_world(T_world_camera, s9[:3])
        position, grasp_yaw = grasp_pose_from_points(points, centroid=centroid, eye=T_world_camera[:3, 3], robot=robot)
        np.testing.assert_allclose(position, T[:3, 3], atol=1e-9)
        assert np.linalg.norm(points[1] - points[0]) == pytest.approx(0.04)
        assert points[0, 1] >= points[1, 1]  # grasp point 1 on the robot's left
        closing = (points[1] - points[0]) / 0.04
        assert any(abs(closing @ a) == pytest.approx(1.0) for a, _ in closing_axes(R, HALF, robot.max_opening_m))
        assert abs(grasp_yaw - robot.grasp_yaw_center_rad) <= np.pi / 4 + 1e-9  # the axis nearest mid-range
    with pytest.raises(NoGraspFound, match="no face pair"):
        state9_from_pose(np.eye(4), np.array([0.05, 0.05, 0.05]), T_world_camera, robot)  # 10 cm wide


def test_lying_box_closes_across_its_width_not_its_length() -> None:
    R = Rotation.from_euler("z", 30, degrees=True).as_matrix() @ Rotation.from_euler("y", 90, degrees=True).as_matrix()
    axes = closing_axes(R, HALF, 0.06)
    assert len(axes) == 1 and abs(axes[0][0] @ R[:, 1]) == pytest.approx(1.0)


def test_a_rendered_box_is_recognised_and_beats_the_colour_mask(world) -> None:
    from kinesym.sim.camera import ChestCamera

    camera = ChestCamera.for_robot("baxter", 640, 480, seed=0)  # a plain box needs ~3 000 pixels
    world.clear()
    world.reset_robot()
    body = world.add_object(BOX, Placement(0.66, -0.33, 0.76, "vertical"))
    world.settle(0.2)
    state9, obs = perceive_recognized(camera.render(world.client), BOX, robot="baxter")
    position, rotation = world.object_pose(body)
    errors = perception_errors(obs, state9, BOX, position, rotation, robot="baxter")
    assert errors["recognized_centre_error_m"] < 0.005
    assert errors["recognized_rotation_error_deg"] < 3.0
    assert errors["recognized_yaw_error_deg"] < 3.0
    assert errors["mask_yaw_error_deg"] > 10.0  # this standing box seen obliquely: the mask grasp is skewed


def test_recognize_needs_a_box(capsys) -> None:
    with pytest.raises(InvalidParameterError, match="box"):
        DemoConfig(recognize=True)
    with pytest.raises(InvalidParameterError, match="box"):
        DemoConfig(recognize=True, target="human", spec=BOX)
    assert main(["demo", "--recognize", "--trials", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--object box" in err
