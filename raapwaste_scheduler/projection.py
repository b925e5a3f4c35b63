"""Projection of grasps into the future along the belt.

The belt carries an object along +x, so its grasp pose at time t is the detected pose
translated by v·(t − t_detect). Each candidate gets k projections, ``step`` apart, each bound to
its time. The times lie on a global grid (multiples of the step): two decisions made a few
milliseconds apart then produce the same projected poses, so their IK can be cached.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from raapwaste_scheduler.records import GraspCandidate, ProjectedGrasp


def projection_times(t_earliest_s: float, count: int, step_s: float) -> list[float]:
    """``count`` grid times ``step_s`` apart, the first the smallest grid time >= t_earliest_s."""
    first = math.ceil(t_earliest_s / step_s - 1e-9)
    return [(first + j) * step_s for j in range(count)]


def project(candidate: GraspCandidate, times_s: Sequence[float], belt_speed_mps: float,
            arrival: int = 0) -> list[ProjectedGrasp]:
    """The candidate's grasp pose at each of ``times_s``."""
    if len(times_s) == 0:
        return []
    # Only x changes along the belt: one pose built, then copied with its x moved (the same
    # values as building each; every decision projects all n x k of them).
    first = candidate.conveyor_T_grasp(times_s[0], belt_speed_mps)
    out = []
    for j, t in enumerate(times_s):
        pose = first.copy()
        pose[0, 3] = candidate.x_at(t, belt_speed_mps)
        out.append(ProjectedGrasp(candidate, j, t, pose, arrival))
    return out
