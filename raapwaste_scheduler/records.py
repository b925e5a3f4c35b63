"""Plain value records of the scheduler: grasps, plans and failures.

Times named ``t_*_s`` are absolute (the simulation clock, s). Poses are 4x4 transforms in the
conveyor frame. A plan is the one plan record of :mod:`raapwaste_robots.plans`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from enum import Enum, StrEnum

import numpy as np
from numpy.typing import NDArray

from raapwaste_robots.model import GripperKind
from raapwaste_robots.plans import Plan, Segment

FloatArray = NDArray[np.float64]


class Stage(Enum):
    """The pipeline stage a candidate failed at (in evaluation order)."""

    INPUT = 'input'
    """The candidate itself is unusable (NaN pose, unknown bin, too old)."""
    WORKSPACE = 'workspace'
    """(1) Grasp or pre-grasp outside the workspace, no IK within limits, or in collision."""
    TRACKING = 'tracking'
    """(2) Descent and tracking along the belt: IK, limits or collision on its samples."""
    APPROACH = 'approach'
    """(2) Time-optimal joint motion from the start state to the pre-grasp: limits, collision."""
    SYNCHRONISATION = 'synchronisation'
    """(4) The robot cannot reach the pre-grasp before the object is there."""
    RETREAT = 'retreat'
    """(3) The lift from the belt: IK, limits or collision on its samples."""
    PLACE_POSE = 'place_pose'
    """(5) The bin's place pose is unknown, unreachable or in collision."""
    PLACE_APPROACH = 'place_approach'
    """(6) The descent into the bin or the retreat from it."""
    PRE_PLACE = 'pre_place'
    """(7) No collision-free path from the pick retreat to the place approach."""


class SegmentName(StrEnum):
    """The segments of a manipulation plan, in execution order: the values are the names the
    plan's segments carry (``Segment.name``)."""

    APPROACH = 'approach'
    """Time-optimal joint motion from the start state to above the moving grasp."""
    TRACKING = 'tracking'
    """Descent onto the moving object, ending at contact: the grasp command is at its end."""
    RETREAT = 'retreat'
    """Tracking at belt speed while the gripper closes, then the lift from the belt,
    decelerating along it to rest."""
    PRE_PLACE = 'pre_place'
    """Joint motion from the end of the retreat to above the bin."""
    PLACE_APPROACH = 'place_approach'
    """Descent into the bin; the release command is at its end."""
    PLACE_RETREAT = 'place_retreat'
    """Dwell while the gripper opens, then (unless skipped) the lift back out of the bin."""


def top_down_pose(x_m: float, y_m: float, z_m: float, yaw_rad: float) -> FloatArray:
    """``conveyor_T_tcp`` of a tool pointing down (z along -z) at a yaw about the vertical."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    # Rz(yaw) @ Rx(pi): x keeps the yaw direction, y and z flip so the tool looks down.
    return np.array([[c, s, 0.0, x_m], [s, -c, 0.0, y_m], [0.0, 0.0, -1.0, z_m],
                     [0.0, 0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class GraspCandidate:
    """A top-down grasp of a detected object, valid at ``t_detect_s``.

    Attributes:
        object_id: Stable id of the tracked object (an update with the same id replaces it).
        material: Material class name; chooses the bin when ``target_bin`` is empty.
        gripper_kind: The gripper the grasp was generated for.
        x_m, y_m, z_m: TCP position of the grasp in the conveyor frame at ``t_detect_s``.
        yaw_rad: Rotation of the tool about the vertical.
        t_detect_s: The time the pose holds for.
        opening_m: Finger opening before closing (0 for a vacuum cup).
        target_bin: Bin name; empty means "look the material up".
    """

    object_id: int
    material: str
    gripper_kind: GripperKind
    x_m: float
    y_m: float
    z_m: float
    yaw_rad: float
    t_detect_s: float
    opening_m: float = 0.0
    target_bin: str = ''

    def is_finite(self) -> bool:
        """True when every number of the grasp is finite."""
        return all(math.isfinite(v) for v in (self.x_m, self.y_m, self.z_m, self.yaw_rad,
                                              self.t_detect_s, self.opening_m))

    def x_at(self, t_s: float, belt_speed_mps: float) -> float:
        """The grasp's x at ``t_s``: the belt carries it along +x."""
        return self.x_m + belt_speed_mps * (t_s - self.t_detect_s)

    def conveyor_T_grasp(self, t_s: float, belt_speed_mps: float) -> FloatArray:
        """The grasp pose carried by the belt to time ``t_s``."""
        return top_down_pose(self.x_at(t_s, belt_speed_mps), self.y_m, self.z_m, self.yaw_rad)

    def in_station_frame(self, offset_m: float) -> GraspCandidate:
        """The grasp for a robot of a line that stands ``offset_m`` downstream of where its cell
        file puts it (:mod:`raapwaste_robots.line`): its conveyor frame is shifted by that."""
        return dataclasses.replace(self, x_m=self.x_m - offset_m) if offset_m else self


