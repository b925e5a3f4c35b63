"""A plan from its stage motions: the segments, their gripper commands, and the independent
check of a finished plan.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from raapwaste_robots.collision import GRASP_CONTACT
from raapwaste_robots.model import GripperKind, RobotModel
from raapwaste_scheduler import trajectory as tj
from raapwaste_scheduler.config import SchedulerConfig
from raapwaste_scheduler.motions import CollisionChecker, PlaceMotion, StartState
from raapwaste_scheduler.records import (
    GripperAction,
    GripperCommand,
    ManipulationPlan,
    ProjectedGrasp,
    Segment,
    SegmentName,
)
from raapwaste_scheduler.trajectory import JointSamples


def assemble_plan(robot: RobotModel, config: SchedulerConfig, bin_name: str,
                  pg: ProjectedGrasp, start: StartState, delay_s: float, rule: str,
                  motions: tuple[JointSamples, JointSamples, JointSamples, JointSamples],
                  place: PlaceMotion) -> ManipulationPlan:
    """Cut the stage motions into the plan's segments so that every gripper command falls
    on a segment end: tracking ends at contact (the hold after it opens the retreat), the
    place approach ends at the release (the dwell after it opens the place retreat)."""
    cand = pg.candidate
    opening = cand.opening_m if cand.opening_m > 0.0 else robot.gripper.opening_max_m
    approach, track, lift, pre = motions
    place_up = place.retreat
    contact = _split(track, config.descent_duration_s)
    release = _split(place.approach, place.release_t_s)
    pieces: list[tuple[SegmentName, tuple[JointSamples, ...], GripperAction]] = [
        (SegmentName.APPROACH, (approach,), GripperAction.NONE),
        (SegmentName.TRACKING, (contact[0],), GripperAction.CLOSE),
        (SegmentName.RETREAT, (contact[1], lift), GripperAction.NONE)]
    dwell_and_up = (release[1],) if place_up is None else (release[1], place_up)
    if release[0].duration_s > 0.0:
        pieces += [(SegmentName.PRE_PLACE, (pre,), GripperAction.NONE),
                   (SegmentName.PLACE_APPROACH, (release[0],), GripperAction.OPEN)]
    else:  # released from above the bin: no descent, the release ends the pre-place
        pieces.append((SegmentName.PRE_PLACE, (pre,), GripperAction.OPEN))
    pieces.append((SegmentName.PLACE_RETREAT, dwell_and_up, GripperAction.NONE))
    segments: list[Segment] = []
    t0 = 0.0
    for name, chain, action in pieces:
        part = tj.concatenate(chain)
        if part.duration_s <= 0.0:
            continue
        t_end = t0 + part.duration_s
        grip = None
        if action is GripperAction.CLOSE:
            grip = GripperCommand(action, t_end)
        elif action is GripperAction.OPEN:
            grip = GripperCommand(action, t_end, opening)
        segments.append(Segment(name, part.t_s + t0, part.q, part.qd, part.qdd, grip))
        t0 = t_end
    t_start = start.t_s + delay_s
    # the fingers pre-shape during the approach; a cup has nothing to pre-shape
    initial = GripperCommand(GripperAction.OPEN, 0.0, opening) \
        if robot.gripper.kind is GripperKind.FINGER else None
    return ManipulationPlan(
        object_id=cand.object_id, target_bin=bin_name, t_request_s=start.t_s,
        t_start_s=t_start, segments=tuple(segments), t_pick_s=pg.t_s,
        conveyor_T_pick=pg.conveyor_T_grasp, duration_s=t_start + t0 - start.t_s,
        rule=rule, projection_index=pg.index, initial_gripper=initial)


def _split(samples: JointSamples, t_s: float) -> tuple[JointSamples, JointSamples]:
    """The samples up to and from ``t_s`` (a sample time; both parts keep that sample)."""
    i = int(np.searchsorted(samples.t_s, t_s - 1e-9))
    i = min(i, len(samples.t_s) - 1)
    t_i = samples.t_s[i]
    return (JointSamples(samples.t_s[:i + 1], samples.q[:i + 1], samples.qd[:i + 1],
                         samples.qdd[:i + 1]),
            JointSamples(samples.t_s[i:] - t_i, samples.q[i:], samples.qd[i:], samples.qdd[i:]))


def plan_violation(plan: ManipulationPlan, robot: RobotModel, collision: CollisionChecker,
                   collision_dt_s: float) -> str | None:
    """Independent check of a finished plan: limits, continuity, collisions on samples."""
    prev: Segment | None = None
    for seg in plan.segments:
        samples = JointSamples(seg.t_s, seg.q, seg.qd, seg.qdd)
        why = tj.limit_violation(samples, robot.limits)
        if why is not None:
            return f'{seg.name.value}: {why}'
        if prev is not None and (not math.isclose(prev.t_s[-1], seg.t_s[0], abs_tol=1e-9) or
                                 float(np.max(np.abs(prev.q[-1] - seg.q[0]))) > 1e-6):
            return f'{seg.name.value}: does not continue {prev.name.value}'
        # the retreat opens with the hold at grasp height, which the tracking stage checked
        allowed = GRASP_CONTACT if seg.name in (SegmentName.TRACKING, SegmentName.RETREAT) \
            else ()
        hit = tj.first_collision(functools.partial(collision.is_free, allowed=allowed),
                                 seg.t_s, seg.q, collision_dt_s)
        if hit is not None:
            return f'{seg.name.value}: collision at {hit:.3f} s'
        prev = seg
    return None
