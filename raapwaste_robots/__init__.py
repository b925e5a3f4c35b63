"""RaapWaste robot models: kinematics, limits, workspace and collision for any robot.

One interface (:class:`RobotModel`) shared by the scheduler and the simulator, robots built
from ``config/robots/<name>.yaml`` + ``urdf/`` by :func:`load_robot`, the cell from
``config/cells/<cell>.yaml`` by :func:`load_cell`, and a python-fcl :class:`CollisionWorld`
(import it from ``raapwaste_robots.collision``; it is not imported here so the kinematics need
no compiled collision library). No rclpy.
"""

from raapwaste_robots.loader import available_robots, load_cell, load_gripper, load_robot
from raapwaste_robots.model import (
    CameraDescription,
    CellDescription,
    CollisionShape,
    DisplayableRobot,
    GripperKind,
    GripperModel,
    IKResult,
    JointLimits,
    RobotConfigError,
    RobotError,
    RobotModel,
    ShapeKind,
    UnreachableReason,
    WorkspaceCheck,
)

__all__ = [
    'CameraDescription', 'CellDescription', 'CollisionShape', 'DisplayableRobot', 'GripperKind',
    'GripperModel', 'IKResult', 'JointLimits', 'RobotConfigError', 'RobotError', 'RobotModel',
    'ShapeKind', 'UnreachableReason', 'WorkspaceCheck', 'available_robots', 'load_cell',
    'load_gripper', 'load_robot',
]
