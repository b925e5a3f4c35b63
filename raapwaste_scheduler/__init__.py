"""Task scheduling for sorting from a moving conveyor: the queue of grasp candidates, their
projection along the belt, the pick and place pipelines and the scheduling rules.

Pure Python (no rclpy outside ``node.py`` / ``conversions.py``). The usual entry point is
:class:`raapwaste_scheduler.scheduler.Scheduler`.
"""
