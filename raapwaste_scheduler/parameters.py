"""The scheduler node's parameter declarations: :class:`SchedulerConfig`'s fields as
``ParamSpec`` s, with the registered rules as the choices of ``rule``.

Apart from ``config`` so that the config, which the pipeline reads, does not import the rules,
which use the pipeline.
"""

from __future__ import annotations

import dataclasses

from raapwaste_runtime.parameters import ParamSpec
from raapwaste_scheduler.config import PARALLEL_MODES, PLANNERS, RANGES, SchedulerConfig
from raapwaste_scheduler.rules import RULES

_DESCRIPTIONS: dict[str, str] = {
    'rule': 'Scheduling rule; changeable at run time.',
    'belt_speed_mps': 'Conveyor speed along +x of the conveyor frame, m/s.',
    'projection_count': 'k: projections of each grasp into the future.',
    'projection_step_s': 'Time between two projections (a global grid of this step), s.',
    'min_lead_s': 'The first projection is at least this long after the start time, s.',
    'max_age_s': 'Candidates detected longer ago are pruned, s.',
    'approach_height_m': 'Height above the grasp the descent starts from, m.',
    'descent_duration_s': 'Descent from approach_height_m onto the moving object, s.',
    'descent_blend_fraction': 'Share of the descent the approach takes over, ending in the '
                              'moving descent (0: the descent starts at rest above the object).',
    'tracking_duration_s': 'Tracking at grasp height while the gripper closes (at least the '
                           "gripper's close time), s.",
    'retreat_height_m': 'Lift from the belt after the grasp, m.',
    'retreat_duration_s': 'Duration of that lift, s.',
    'retreat_blend_fraction': 'Share of the lift the transfer to the bin takes over from the '
                              'moving lift (0: lift and transfer meet at rest).',
    'place_drop_height_m': "Release this far below the bin's place configuration, m.",
    'place_descent_duration_s': 'Descent into the bin (slowed down when the limits need), s.',
    'release_duration_s': "Dwell while the gripper opens (at least its open time), s.",
    'place_retreat': 'Lift back out of the bin after the release.',
    'release_in_passing': 'Release while the transfer still decelerates, as early as the '
                          "piece's fall still lands in the bin (from above the bin only).",
    'release_timing_tolerance_s': 'The piece lands in the bin if it leaves the gripper up to '
                                  'this much earlier or later than planned, s.',
    'cartesian_dt_s': 'Sampling step of every trajectory, s.',
    'collision_dt_s': 'Collision checks at most this far apart along a motion, s.',
    'planner': 'OMPL planner of the pre-place fallback path.',
    'planner_time_limit_s': 'Time limit of one OMPL query, s.',
    'parallel': 'Evaluation of candidates: serial or threads.',
    'workers': 'Worker threads when parallel is threads.',
    'downstream_margin_m': "Prune candidates past the workspace's downstream end + this, m.",
    'lookahead_horizon': 'H: picks the lookahead rule plans ahead (1: as SPT).',
    'lookahead_beam': 'Sequences the lookahead rule keeps at each step, and its first picks '
                      'by duration.',
    'handover_margin_s': "Pause between two plans the slack and lookahead rules assume (the "
                         "sorting controller's, from config/common.yaml), s.",
}


def parameter_specs() -> tuple[ParamSpec, ...]:
    """Every scheduler parameter as a ``ParamSpec`` (defaults of :class:`SchedulerConfig`,
    ranges of ``RANGES``); only ``rule`` may change at run time."""
    defaults = SchedulerConfig()
    specs = []
    for f in dataclasses.fields(SchedulerConfig):
        if f.name == 'material_bins':
            continue
        value = getattr(defaults, f.name)
        low, high = RANGES.get(f.name, (None, None))
        choices = {'rule': tuple(sorted(RULES)), 'planner': PLANNERS,
                   'parallel': PARALLEL_MODES}.get(f.name, ())
        specs.append(ParamSpec(f.name, float(value) if isinstance(value, float) else value,
                               _DESCRIPTIONS[f.name], low, high, choices,
                               read_only=f.name != 'rule'))
    specs += [
        ParamSpec('materials', list(defaults.material_bins), 'Material names, each placed in '
                  'the bin of the same index in bins.', read_only=True),
        ParamSpec('bins', list(defaults.material_bins.values()), 'Bin of each material.',
                  read_only=True),
    ]
    return tuple(specs)
