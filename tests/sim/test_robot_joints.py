"""The number of arm joints comes from the robot spec: joint vectors, tracking, reaches and demonstrations."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from kinesym.errors import InvalidParameterError
from kinesym.pipeline import execute_reach
from kinesym.pipeline.perceive import perceive_object
from kinesym.sim.camera import ChestCamera
from kinesym.sim.robot import quaternion_from_matrix
from kinesym.sim.robot_spec import PANDA
from kinesym.sim.teacher import Teacher
from kinesym.sim.world import TABLE_TOP_Z, ObjectSpec, Placement, World

#: A Panda whose last wrist joint is left out of the controlled arm: six joints by the spec alone.
PANDA6 = replace(PANDA, name="panda6", arm_joints=PANDA.arm_joints[:6], home_q=PANDA.home_q[:6])


def test_a_six_joint_spec_gives_six_joint_vectors_everywhere():
    with World(PANDA6) as world:
        robot = world.robot
        assert robot.n_joints == 6 and robot.lower.shape == (6,) and world.ready_q.shape == (6,)
        pos, R = robot.fk(world.ready_q + np.array([0.3, 0.2, 0.0, 0.2, 0.0, -0.2]))  # a pose six joints reach
        q = robot.ik(pos, quaternion_from_matrix(R), seed=world.ready_q)
        assert q.shape == (6,) and pos[2] > TABLE_TOP_Z
        t = np.linspace(0.0, 0.5, 5)
        path = world.ready_q + np.linspace(0.0, 1.0, 5)[:, None] * (q - world.ready_q)
        times, joints = robot.track(t, path, world.step, world.dt, settle_s=0.3)
        assert joints.shape == (times.size, 6)
        assert np.linalg.norm(robot.grasp_pose()[0] - robot.fk(q)[0]) < 0.01
        with pytest.raises(InvalidParameterError, match="6"):
            robot.reset_arm(np.zeros(7))
        with pytest.raises(InvalidParameterError, match=r"\(n >= 2, 6\)"):
            execute_reach(world, np.zeros((5, 7)), t)


def test_panda_demonstrations_record_the_spec_joints():
    with World("panda") as world:
        camera = ChestCamera.for_robot("panda", 320, 240)
        teacher = Teacher(world, camera, lambda frame: perceive_object(frame, "green", robot="panda")[0], seed=1)
        demo = teacher.demonstrate_grasp(ObjectSpec(), Placement(0.62, -0.30, 0.3, "horizontal"))
        assert demo.joints.shape[1] == world.robot.n_joints == PANDA.n_joints
        assert np.all(demo.joints >= world.robot.lower - 1e-6) and np.all(demo.joints <= world.robot.upper + 1e-6)
        assert demo.meta["grasp"]["success"], demo.meta["grasp"]
        assert demo.meta["reach_error_m"] < 0.005
