"""Rethink Baxter, right arm and electric parallel gripper (example-robot-data's URDF).

Measured facts (``SIM-NOTES.md``): the right arm's seven joints ``right_s0 … right_w2``; fingers
``r_gripper_l/r_finger_joint``, 0..0.0208 m each in the URDF (the right one towards negative
values), widened at run time to 0.03 m so objects up to ~6 cm fit; tip gap 4.5 mm closed; link
``right_gripper`` midway between the pads. Arm position control with 300 N·m stands in for the
real robot's gravity compensation (the URDF efforts let the arm sag ~8 mm); fingers 20 N; dt
1/240 s and 50 solver iterations gave 50/50 top-down grasp-lift-hold trials. The first joint's
vertical axis stands at world (0.0640, −0.2590) (the URDF's ``right_arm_mount``). Top-down grasps 3 cm
above the table solve to < 2 mm at every yaw of the wrist's half turn for x 0.45–0.75 m,
y −0.65..0.10 m (the reach box); at x 0.78 only y −0.40..0.05 remains, at 0.80 −0.40..0.0. The
wrist's last joint is mid-range around yaw π. The ready pose (grasp point at (0.30, −0.80, 0.25),
yaw π) keeps the arm to the side, out of the chest camera's view.
"""

from __future__ import annotations

import math

from kinesym.robots.spec import KINECT_V2_HFOV_DEG, Z_DOWN_RPY, RobotSpec

BAXTER = RobotSpec(
    name="baxter",
    urdf_source="example-robot-data",
    urdf_relpath="example-robot-data/robots/baxter_description/urdf/baxter.urdf",
    arm_joints=("right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2"),
    grasp_link="right_gripper",
    finger_joints=("r_gripper_l_finger_joint", "r_gripper_r_finger_joint"),
    finger_signs=(1.0, -1.0),
    finger_urdf_travel_m=0.020833,
    finger_travel_m=0.03,
    finger_links=(("r_gripper_l_finger", "r_gripper_l_finger_tip"), ("r_gripper_r_finger", "r_gripper_r_finger_tip")),
    tip_gap_closed_m=0.0045,
    palm_height_m=0.100,
    max_opening_m=0.06,
    finger_force_n=20.0,
    finger_friction=1.0,
    planner_friction=0.5,
    arm_force_n=300.0,
    position_gain=0.3,
    velocity_gain=1.0,
    base_position=(0.0, 0.0, 0.0),
    base_orientation=(0.0, 0.0, 0.0, 1.0),
    home_q=(0.0,) * 7,
    ready_position=(0.30, -0.80, 0.25),
    ready_yaw=math.pi,
    shoulder_xy=(0.06402723491191864, -0.2590273916721344),  # the URDF right_arm_mount, as PyBullet places it
    reach_x=(0.45, 0.75),
    reach_y=(-0.65, 0.10),
    top_down_rpy=Z_DOWN_RPY,
    grasp_yaw_center_rad=math.pi,
    camera_eye=(0.15, -0.05, 0.62),
    camera_target=(0.68, -0.30, -0.20),
    camera_hfov_deg=KINECT_V2_HFOV_DEG,
    dt=1.0 / 240.0,
    solver_iterations=50,
)
