"""raapwaste_sim: the pybullet sorting cell that stands in for Gazebo and the robot controller.

Pure-Python core (no rclpy): the world (belt, bins, robot, stand), CDW object generation and
Poisson arrivals, a joint-trajectory controller mirroring ros2_control's
joint_trajectory_controller, the common gripper interface with the paper's attach rules, a
camera rendering RGB + segmentation, ground-truth events and detections, and the paper's
metrics (ST, SR, GS). Only ``node.py`` and ``conversions.py`` touch ROS.

Frames: the conveyor frame is the pybullet world frame: x along belt travel, z up, belt top at
z = 0, y = 0 on the belt centre line.
"""

from raapwaste_runtime.quiet import c_output_quieted

# pybullet prints its build banner on the C-level stdout when first imported; every module of
# this package imports it after this one, so the banner stays behind --verbose everywhere.
with c_output_quieted():
    import pybullet  # noqa: F401
