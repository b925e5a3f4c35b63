"""Executes manipulation plans on the robot controller and gripper, monitoring tracking.

Pure core (no rclpy): ``records`` (Plan, Segment, Trajectory, JointStateSample, GripperCommand,
Outcome), ``validation`` (check_plan: INVALID_PLAN / LATE / START_STATE_MISMATCH), ``tracking``
(tracking error against the desired trajectory), ``machine`` (PlanExecution, the event-driven
state machine), ``stop`` (ProtectiveStopLatch), ``gripper`` (the common GripperInterface),
``config`` (ExecutorConfig and its parameter specs). ROS adapter: ``conversions``, ``node``
(``raapwaste-executor``). The protective stop is a software latch: real safety belongs to the
certified robot controller.
"""
