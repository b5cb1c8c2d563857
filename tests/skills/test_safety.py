"""Speed and separation monitoring: the law, the prediction, and the arm stopping for a near hand."""

import numpy as np
import pytest

from kinesym.errors import InvalidParameterError
from kinesym.sim.camera import ChestCamera
from kinesym.sim.human import Human
from kinesym.sim.world import World
from kinesym.skills.motion import track
from kinesym.skills.safety import (
    SLOW_M,
    STOP_M,
    ConstantVelocity,
    SeparationMonitor,
    arm_points,
    speed_scale,
)


def test_speed_law_is_zero_inside_the_protective_distance_and_full_beyond_slow():
    assert speed_scale(STOP_M - 0.01) == 0.0 and speed_scale(STOP_M) == 0.0
    assert speed_scale(SLOW_M) == 1.0 and speed_scale(5.0) == 1.0
    mid = speed_scale(0.5 * (STOP_M + SLOW_M))
    assert mid == pytest.approx(0.5)
    with pytest.raises(InvalidParameterError):
        speed_scale(0.2, stop_m=0.3, slow_m=0.2)


def test_constant_velocity_extrapolates_the_last_two_sightings():
    pred = ConstantVelocity().predict(np.array([0.0, 0.1]), np.array([[0.0, 0, 0], [0.01, 0, 0]]), np.array([0.0, 0.5]))
    assert np.allclose(pred, [[0.01, 0, 0], [0.06, 0, 0]])


class _Scene:
    """What :func:`track` needs of a scene: a world with the partner, a camera, stepping and the gripper."""

    def __init__(self, world: World) -> None:
        self.world, self.camera = world, ChestCamera.for_robot(world.spec, 160, 120)

    def step(self, n: int = 1) -> None:
        self.world.step(n)

    def command_gripper(self, opening_m: float) -> None:
        self.world.robot.command_gripper(opening_m)

    def render(self):
        return self.camera.render(self.world.client)


def test_arm_stops_for_a_hand_in_its_way_and_resumes_after():
    with World("baxter", dt=1.0 / 120.0) as world:
        human, scene, robot = Human(world), _Scene(world), world.robot
        q0 = robot.ik(np.array([0.74, -0.25, 0.0]), robot.top_down(world.ready_yaw), seed=robot.joint_positions())
        robot.reset_arm(q0)
        t = np.linspace(0.0, 1.0, 20)
        q = q0 + np.linspace(0.0, 1.0, 20)[:, None] * np.array([0.2, 0, 0, 0, 0, 0, 0])
        grip = np.full(20, robot.finger_limit_m)
        free = SeparationMonitor(scene.render, robot)
        fast = track(scene, t, q, grip, monitor=free)
        assert free.stopped_s == 0.0 and fast.duration_s == pytest.approx(1.0, abs=0.05)
        # the partner's hand right at the arm's grasp point: the arm must stand still
        robot.reset_arm(q0)
        human.set_hand(arm_points(robot)[-1] + np.array([0.06, 0.0, 0.0]), tol_m=0.02)
        near = SeparationMonitor(scene.render, robot)
        stopped = track(scene, t, q, grip, monitor=near, max_stop_s=0.5)
        assert near.stopped_s >= 0.5 and stopped.duration_s > fast.duration_s + 0.4
        assert stopped.aborted == "safety stop"  # then it gave up waiting and resumed
        assert np.allclose(robot.joint_positions(), q[-1], atol=0.05)
