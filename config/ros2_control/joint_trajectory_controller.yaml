# ros2_control's joint_trajectory_controller (Jazzy) set up as the sim's controller runs
# (config/sim.yaml, controller.*), for a UR5e on hardware. Load it with the robot's
# controller_manager; the joint names are ur_robot_driver's.
#
# The sim departs from Jazzy's defaults in two named settings:
# - allow_nonzero_velocity_at_trajectory_end: true here as well. A plan's tracking segment ends
#   at belt speed; the next segment, stamped with its absolute start time, continues from it.
# - splice_at_start_time (sim only): Jazzy's JTC has no such option. It replaces a running
#   trajectory at once, with a spline from the state at acceptance. On hardware, let the
#   executor send each segment at its start time rather than ahead of it
#   (config/executor.yaml: segment_send_lead_s: 0.0), and the hand-over is the same.
joint_trajectory_controller:
  ros__parameters:
    joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint,
             wrist_2_joint, wrist_3_joint]
    command_interfaces: [position]
    state_interfaces: [position, velocity]
    allow_partial_joints_goal: false
    allow_nonzero_velocity_at_trajectory_end: true
    interpolation_method: splines
    constraints:
      stopped_velocity_tolerance: 0.01
      goal_time: 0.5
      shoulder_pan_joint: {trajectory: 0.05, goal: 0.01}
      shoulder_lift_joint: {trajectory: 0.05, goal: 0.01}
      elbow_joint: {trajectory: 0.05, goal: 0.01}
      wrist_1_joint: {trajectory: 0.05, goal: 0.01}
      wrist_2_joint: {trajectory: 0.05, goal: 0.01}
      wrist_3_joint: {trajectory: 0.05, goal: 0.01}
