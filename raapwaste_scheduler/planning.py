"""Joint-space path planning with OMPL, for pre-place motions the direct motion cannot make.

The validity checker is injected (the collision world's ``is_free``); the path is simplified,
then timed rest-to-rest per edge with phase-synchronised Ruckig motions, which keeps each edge
the straight joint-space line OMPL validated. Imported lazily: only the fallback needs OMPL.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from raapwaste_robots.model import JointLimits
from raapwaste_scheduler import trajectory as tj
from raapwaste_scheduler.records import FloatArray
from raapwaste_scheduler.trajectory import JointSamples

ou.setLogLevel(ou.LOG_WARN)  # OMPL informs on every query otherwise

_PLANNERS: dict[str, Callable[[ob.SpaceInformation], ob.Planner]] = {
    'rrtconnect': og.RRTConnect,
    'rrtstar': og.RRTstar,
    'bitstar': og.BITstar,
    'prm': og.PRM,
}

VALIDITY_STEP_RAD = 0.01
"""Largest joint-space step between two validity checks along an edge."""


def plan_joint_path(limits: JointLimits, is_free: Callable[[FloatArray], bool],
                    q_from: FloatArray, q_to: FloatArray, planner: str, time_limit_s: float,
                    simplify_time_s: float = 0.02) -> list[FloatArray] | str:
    """A collision-free joint-space path (waypoints, ends included), or a reason."""
    dof = len(q_from)
    space = ob.RealVectorStateSpace(dof)
    bounds = ob.RealVectorBounds(dof)
    for j in range(dof):
        bounds.setLow(j, float(limits.lower[j]))
        bounds.setHigh(j, float(limits.upper[j]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(
        lambda state: bool(is_free(np.array([state[j] for j in range(dof)]))))
    info = setup.getSpaceInformation()
    info.setStateValidityCheckingResolution(
        min(0.5, VALIDITY_STEP_RAD / max(space.getMaximumExtent(), 1e-9)))
    start, goal = space.allocState(), space.allocState()
    for j in range(dof):
        start[j] = float(q_from[j])
        goal[j] = float(q_to[j])
    setup.setStartAndGoalStates(start, goal)
    setup.setPlanner(_PLANNERS[planner](info))
    setup.solve(time_limit_s)
    if not setup.haveExactSolutionPath():
        return f'{planner} found no path in {time_limit_s} s'
    setup.simplifySolution(simplify_time_s)
    path = setup.getSolutionPath()
    return [np.array([path.getState(i)[j] for j in range(dof)])
            for i in range(path.getStateCount())]


def time_path(waypoints: list[FloatArray], limits: JointLimits,
              dt_s: float) -> JointSamples | str:
    """Rest-to-rest time-optimal straight motions through the waypoints, concatenated."""
    parts: list[JointSamples] = []
    for q0, q1 in zip(waypoints, waypoints[1:]):
        motion = tj.ruckig_motion(q0, q1, limits, dt_s, straight=True)
        if isinstance(motion, str):
            return motion
        parts.append(motion)
    if not parts:
        return 'empty path'
    return tj.concatenate(parts)
