"""A plan from its stage motions: the segments, their gripper commands, and the independent
check of a finished plan.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from raapwaste_robots.collision import GRASP_CONTACT
from raapwaste_robots.limits import plan_limit_violation
from raapwaste_robots.model import GripperKind, RobotModel
from raapwaste_robots.plans import (
    GripperAction,
    GripperCommand,
    Segment,
    Trajectory,
    TrajectoryPoint,
)
from raapwaste_scheduler import trajectory as tj
from raapwaste_scheduler.motions import CollisionChecker, DescentEntry, PlaceMotion, StartState
from raapwaste_scheduler.records import ManipulationPlan, ProjectedGrasp, SegmentName
from raapwaste_scheduler.trajectory import JointSamples


def assemble_plan(robot: RobotModel, entry: DescentEntry, bin_name: str,
                  pg: ProjectedGrasp, start: StartState, delay_s: float, rule: str,
                  motions: tuple[JointSamples, JointSamples, JointSamples, JointSamples],
                  place: PlaceMotion, release_in_transfer_s: float | None = None
                  ) -> ManipulationPlan:
    """Cut the stage motions into the plan's segments so that every gripper command falls
    on a segment end: tracking ends at contact (the hold after it opens the retreat), the
    place approach ends at the release (the dwell after it opens the place retreat). A
    release in passing (at ``release_in_transfer_s`` into the transfer, a sample time) ends
    the pre-place there: the rest of the transfer opens the place retreat.

    The gripper commands are the robot's gripper's: the finger closes on the object and opens
    to the grasp opening, the cup grips at the gripper's pressure and vents. ``entry`` is
    the pre-grasp on the descent: the tracking motion starts there, ``entry.lead_s`` before
    contact."""
    cand = pg.candidate
    opening = cand.opening_m if cand.opening_m > 0.0 else robot.gripper.opening_max_m
    finger = robot.gripper.kind is GripperKind.FINGER
    commands = {
        GripperAction.NONE: GripperCommand(),
        GripperAction.GRASP: GripperCommand(
            GripperAction.GRASP, pressure_pa=0.0 if finger else robot.gripper.grip_pressure_pa),
        GripperAction.RELEASE: GripperCommand(GripperAction.RELEASE,
                                              opening_m=opening if finger else 0.0)}
    approach, track, lift, pre = motions
    place_up = place.retreat
    contact = _split(track, entry.lead_s)
    release = _split(place.approach, place.release_t_s)
    pieces: list[tuple[SegmentName, tuple[JointSamples, ...], GripperAction]] = [
        (SegmentName.APPROACH, (approach,), GripperAction.NONE),
        (SegmentName.TRACKING, (contact[0],), GripperAction.GRASP),
        (SegmentName.RETREAT, (contact[1], lift), GripperAction.NONE)]
    dwell_and_up: tuple[JointSamples, ...] = (release[1],) if place_up is None else \
        (release[1], place_up)
    if release[0].duration_s > 0.0:
        pieces += [(SegmentName.PRE_PLACE, (pre,), GripperAction.NONE),
                   (SegmentName.PLACE_APPROACH, (release[0],), GripperAction.RELEASE)]
    else:  # released from above the bin: no descent, the release ends the pre-place
        if release_in_transfer_s is not None:
            pre, rest = _split(pre, release_in_transfer_s)
            dwell_and_up = (rest, *dwell_and_up)
        pieces.append((SegmentName.PRE_PLACE, (pre,), GripperAction.RELEASE))
    pieces.append((SegmentName.PLACE_RETREAT, dwell_and_up, GripperAction.NONE))
    t_start = start.t_s + delay_s
    joint_names = tuple(robot.joint_names)
    segments: list[Segment] = []
    t0 = 0.0
    for name, chain, action in pieces:
        part = tj.concatenate(chain)
        if part.duration_s <= 0.0:
            continue
        segments.append(_segment(name, part, t0, t_start, joint_names, commands[action]))
        t0 = t0 + part.duration_s
    # the fingers pre-shape during the approach; a cup has nothing to pre-shape
    initial = GripperCommand(GripperAction.PREPARE, opening_m=opening) if finger \
        else GripperCommand()
    return ManipulationPlan(
        cand.object_id, t_start, tuple(segments), initial, target_bin=bin_name,
        t_request_s=start.t_s, t_pick_s=pg.t_s, conveyor_T_pick=pg.conveyor_T_grasp,
        duration_s=t_start + t0 - start.t_s, rule=rule, projection_index=pg.index,
        material=cand.material)


def _segment(name: SegmentName, part: JointSamples, t0_s: float, plan_start_s: float,
             joint_names: tuple[str, ...], command: GripperCommand) -> Segment:
    """The samples ``part`` as the plan's segment from ``t0_s`` after the plan's start: its
    points timed from its own start, stamped with its absolute start time (so a controller
    that starts a trajectory at its stamp keeps the segments on the plan's timeline)."""
    t_s = part.t_s + t0_s
    t_first = float(t_s[0])
    points = tuple(TrajectoryPoint(t - t_first, tuple(q), tuple(qd), tuple(qdd))
                   for t, q, qd, qdd in zip(t_s.tolist(), part.q.tolist(), part.qd.tolist(),
                                            part.qdd.tolist()))
    return Segment(name.value, t_first, Trajectory(joint_names, points, plan_start_s + t_first),
                   command)


def _split(samples: JointSamples, t_s: float) -> tuple[JointSamples, JointSamples]:
    """The samples up to and from ``t_s`` (a sample time; both parts keep that sample)."""
    i = int(np.searchsorted(samples.t_s, t_s - 1e-9))
    i = min(i, len(samples.t_s) - 1)
    t_i = samples.t_s[i]
    return (JointSamples(samples.t_s[:i + 1], samples.q[:i + 1], samples.qd[:i + 1],
                         samples.qdd[:i + 1]),
            JointSamples(samples.t_s[i:] - t_i, samples.q[i:], samples.qd[i:], samples.qdd[i:]))


def segment_samples(segment: Segment) -> JointSamples:
    """A segment's points as samples, times from the plan's start."""
    points = segment.trajectory.points
    return JointSamples(np.array([segment.t_offset_s + p.time_from_start_s for p in points]),
                        np.array([p.positions for p in points]),
                        np.array([p.velocities for p in points]),
                        np.array([p.accelerations for p in points]))


def plan_violation(plan: ManipulationPlan, robot: RobotModel, collision: CollisionChecker,
                   collision_dt_s: float) -> str | None:
    """Independent check of a finished plan: the executor's limit check
    (:func:`raapwaste_robots.limits.plan_limit_violation`), continuity, collisions on samples."""
    why = plan_limit_violation(plan, robot.joint_names, robot.limits)
    if why is not None:
        return why
    prev: JointSamples | None = None
    prev_name = ''
    for seg in plan.segments:
        samples = segment_samples(seg)
        if prev is not None and (
                not math.isclose(prev.t_s[-1], samples.t_s[0], abs_tol=1e-9) or
                float(np.max(np.abs(prev.q[-1] - samples.q[0]))) > 1e-6):
            return f'{seg.name}: does not continue {prev_name}'
        # the retreat opens with the hold at grasp height, which the tracking stage checked
        allowed = GRASP_CONTACT if seg.name in (SegmentName.TRACKING, SegmentName.RETREAT) \
            else ()
        hit = tj.first_collision(functools.partial(collision.is_free, allowed=allowed),
                                 samples.t_s, samples.q, collision_dt_s)
        if hit is not None:
            return f'{seg.name}: collision at {hit:.3f} s'
        prev, prev_name = samples, seg.name
    return None
