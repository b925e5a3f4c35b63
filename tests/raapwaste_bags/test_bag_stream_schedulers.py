"""The same stream, two schedulers, two results: the shipped detections under FIFO and SPT.

The recorded ``/raapwaste/detections`` go, in bag order, through the grasp generator into the
scheduler library with the sorting trial's parameters (vacuum gripper), in the paper-like
set-up (the shared cell, the conservative motion profile): the shipped stream is sparse, and a
robot in its own cell with blended motions has time for every piece whatever the rule. Two
ways of asking:
a robot that is free again at each plan's end asks for the next plan (a closed loop, as the
sorting controller does), and a robot resting at home asks at every detection without taking
the object (one decision on the same queue per rule).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import pytest
from rclpy.serialization import deserialize_message

from raapwaste_bags import BagReader
from raapwaste_bags.stream import DETECTIONS_TOPIC
from raapwaste_launch.cdw_stream import SHIPPED_STREAM

pytestmark = pytest.mark.slow

IDLE_STEP_S = 0.2  # when no plan is possible, ask again this much later
TAIL_S = 8.0  # keep deciding this long after the last detection (objects still reachable)


def recorded_detections() -> list[Any]:
    """The bag's detections as the grasp generator reads them, in bag order."""
    from raapwaste_msgs.msg import DetectedObjectArray
    from raapwaste_perception.conversions import detection_from_msg

    with BagReader(SHIPPED_STREAM) as reader:
        return [detection_from_msg(o) for m in reader.messages([DETECTIONS_TOPIC])
                for o in deserialize_message(m.data, DetectedObjectArray).objects]


@dataclass
class Cell:
    """A grasp generator and a scheduler, configured as in the sorting trial."""

    generator: Any
    scheduler: Any
    robot: Any

    def push(self, detection: Any) -> None:
        from raapwaste_launch.inprocess import scheduler_grasp

        for candidate in self.generator.generate_many([detection])[0]:
            self.scheduler.push(scheduler_grasp(candidate))


def make_cell(robot_name: str, rule: str) -> Cell:
    from raapwaste_launch.headless import node_parameters
    from raapwaste_launch.trial import TrialOptions
    from raapwaste_perception.config import grasp_config
    from raapwaste_perception.grasp import GraspGenerator
    from raapwaste_robots.collision import CollisionWorld
    from raapwaste_robots.loader import load_cell, load_robot
    from raapwaste_scheduler.config import SchedulerConfig
    from raapwaste_scheduler.parameters import parameter_specs
    from raapwaste_scheduler.scheduler import Scheduler

    params = node_parameters(TrialOptions(robot=robot_name, gripper='vacuum', rule=rule,
                                          cell='shared', motion_profile='conservative'))
    names = {spec.name for spec in parameter_specs()}
    library = {k: v for k, v in params['raapwaste_scheduler'].items() if k in names}
    robot = load_robot(robot_name, 'vacuum', motion_profile='conservative')
    scheduler = Scheduler(robot, CollisionWorld(load_cell(), robot),
                          SchedulerConfig.from_parameters(library))
    assert scheduler.rule.name.lower() == rule
    return Cell(GraspGenerator(grasp_config(params['raapwaste_grasp_generator'])), scheduler,
                robot)


def closed_loop_picks(robot_name: str, rule: str) -> list[int]:
    """Object ids in the order a robot under ``rule`` picks them, free at each plan's end."""
    from raapwaste_scheduler.records import ManipulationPlan

    cell = make_cell(robot_name, rule)
    pending = recorded_detections()
    q, t_s = cell.robot.home, pending[0].stamp_s
    end_s = pending[-1].stamp_s + TAIL_S
    chosen: list[int] = []
    while t_s < end_s:
        while pending and pending[0].stamp_s <= t_s:
            cell.push(pending.pop(0))
        plan = cell.scheduler.decide(q, t_s)
        if isinstance(plan, ManipulationPlan):
            chosen.append(plan.object_id)
            q, t_s = plan.end_positions, plan.end_time_s
        else:
            t_s += IDLE_STEP_S
    return chosen


def decisions_at_home(robot_name: str, rule: str) -> list[Any]:
    """At every detection, the plan (or NoPlan) for a robot at home; nothing is taken."""
    cell = make_cell(robot_name, rule)
    out = []
    for detection in recorded_detections():
        cell.push(detection)
        out.append(cell.scheduler.decide(cell.robot.home, detection.stamp_s, claim=False))
    return out


def test_a_delta_under_fifo_and_spt_sorts_the_shipped_stream_differently() -> None:
    fifo, spt = closed_loop_picks('delta', 'fifo'), closed_loop_picks('delta', 'spt')
    detected = [d.object_id for d in recorded_detections()]
    assert len(fifo) >= 3 and len(spt) >= 3, (fifo, spt)
    for picked in (fifo, spt):
        assert set(picked) <= set(detected) and len(set(picked)) == len(picked)  # each once
    assert fifo != spt, f'fifo {fifo} and spt {spt} picked alike'


def test_on_the_same_queue_fifo_takes_the_oldest_and_spt_the_quickest() -> None:
    from raapwaste_scheduler.records import ManipulationPlan

    arrival = {d.object_id: i for i, d in enumerate(recorded_detections())}
    fifo, spt = decisions_at_home('ur5e', 'fifo'), decisions_at_home('ur5e', 'spt')
    differ = [(f, s) for f, s in zip(fifo, spt, strict=True)
              if isinstance(f, ManipulationPlan) and isinstance(s, ManipulationPlan)
              and f.object_id != s.object_id]
    assert differ, 'fifo and spt chose the same object at every detection'
    for f, s in differ:
        assert arrival[f.object_id] < arrival[s.object_id]  # FIFO: the older object
        assert s.duration_s <= f.duration_s  # SPT: the shorter pick and place
