"""Executes manipulation plans on the robot controller and gripper, monitoring tracking."""
