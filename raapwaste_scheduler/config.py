"""The scheduler's parameters as one frozen, validated record.

The same names are the ROS parameters of the ``raapwaste_scheduler`` node
(``config/scheduler.yaml``). Validation raises :class:`SchedulerConfigError` (a ValueError)
naming the parameter and its allowed range.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from raapwaste_scheduler.errors import SchedulerConfigError

PARALLEL_MODES = ('serial', 'threads')
PLANNERS = ('rrtconnect', 'rrtstar', 'bitstar', 'prm')

# name -> (low, high) of the numeric parameters; inclusive.
RANGES: dict[str, tuple[float, float]] = {
    'belt_speed_mps': (0.0, 2.0),
    'projection_count': (1, 200),
    'projection_step_s': (0.005, 5.0),
    'min_lead_s': (0.0, 10.0),
    'max_age_s': (0.1, 600.0),
    'approach_height_m': (0.0, 0.5),
    'descent_duration_s': (0.05, 5.0),
    'descent_blend_fraction': (0.0, 0.9),
    'tracking_duration_s': (0.0, 5.0),
    'retreat_height_m': (0.0, 0.5),
    'retreat_duration_s': (0.05, 5.0),
    'retreat_blend_fraction': (0.0, 0.9),
    'place_drop_height_m': (0.0, 0.5),
    'place_descent_duration_s': (0.05, 5.0),
    'release_duration_s': (0.0, 5.0),
    'release_timing_tolerance_s': (0.0, 0.5),
    'cartesian_dt_s': (0.001, 0.2),
    'collision_dt_s': (0.001, 0.5),
    'planner_time_limit_s': (0.001, 10.0),
    'workers': (1, 64),
    'downstream_margin_m': (-1.0, 1.0),
    'lookahead_horizon': (1, 10),
    'lookahead_beam': (1, 10),
    'handover_margin_s': (0.0, 10.0),
}


@dataclass(frozen=True)
class SchedulerConfig:
    """Every tunable of the scheduler (SI units, said in the names).

    Attributes:
        rule: Scheduling rule name (see ``raapwaste_scheduler.rules.RULES``).
        belt_speed_mps: Conveyor speed along +x.
        projection_count: k, the number of projections per grasp.
        projection_step_s: Time between two projections; they sit on a global grid of this
            step so the IK of a projected pose can be reused across decisions.
        min_lead_s: The first projection's contact time is at least this long after the start
            (at least the descent: an earlier contact is never feasible).

        The default horizon, contact 0.6 to 5.2 s ahead (k = 24 x 0.2 s), covers an object
        from the camera of ``config/cells/shared.yaml`` (x = -1.2 m, its view from about -1.6 m) to
        the robots' upstream reach (x = -0.5 to -0.8 m) at 0.35 m/s, 1.2 to 3.2 s, and a long
        approach from a bin (up to 1.5 s on the UR5e) after it: with 1 s (k = 10 x 0.1 s) the
        UR5e found no plan for an object just detected.
        max_age_s: Candidates detected longer ago than this are pruned.
        approach_height_m: Height above the grasp where the descent starts (the pre-grasp's,
            without blending).
        descent_duration_s: Time of the descent from ``approach_height_m`` above the object
            onto it, while tracking.
        descent_blend_fraction: The share of the descent's time the approach takes over: it
            ends at the descent's moving state there (the pre-grasp), not at rest above the
            object (0: the approach ends at the descent's top, at rest but for the belt's
            speed).
        tracking_duration_s: Time tracking at grasp height while the gripper closes (at least
            the gripper's close time is used).
        retreat_height_m: Lift from the belt after the grasp.
        retreat_duration_s: Time of that lift (the tool decelerates along the belt meanwhile).
        retreat_blend_fraction: The share of the lift's time the transfer to the bin takes
            over, from the lift's moving state (0: the lift ends at rest and the transfer
            starts from rest).
        place_drop_height_m: How far below the bin's place configuration the object is released.
        place_descent_duration_s: Time of the descent into the bin (and of its retreat).
        release_duration_s: Dwell at the drop pose while the gripper opens (at least the
            gripper's open time is used).
        place_retreat: Whether to lift back out of the bin after the release.
        release_in_passing: Release while the transfer still moves, as early as the piece's
            free fall still lands in the bin (:mod:`raapwaste_scheduler.release`), instead of
            at rest above it; only where the release is from above the bin (no descent).
        release_timing_tolerance_s: How much earlier or later than planned the piece may
            leave the gripper and still land in the bin, s.
        cartesian_dt_s: Sampling step of Cartesian segments and of trajectories.
        collision_dt_s: Collision checks are made on samples at most this far apart.
        planner: OMPL planner used when the direct pre-place motion collides.
        planner_time_limit_s: Time limit of one OMPL query.
        parallel: 'serial' or 'threads' evaluation of candidates.
        workers: Worker count for the parallel modes.
        downstream_margin_m: Candidates whose x passed the workspace's downstream end by more
            than this are pruned.
        lookahead_horizon: H, the picks the lookahead rule plans ahead (1: SPT's).
        lookahead_beam: Sequences the lookahead rule keeps at each step, and its first picks
            by duration.
        handover_margin_s: The pause between two plans the slack and lookahead rules assume:
            the sorting controller's, which shares the parameter (config/common.yaml).
        material_bins: Material name -> bin name.
    """

    rule: str = 'spt'
    belt_speed_mps: float = 0.35
    projection_count: int = 24
    projection_step_s: float = 0.2
    min_lead_s: float = 0.6
    max_age_s: float = 20.0
    approach_height_m: float = 0.05
    descent_duration_s: float = 0.45
    descent_blend_fraction: float = 0.0
    tracking_duration_s: float = 0.15
    retreat_height_m: float = 0.08
    retreat_duration_s: float = 0.5
    retreat_blend_fraction: float = 0.0
    place_drop_height_m: float = 0.05
    place_descent_duration_s: float = 0.25
    release_duration_s: float = 0.1
    place_retreat: bool = True
    release_in_passing: bool = False
    release_timing_tolerance_s: float = 0.01
    cartesian_dt_s: float = 0.02
    collision_dt_s: float = 0.05
    planner: str = 'rrtconnect'
    planner_time_limit_s: float = 0.2
    parallel: str = 'serial'
    workers: int = 2
    downstream_margin_m: float = 0.0
    lookahead_horizon: int = 3
    lookahead_beam: int = 2
    handover_margin_s: float = 0.1
    material_bins: Mapping[str, str] = field(default_factory=lambda: {
        'stone': 'bin_stone', 'wood': 'bin_wood', 'plastic': 'bin_plastic'})

    def __post_init__(self) -> None:
        for name, (low, high) in RANGES.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not math.isfinite(value) or not low <= value <= high:
                raise SchedulerConfigError(
                    f'parameter {name!r} = {value!r} must be a number in [{low}, {high}]')
        for name in ('projection_count', 'lookahead_horizon', 'lookahead_beam'):
            if not isinstance(getattr(self, name), int):
                raise SchedulerConfigError(
                    f'parameter {name!r} = {getattr(self, name)!r} must be an integer')
        if self.parallel not in PARALLEL_MODES:
            raise SchedulerConfigError(
                f'parameter \'parallel\' = {self.parallel!r} must be one of {PARALLEL_MODES}')
        if self.planner not in PLANNERS:
            raise SchedulerConfigError(
                f'parameter \'planner\' = {self.planner!r} must be one of {PLANNERS}')
        if not isinstance(self.rule, str) or not self.rule:
            raise SchedulerConfigError(f'parameter \'rule\' = {self.rule!r} must be a rule name')
        if self.collision_dt_s < self.cartesian_dt_s:
            raise SchedulerConfigError(
                f'parameter \'collision_dt_s\' = {self.collision_dt_s} must be in '
                f'[cartesian_dt_s = {self.cartesian_dt_s}, 0.5]')

    def replace(self, **changes: Any) -> SchedulerConfig:
        """A validated copy with some parameters changed."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any]) -> SchedulerConfig:
        """Build from flat ROS-style parameters.

        ``materials`` and ``bins`` (two string lists of the same length) give
        ``material_bins``; unknown names raise.
        """
        known = {f.name for f in dataclasses.fields(cls)} - {'material_bins'}
        kwargs: dict[str, Any] = {}
        for key, value in values.items():
            if key in ('materials', 'bins'):
                continue
            if key not in known:
                raise SchedulerConfigError(f'unknown scheduler parameter {key!r}')
            kwargs[key] = value
        if 'materials' in values or 'bins' in values:
            materials = list(values.get('materials', []))
            bins = list(values.get('bins', []))
            if len(materials) != len(bins) or not materials:
                raise SchedulerConfigError(
                    f'parameters \'materials\' ({len(materials)}) and \'bins\' ({len(bins)}) '
                    'must be non-empty lists of the same length')
            kwargs['material_bins'] = dict(zip(materials, bins))
        return cls(**kwargs)

    @classmethod
    def from_yaml(cls, path: Path, node_name: str = 'raapwaste_scheduler') -> SchedulerConfig:
        """Read ``node_name: ros__parameters:`` of a ROS parameter file."""
        return cls.from_parameters(_node_section(Path(path), node_name))


def _node_section(path: Path, node_name: str = 'raapwaste_scheduler') -> dict[str, Any]:
    """``node_name: ros__parameters:`` of a ROS parameter file (SchedulerConfigError if none)."""
    import yaml  # only needed for files

    data = yaml.safe_load(path.read_text())
    try:
        return dict(data[node_name]['ros__parameters'])
    except (KeyError, TypeError) as exc:
        raise SchedulerConfigError(f'{path}: no {node_name}: ros__parameters: section') from exc


def load_scheduler_config(robot: str, config_dir: Path | None = None,
                          motion_profile: str = 'default', **overrides: Any) -> SchedulerConfig:
    """A trial's scheduler parameters for ``robot``, as the launch description merges them:
    ``config/scheduler.yaml``, then ``config/scheduler/<robot>.yaml`` when it exists (the
    robot's motion timing), then ``config/scheduler/profiles/<motion_profile>.yaml`` when it
    exists (how the motions of that profile blend), then ``overrides``.

    Raises:
        SchedulerConfigError: A file without the scheduler's section, or a bad value.
    """
    from raapwaste_robots.config import DEFAULT_CONFIG_DIR

    base = Path(config_dir) if config_dir is not None else DEFAULT_CONFIG_DIR
    merged: dict[str, Any] = {}
    for path in (base / 'scheduler.yaml', base / 'scheduler' / f'{robot}.yaml',
                 base / 'scheduler' / 'profiles' / f'{motion_profile}.yaml'):
        if path.is_file():
            merged.update(_node_section(path))
    merged.update(overrides)
    return SchedulerConfig.from_parameters(merged)
