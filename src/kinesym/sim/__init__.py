"""kinesym.sim — the simulated experiment: a robot, table, coloured objects, chest RGB-D camera.

* :class:`RobotSpec` (pure data in :mod:`kinesym.robots`, re-exported; ``robot_spec.py`` finds
  its URDF) — everything robot-specific (URDF, joints, gripper limits/force/friction/opening,
  mount, ready pose, shoulder, reach, camera, physics); :data:`ROBOT_SPECS` ``"baxter"`` and
  ``"panda"``, :func:`get_robot_spec`. Every world, scene and camera is built from one.
* :class:`World` (``world.py``) — PyBullet DIRECT scene: floor, table, the robot, objects
  (:class:`ObjectSpec` boxes/cylinders, :class:`Placement` standing/lying at any yaw), stepping.
* :class:`Robot` (``robot.py``) — the spec's arm (``n_joints`` joints, URDF
  limits), iterated IK raising :class:`~kinesym.errors.UnreachableTarget`, position-controlled
  tracking, widened gripper.
* :class:`ChestCamera` (``camera.py``) — Kinect-2-like registered RGB-D frames (TinyRenderer).
* ``grasp_exec.py`` — close, lift, hold and judge a grasp from physics (:class:`GraspResult`);
  :func:`grasp_pose_from_points` turns perceived grasp points into a gripper pose.
* :class:`Teacher` (``teacher.py``) — scripted kinesthetic demonstrations recorded as y_t.

Nothing here imports perception's detection or the ProMP (the camera reuses only the pure camera
maths of :mod:`kinesym.perception.camera`); the pipeline (:mod:`kinesym.pipeline`) wires them.
"""

from kinesym.sim._quiet import quiet_fd

with quiet_fd("stderr"):  # PyBullet prints its build time on import
    import pybullet  # noqa: F401

from kinesym.sim.camera import ChestCamera  # noqa: E402
from kinesym.sim.grasp_exec import GraspResult, grasp_lift_hold, grasp_pose_from_points
from kinesym.sim.robot import Robot, top_down_quaternion
from kinesym.sim.robot_spec import ROBOT_SPECS, RobotSpec, get_robot_spec
from kinesym.sim.teacher import Teacher, TeacherConfig
from kinesym.sim.world import ObjectSpec, Placement, World, random_placements

__all__ = [
    "ChestCamera",
    "GraspResult",
    "ObjectSpec",
    "Placement",
    "ROBOT_SPECS",
    "Robot",
    "RobotSpec",
    "Teacher",
    "TeacherConfig",
    "World",
    "get_robot_spec",
    "grasp_lift_hold",
    "grasp_pose_from_points",
    "random_placements",
    "top_down_quaternion",
]
