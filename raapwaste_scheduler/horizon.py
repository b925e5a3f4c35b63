"""What the rules that look past the next pick work with: the decision seen from the end of a
plan, each object's deadline in the decision's horizon, and its earliest pick from a start by
the pipeline's cheap tests and bounds (no motion sampled).

The hypothetical starts are the robot at rest at a plan's end state, ``handover_margin_s`` after
its end (the tree's pause between pipelined plans); their projections lie on the same global
grid as the decision's, so the pipeline's per-projection cache (stage 1, the bounds) serves
them all, and the decision's workspace windows bound where to look.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from raapwaste_scheduler.evaluation import Evaluator, ObjectCandidates
from raapwaste_scheduler.motions import StartState
from raapwaste_scheduler.pipeline import PickPlacePipeline
from raapwaste_scheduler.projection import project, projection_times
from raapwaste_scheduler.records import FloatArray, ManipulationPlan, PlanFailure
from raapwaste_scheduler.screens import stacked_grasps


def place_end_q(pipeline: PickPlacePipeline, bin_name: str) -> FloatArray | None:
    """Where a plan to ``bin_name`` leaves the robot at rest: the end of the bin's place
    motions (None when the pipeline cannot place there)."""
    place = pipeline.place(bin_name)
    if isinstance(place, PlanFailure):
        return None
    last = place.retreat if place.retreat is not None else place.approach
    return np.asarray(last.q[-1], dtype=float)


@dataclass(frozen=True)
class Window:
    """The projection times of the decision at which an object's grasp is in the workspace:
    from ``open_s`` to ``close_s`` (+inf: on past the horizon; -inf: never)."""

    open_s: float
    close_s: float


def windows(ev: Evaluator) -> dict[int, Window]:
    """Each object's :class:`Window` (the vectorised workspace screen for all projections at
    once, the scalar test where it is unsure)."""
    pgs = [pg for o in ev.objects for pg in o.projections]
    screen = ev.bounds.workspace_screen(pgs, stacked_grasps(pgs)) if pgs else None
    out: dict[int, Window] = {}
    i = 0
    for o in ev.objects:
        first, last = math.inf, -math.inf
        for j, pg in enumerate(o.projections):
            mark = None if screen is None else int(screen[i + j])
            if mark == 1 or (mark != -1 and ev.pipeline.workspace_failure(pg) is None):
                first = min(first, pg.t_s)
                last = math.inf if j == len(o.projections) - 1 else pg.t_s
        i += len(o.projections)
        out[o.candidate.object_id] = Window(first, last)
    return out


def start_after(ev: Evaluator, plan: ManipulationPlan) -> StartState:
    """The robot at rest at ``plan``'s end state, ``handover_margin_s`` after its end."""
    return StartState(np.asarray(plan.end_positions, dtype=float),
                      plan.end_time_s + ev.pipeline.config.handover_margin_s)


def earliest_end_s(ev: Evaluator, start: StartState, obj: ObjectCandidates,
                   window: Window) -> float | None:
    """The refined lower bound of the plan's end (absolute time) at the object's first
    projection from ``start`` (on the global grid, within the window and the k projections a
    decision from there holds) that passes the pipeline's cheap tests (stage 1, the approach's
    bound against the arrival); None when none does. One projection at a time: most pass at
    the first."""
    c = ev.pipeline.config
    t_first = max(start.t_s + c.min_lead_s, window.open_s)
    if not math.isfinite(t_first):
        return None
    t_last = min(window.close_s, start.t_s + c.min_lead_s + c.projection_count *
                 c.projection_step_s)
    for t in projection_times(t_first, c.projection_count, c.projection_step_s):
        if t > t_last + 1e-9:
            break
        pg = project(obj.candidate, [t], c.belt_speed_mps, obj.arrival)[0]
        # ranking starts needs no Ruckig: the lift's take-over at any velocity
        bound = ev.bounds.refined_bound_s(pg, start, poses=1)
        ev.bounds_evaluated += 1
        if not isinstance(bound, PlanFailure):
            return start.t_s + bound
    return None
