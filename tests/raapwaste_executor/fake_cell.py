"""A fake robot cell for executor node tests, run as its own process (like py_trees_ros mock/).

It owns a sim clock (``/clock``, real-time factor 1, starting at 100 s), a kinematic two-joint
robot (``/joint_states``), a FollowJointTrajectory server at the controller's name that follows
trajectories by linear interpolation (preempts, honours cancel), and the gripper service.
Every trajectory goal received is echoed on ``/fake/received`` so a test can compare it with
what it sent; ``/fake/push`` (Float64, rad) pushes joint ``j1`` to inject a disturbance; after
``/fake/fail_next`` (Bool) the next goal aborts with PATH_TOLERANCE_VIOLATED.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import Any

import numpy as np
import rclpy
from builtin_interfaces.msg import Time
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64
from trajectory_msgs.msg import JointTrajectory

from raapwaste_msgs.action import FollowJointTrajectory
from raapwaste_msgs.msg import GripperCommand, GripperState
from raapwaste_msgs.srv import CommandGripper
from raapwaste_runtime.node_main import run_node

JOINTS = ('j1', 'j2')
COMMAND = [sys.executable, '-m', 'tests.raapwaste_executor.fake_cell']
# The fake cell's joints are no robot's: its plans are not checked against a model's limits.
EXECUTOR_COMMAND = [sys.executable, '-m', 'raapwaste_executor.node', '--ros-args',
                    '--params-file', 'config/executor.yaml', '-p', 'use_sim_time:=true',
                    '-p', "robot:=''"]
START_S = 100.0
LATCHED = QoSProfile(depth=100, reliability=QoSReliabilityPolicy.RELIABLE,
                     durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)


class FakeCell(Node):
    def __init__(self) -> None:
        super().__init__('fake_cell')
        self._lock = threading.Lock()
        self._t0 = time.monotonic()
        self._q = np.zeros(len(JOINTS))
        self._push = np.zeros(len(JOINTS))
        self._held = False
        self._goal_id: Any = None
        group = ReentrantCallbackGroup()
        self._clock_pub = self.create_publisher(Clock, '/clock', 10)
        self._joints = self.create_publisher(JointState, '/joint_states', 10)
        self._received = self.create_publisher(JointTrajectory, '/fake/received', LATCHED)
        self._gripper_state = self.create_publisher(GripperState, '/gripper/state', 10)
        self._fail_next = False
        self.create_subscription(Float64, '/fake/push', self._on_push, 10)
        self._armed = self.create_publisher(Bool, '/fake/fail_armed', LATCHED)
        self.create_subscription(Bool, '/fake/fail_next', self._on_fail_next, 10)
        self.create_service(CommandGripper, '/gripper/command', self._on_gripper,
                            callback_group=group)
        ActionServer(self, FollowJointTrajectory,
                     '/joint_trajectory_controller/follow_joint_trajectory',
                     execute_callback=self._follow, goal_callback=self._on_goal,
                     cancel_callback=lambda _h: CancelResponse.ACCEPT, callback_group=group)
        self.create_timer(0.01, self._publish, callback_group=group)

    def sim_s(self) -> float:
        return START_S + time.monotonic() - self._t0

    def _publish(self) -> None:
        t_s = self.sim_s()
        stamp = Time(sec=int(t_s), nanosec=int((t_s % 1) * 1e9))
        self._clock_pub.publish(Clock(clock=stamp))
        with self._lock:
            msg = JointState(name=list(JOINTS), position=self._q.tolist(),
                             velocity=[0.0] * len(JOINTS))
            held = self._held
        msg.header.stamp = stamp
        self._joints.publish(msg)
        gripper = GripperState(object_held=held)
        gripper.header.stamp = stamp
        self._gripper_state.publish(gripper)

    def _on_fail_next(self, msg: Bool) -> None:
        self._fail_next = msg.data
        self._armed.publish(msg)  # tells the test the failure is armed

    def _on_push(self, msg: Float64) -> None:
        with self._lock:
            self._q[0] += msg.data
            self._push[0] += msg.data

    def _on_gripper(self, request: Any, response: Any) -> Any:
        with self._lock:
            if request.command.action == GripperCommand.ACTION_GRASP:
                self._held = True
            elif request.command.action == GripperCommand.ACTION_RELEASE:
                self._held = False
            response.state.object_held = self._held
        response.success = True
        return response

    def _on_goal(self, goal: Any) -> GoalResponse:
        names = tuple(goal.trajectory.joint_names)
        ok = sorted(names) == sorted(JOINTS) and len(goal.trajectory.points) > 0
        return GoalResponse.ACCEPT if ok else GoalResponse.REJECT

    def _follow(self, handle: Any) -> Any:
        trajectory = handle.request.trajectory
        self._received.publish(trajectory)
        result = FollowJointTrajectory.Result()
        if self._fail_next:
            self._fail_next = False
            result.error_code = FollowJointTrajectory.Result.PATH_TOLERANCE_VIOLATED
            result.error_string = 'injected failure'
            handle.abort()
            return result
        with self._lock:
            self._goal_id = bytes(handle.goal_id.uuid)
            q0 = self._q.copy()
            self._push = np.zeros(len(JOINTS))
        order = [list(trajectory.joint_names).index(n) for n in JOINTS]
        times = np.array([0.0] + [p.time_from_start.sec + p.time_from_start.nanosec * 1e-9
                                  for p in trajectory.points])
        points = np.array([q0] + [np.array(p.positions)[order] for p in trajectory.points])
        start_s = self.sim_s()
        while rclpy.ok(context=self.context):
            with self._lock:
                if self._goal_id != bytes(handle.goal_id.uuid):
                    result.error_code = FollowJointTrajectory.Result.INVALID_GOAL
                    result.error_string = 'preempted'
                    handle.abort()
                    return result
                if handle.is_cancel_requested:
                    handle.canceled()
                    return result
                t_s = self.sim_s() - start_s
                # A push stays: the joint is the commanded position plus the push.
                self._q = np.array([np.interp(t_s, times, points[:, j])
                                    for j in range(len(JOINTS))]) + self._push
                if t_s >= times[-1]:
                    handle.succeed()
                    return result
            time.sleep(0.005)
        handle.abort()
        return result


def main() -> int:
    return run_node(FakeCell, threads=6)


if __name__ == '__main__':
    sys.exit(main())