@dataclass(frozen=True, eq=False)
class ProjectedGrasp:
    """One of the k projections of a candidate: the grasp pose at time ``t_s``."""

    candidate: GraspCandidate
    index: int
    t_s: float
    conveyor_T_grasp: FloatArray
    arrival: int = 0
    """Arrival rank of the candidate in the queue (0 = oldest)."""


@dataclass(frozen=True, eq=False, kw_only=True)
class ManipulationPlan(Plan):
    """A complete, time-synchronised pick and place of one object: the plan the executor runs
    (:class:`~raapwaste_robots.plans.Plan`), with what the scheduler knows about it.

    The segments are named by :class:`SegmentName`. Every gripper command falls on a segment
    end: tracking ends at contact, so the grasp command falls where the tool meets the object
    and the motion after contact belongs to the retreat; the release falls at the end of the
    place approach (of the pre-place motion when a robot releases from above the bin without a
    descent). The initial command pre-shapes the fingers to the grasp opening (a cup's is
    NONE).

    Attributes:
        target_bin: The bin the object is placed in.
        t_request_s: The start time the plan was requested for.
        t_pick_s: Absolute time the tool meets the object (gripper closes).
        conveyor_T_pick: The tool pose at ``t_pick_s``.
        duration_s: From ``t_request_s`` to the end of the last segment (the SPT cost).
        rule: Name of the rule that chose it ('' when planned directly).
        projection_index: Which of the k projections it was planned for.
        candidates_evaluated: Projected candidates the rule ran through the pipeline.
        material: The object's material class, as its grasp candidate said.
    """

    target_bin: str
    t_request_s: float
    t_pick_s: float
    conveyor_T_pick: FloatArray
    duration_s: float
    rule: str = ''
    projection_index: int = 0
    candidates_evaluated: int = 0
    material: str = ''

    def segment(self, name: SegmentName) -> Segment | None:
        """The segment called ``name``, or None when the plan has none."""
        return next((s for s in self.segments if s.name == name), None)


@dataclass(frozen=True)
class PlanFailure:
    """Why one candidate (or one projection of it) has no plan: the first stage it failed."""

    stage: Stage
    reason: str
    object_id: int | None = None
    t_s: float = math.nan


class NoPlanKind(Enum):
    """Why a decision has no plan, in the broad."""

    BAD_REQUEST = 'bad_request'
    """The start state or time is unusable (NaN, wrong size, outside the limits)."""
    QUEUE_EMPTY = 'queue_empty'
    """No candidate left to plan for (after pruning and exclusions)."""
    INFEASIBLE = 'infeasible'
    """Every candidate failed a pipeline stage; see ``failures_by_stage``."""


@dataclass(frozen=True)
class NoPlan:
    """The answer of a decision that found no plan."""

    reason: str
    failures_by_stage: dict[Stage, int] = field(default_factory=dict)
    failures: tuple[PlanFailure, ...] = ()
    """A few example failures (the first per object), for diagnostics."""
    kind: NoPlanKind = NoPlanKind.INFEASIBLE

    @property
    def main_stage(self) -> Stage | None:
        """The stage most candidates failed at (None when none was evaluated)."""
        if not self.failures_by_stage:
            return None
        return max(self.failures_by_stage.items(), key=lambda item: item[1])[0]
