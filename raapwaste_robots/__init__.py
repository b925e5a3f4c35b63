"""Robot models: kinematics, limits, workspace and collision geometry of every robot and gripper."""
