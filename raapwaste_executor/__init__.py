"""Executes manipulation plans on the robot controller and gripper, monitoring tracking.

Pure core (no rclpy): it runs the one plan record, ``raapwaste_robots.plans.Plan`` (the
scheduler's ``ManipulationPlan`` is one); ``records`` (Outcome, GripperReply), ``validation``
(check_plan: INVALID_PLAN / LATE / START_STATE_MISMATCH), ``tracking`` (tracking error against
the desired trajectory), ``machine`` (PlanExecution, the event-driven state machine), ``stop``
(ProtectiveStopLatch), ``gripper`` (the common GripperInterface), ``config`` (ExecutorConfig
and its parameter specs). ROS adapter: ``conversions``, ``node`` (``raapwaste-executor``).
The protective stop is a software latch: real safety belongs to the certified robot
controller.
"""
