"""The sorting controller's parameters: specs (declared by the node) and the frozen config."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from raapwaste_runtime.parameters import ParamSpec, config_from_values, dataclass_specs


@dataclass(frozen=True)
class SortingConfig:
    """Timing and recovery of the sorting tree. Times are sim seconds."""

    tick_rate_hz: float = 20.0
    plan_lead_s: float = 0.5
    handover_margin_s: float = 0.1
    handover_lag_factor: float = 2.5
    handover_lag_decay: float = 0.9
    min_start_lead_s: float = 0.02
    request_timeout_s: float = 5.0
    retry_period_s: float = 0.5
    max_attempts: int = 2
    grasp_verify_delay_s: float = 0.1
    execute_margin_s: float = 5.0
    release_timeout_s: float = 3.0
    home_timeout_s: float = 20.0
    wait_at_home: bool = True
    queue_next_plan: bool = True
    prefetch_lead_s: float = 1.0
    home_lead_s: float = 0.3
    claim_lapse_s: float = 1.0
    claim_announce_period_s: float = 0.1
    claim_keep_s: float = 30.0
    claim_commit_lead_s: float = 0.3

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> SortingConfig:
        """Build from parameter values, checking each; unknown keys are ignored."""
        return config_from_values(cls, PARAMS, values)


PASS_MARGIN_S = 10.0
"""Beyond the ride to the last robot: a piece a robot took stays claimed this much longer."""


def least_claim_keep_s(downstream_m: float, belt_speed_mps: float) -> float:
    """The shortest ``claim_keep_s`` for a robot of a line with ``downstream_m`` of the line
    after it: a piece it took must stay claimed until it is past the last robot's reach, since
    the queues downstream hold it until then."""
    return downstream_m / max(belt_speed_mps, 1e-9) + PASS_MARGIN_S


def check_claim_keep(config: SortingConfig, downstream_m: float, belt_speed_mps: float) -> None:
    """Raises ValueError naming ``claim_keep_s`` and its least value when it is too short for
    the line (no robot downstream: nothing to check)."""
    if downstream_m <= 0.0:
        return
    least_s = least_claim_keep_s(downstream_m, belt_speed_mps)
    if config.claim_keep_s < least_s:
        raise ValueError(
            f'parameter claim_keep_s = {config.claim_keep_s:g} s is shorter than a piece takes '
            f'to pass the {downstream_m:g} m of the line downstream at {belt_speed_mps:g} m/s: '
            f'allowed [{least_s:.0f}, 3600]')


PARAMS: tuple[ParamSpec, ...] = dataclass_specs(SortingConfig, {
    'tick_rate_hz': ('Tree tick rate, Hz of sim time.', 1.0, 1000.0),
    'plan_lead_s': (
        'Start time of a fresh plan after now (covers planning and acceptance), s.',
        0.0, 30.0),
    'handover_margin_s': (
        "Pause between a plan's end and the next pipelined plan's start, s.",
        0.0, 10.0),
    'handover_lag_factor': (
        "The pause between plans is at least this times the measured lag from a plan's end to its "
        'result reaching the tree (the next goal travels as long).',
        0.0, 100.0),
    'handover_lag_decay': (
        'Per sorted object, the measured lag decays by this factor unless a new one is larger.',
        0.0, 1.0),
    'min_start_lead_s': (
        'A prefetched plan starting sooner than this is dropped and a fresh one requested, s.',
        0.0, 10.0),
    'prefetch_lead_s': (
        "Ask for the next plan once the running plan's end is this close, s (beyond a plan's "
        'length: as soon as it runs). Later, the scheduler sees more of the stream; it must '
        'cover the decision, the round trip and the executor taking the plan.',
        0.05, 600.0),
    'request_timeout_s': ("Longest wait for the scheduler's answer, s.", 0.01, 600.0),
    'retry_period_s': ('Wait before asking again when there is no plan, s.', 0.0, 60.0),
    'max_attempts': ('Failed attempts at one object before it is skipped.', 1, 100),
    'grasp_verify_delay_s': (
        'Delay after the tracking segment before the gripper state must show the object held, s.',
        0.0, 5.0),
    'execute_margin_s': (
        "An execution not ended this long after the plan's end is cancelled, s.",
        0.0, 600.0),
    'release_timeout_s': ('Longest wait for a release, s.', 0.01, 60.0),
    'home_timeout_s': ('Longest wait for the return home, s.', 0.01, 600.0),
    'home_lead_s': ('Start of the way home after now, s.', 0.0, 10.0),
    'claim_lapse_s': (
        'In a line of robots, a robot not heard for this long is gone, and its claims on pieces '
        'with it, s.', 0.05, 60.0),
    'claim_keep_s': (
        'In a line of robots, a piece this robot took stays claimed this long after its grasp, '
        's: longer than the piece takes to pass the robots downstream, whose queues hold it.',
        1.0, 3600.0),
    'claim_commit_lead_s': (
        "In a line of robots, a plan's claim is committed this long before the plan starts "
        '(until then a robot predicting an earlier pick may take the piece, and the plan is '
        "dropped), s: more than the executor's segment send lead and a cancel's travel.",
        0.0, 10.0),
    'claim_announce_period_s': (
        "In a line of robots, the period of this robot's claim announcement (its heartbeat), "
        's; it is also sent at every change.', 0.005, 10.0),
    'wait_at_home': (
        'With no plan, move home (above the belt) and wait there rather than above the last bin.'),
    'queue_next_plan': (
        'Send the pipelined plan to the executor as soon as it arrives, to wait there behind the '
        "running one (the executor's queue_depth 1): the pause between plans is then "
        'handover_margin_s alone, as no result or goal travels between them; else it goes after '
        "the running one's result and the pause covers that lag (handover_lag_factor)."),
})
