"""Which cell and which motion profile a trial runs with: one parameter each, declared alike by
every node that loads the robot or the cell (sim, scheduler, executor, tree, metrics) so that
they all plan, check and simulate the same layout and the same limits.

The launch description sets both for the whole graph (``config/launch/sorting_trial.yaml``:
``cell: ${robot}``, the robot's own cell, by default); ``--cell shared --motion-profile
conservative`` is the layout and limits of the figures before the per-robot cells.
"""

from __future__ import annotations

from dataclasses import replace

from raapwaste_robots.loader import (
    DEFAULT_MOTION_PROFILE,
    SHARED_CELL,
    available_cells,
    available_robots,
    motion_profiles,
)
from raapwaste_runtime.parameters import ParamSpec

CELLS = available_cells()
"""The cells of config/cells/ (the shipped layouts)."""
MOTION_PROFILES = tuple(sorted({profile for robot in available_robots()
                                 for profile in motion_profiles(robot)}))
"""Every motion profile a shipped robot has (each robot has ``default`` and ``conservative``)."""

CELL_PARAM = ParamSpec(
    'cell', SHARED_CELL, 'Cell layout (config/cells/<cell>.yaml): the bins and the robot\'s '
    "place configurations; the trial's default is the robot's own cell.", choices=CELLS,
    read_only=True)
MOTION_PROFILE_PARAM = ParamSpec(
    'motion_profile', DEFAULT_MOTION_PROFILE, "The robot's joint rate limits: 'default' (its "
    "limits) or one of its motion_profiles (config/robots/<robot>.yaml).",
    choices=MOTION_PROFILES, read_only=True)
SELECTION_PARAMS = (CELL_PARAM, MOTION_PROFILE_PARAM)
LINE_SELECTION_PARAMS = tuple(replace(spec, joined=True) for spec in SELECTION_PARAMS)
"""The same for the nodes that serve a whole line (the sim, the metrics): one value for every
robot, or one each joined by commas (``cell: delta,ur5e``)."""
