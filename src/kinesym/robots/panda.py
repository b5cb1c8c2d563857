"""Franka Emika Panda with its hand: PyBullet's own ``franka_panda/panda.urdf``.

(example-robot-data's ``panda_description`` loads too; this one ships with PyBullet and has a
``panda_grasptarget`` link midway between the fingertips.) Measured on this URDF:

* fingers ``panda_finger_joint1/2``, 0..0.04 m each, both opening towards positive values; tip gap 0
  closed, 8 cm open; the planner may use 7.5 cm. The palm (hand collision hull) is 3.5 cm above the
  grasp point and the fingertips reach 1.1 cm below it, so standing 10 cm objects are grasped
  near their top (:func:`~kinesym.sim.grasp_exec.grasp_target`).
* Mount: base on a stand level with the table top, 34 cm behind its near edge (x = 0.44) and
  centred on the demonstrated region's y: base (0.10, −0.28, −0.20) in Baxter's world frame; the
  first joint's axis stands on the base origin.
* Reachable table area (``Robot.ik``, top-down, grasp point 3 cm above the top, both yaw 0 and 90°
  within 1 mm, 5 cm grid): x 0.45–0.65 m for y −0.85..+0.40 (the table's whole width but its last
  5 cm); x 0.70: y −0.80..+0.25; 0.75: −0.70..+0.15; 0.80: −0.65..+0.10; 0.85: −0.55..0.00; 0.90:
  −0.30..−0.25; nothing from x = 0.95. The reach box is the rectangle x 0.45–0.80, y −0.65..0.10
  inside it (every yaw of the wrist's half turn solves to < 2 mm there), which holds Baxter's
  (x 0.45–0.75), so the collaborative table's layouts hold for both robots.
* Wrist: with the gripper pointing down over that area, ``panda_joint7`` ≈ 0.5 − 1.1 ψ rad, so grasp
  yaws are wrapped around ψ = 0 (the same lines of closing as Baxter's window around π); the ready
  pose (grasp point at (0.35, −0.62, 0.15), yaw 0) keeps the arm at the right edge of the camera view.
* Physics as Baxter's (dt 1/240 s, 50 iterations, finger friction 1.0); fingers 40 N (the real hand
  holds 70 N continuously); arm position control with 300 N·m stands in for gravity compensation.
  Scripted top-down grasp-lift-hold of the default cylinder and the 4×4×10 cm box, standing and
  lying, random yaw over the demonstrated region: 16/16.
* Camera: the same Kinect as Baxter's, on a tripod behind the arm, looking at the same table point,
  but 27 cm lower than Baxter's chest (eye z 0.35 m, 0.55 m above the table top): the Panda's hand
  is wide across its fingers, and held top-down at a handover it hid the partner's glove from the
  chest-height view at the end of the reach (teacher handovers, seed 0: 2 of 3 ``give``
  demonstrations lost the glove for more than 0.2 s before the hand arrived, unusable; from the
  lower mount 3 of 3 and 3 of 3 ``take`` were kept).
"""

from __future__ import annotations

from kinesym.robots.spec import KINECT_V2_HFOV_DEG, Z_DOWN_RPY, RobotSpec

PANDA = RobotSpec(
    name="panda",
    urdf_source="pybullet_data",
    urdf_relpath="franka_panda/panda.urdf",
    arm_joints=tuple(f"panda_joint{k}" for k in range(1, 8)),
    grasp_link="panda_grasptarget",
    finger_joints=("panda_finger_joint1", "panda_finger_joint2"),
    finger_signs=(1.0, 1.0),
    finger_urdf_travel_m=0.04,
    finger_travel_m=0.04,
    finger_links=(("panda_leftfinger",), ("panda_rightfinger",)),
    tip_gap_closed_m=0.0,
    palm_height_m=0.035,
    max_opening_m=0.075,
    finger_force_n=40.0,
    finger_friction=1.0,
    planner_friction=0.5,
    arm_force_n=300.0,
    position_gain=0.3,
    velocity_gain=1.0,
    base_position=(0.10, -0.28, -0.20),
    base_orientation=(0.0, 0.0, 0.0, 1.0),
    home_q=(0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
    ready_position=(0.35, -0.62, 0.15),
    ready_yaw=0.0,
    shoulder_xy=(0.10, -0.28),
    reach_x=(0.45, 0.80),
    reach_y=(-0.65, 0.10),
    top_down_rpy=Z_DOWN_RPY,
    grasp_yaw_center_rad=0.0,
    camera_eye=(0.15, -0.05, 0.35),
    camera_target=(0.68, -0.30, -0.20),
    camera_hfov_deg=KINECT_V2_HFOV_DEG,
    dt=1.0 / 240.0,
    solver_iterations=50,
)
