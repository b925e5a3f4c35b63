"""The executor's parameters: specs (declared by the node) and the frozen config they fill."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from raapwaste_robots.limits import RobotLimits
from raapwaste_robots.selection import CELL_PARAM, MOTION_PROFILE_PARAM, SELECTION_PARAMS
from raapwaste_runtime.node_main import ConfigurationError
from raapwaste_runtime.parameters import ParamSpec, config_from_values, dataclass_specs


@dataclass(frozen=True)
class ExecutorConfig:
    """How plans are checked and monitored. Defaults follow MoveIt's trajectory execution."""

    start_tolerance_rad: float = 0.01
    start_velocity_tolerance_rps: float = 0.1
    timeout_scaling: float = 1.1
    timeout_margin_s: float = 0.5
    disturbance_threshold_rad: float = 0.2
    tracking_time_slack_s: float = 0.05
    tracking_latency_wall_s: float = 0.15
    gripper_timeout_s: float = 2.0
    hold_time_s: float = 0.1
    monitor_rate_hz: float = 100.0
    standstill_speed_rps: float = 0.01
    diagnostics_period_s: float = 1.0
    joint_state_wait_s: float = 2.0
    segment_send_lead_s: float = 0.5
    queue_depth: int = 1

    def segment_deadline_s(self, expected_s: float) -> float:
        """Longest a segment may take: scaling × expected + margin (MoveIt: 1.1 × + 0.5 s)."""
        return self.timeout_scaling * expected_s + self.timeout_margin_s

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> ExecutorConfig:
        """Build from parameter values, checking each; unknown keys are ignored."""
        return config_from_values(cls, PARAMS, values)


PARAMS: tuple[ParamSpec, ...] = dataclass_specs(ExecutorConfig, {
    'start_tolerance_rad': (
        'Largest distance of the first point from the measured joint state (MoveIt '
        'allowed_start_tolerance), rad.',
        0.0, 1.0),
    'start_velocity_tolerance_rps': (
        'Largest difference of the first point\'s velocity from the predicted one (the arm\'s, '
        'or the running plan\'s at its end: a moving hand-over), rad/s; MoveIt checks the '
        'position only, as the arm starts at rest there.',
        0.0, 10.0),
    'timeout_scaling': (
        'A segment times out past scaling x expected + margin (MoveIt '
        'allowed_execution_duration_scaling).',
        1.0, 10.0),
    'timeout_margin_s': (
        'Margin added to the scaled duration (MoveIt allowed_goal_duration_margin), s.',
        0.0, 60.0),
    'disturbance_threshold_rad': (
        'Tracking error beyond which the robot is stopped as disturbed, rad.',
        0.001, 3.2),
    'tracking_time_slack_s': (
        'Time window either side of the nominal time within which the measured state may match '
        'the desired one, s.',
        0.0, 1.0),
    'tracking_latency_wall_s': (
        "Wall-time latency of the graph (a goal's round trip), s: the tracking slack is at least "
        'this x the measured real-time factor, as a late goal leaves the robot standing that long '
        "in sim time, and a segment's deadline grows by as much, as its result comes back that "
        'late.',
        0.0, 1.0),
    'gripper_timeout_s': ('Longest wait for a gripper answer, s.', 0.01, 60.0),
    'hold_time_s': ('time_from_start of the single point of a hold goal, s.', 0.001, 5.0),
    'monitor_rate_hz': (
        'Rate of the deadline checks and feedback, Hz of the node clock.',
        1.0, 1000.0),
    'standstill_speed_rps': (
        'Joint speed below which the robot counts as at standstill, rad/s.',
        0.0, 1.0),
    'diagnostics_period_s': ('Period of /diagnostics, s.', 0.05, 60.0),
    'joint_state_wait_s': (
        'Longest wait for a first joint state when a goal arrives before any (start-up), s.',
        0.0, 60.0),
    'segment_send_lead_s': (
        'Each segment stamped with its start time goes to the controller this long before it, sim '
        's, while the previous segment still runs (the controller takes over at the stamp): the '
        "goal's round trip is then off the timeline; each gripper command goes out as far ahead "
        'of its boundary, timed for it (the sim applies it then). It must exceed the round trip '
        'in sim time (wall latency x real-time factor); 0 sends each segment at its stamp and '
        'each gripper command at its boundary.',
        0.0, 2.0),
    'queue_depth': (
        'Goals accepted while a plan runs, queued behind it (0 or 1): the next pipelined plan '
        "begins once the running one's segments are all with the controller, so no result or goal "
        'round trip lies between two plans (raapwaste_executor.plan_queue); 0 rejects a goal '
        'while one runs.',
        0, 1),
}) + (
    ParamSpec('robot', 'ur5e', "Robot model (config/robots/<robot>.yaml) whose joint limits "
              "every plan must keep; '' = none (limits not checked: a test cell's own joints).",
              read_only=True),
    ParamSpec('config_dir', '', "config/ directory of the robot model; '' = the repository's.",
              read_only=True),
    *SELECTION_PARAMS,
)


def robot_limits(values: Mapping[str, Any]) -> RobotLimits | None:
    """The joint limits of the robot the parameters ``robot`` and ``config_dir`` name (None
    for ``robot`` '': no limits are checked).

    Raises:
        ConfigurationError: no such robot, naming the ones there are.
    """
    from raapwaste_robots import available_robots, load_robot
    from raapwaste_robots.model import RobotConfigError

    if not values.get('robot', 'ur5e'):
        return None
    config_dir = values.get('config_dir') or None
    try:
        return RobotLimits.of(load_robot(
            str(values.get('robot', 'ur5e')), config_dir=config_dir,
            cell=str(values.get('cell', CELL_PARAM.default)),
            motion_profile=str(values.get('motion_profile', MOTION_PROFILE_PARAM.default))))
    except (RobotConfigError, OSError) as err:
        known = ', '.join(available_robots(config_dir))
        raise ConfigurationError(f'robot: {err} (robots: {known})') from err
