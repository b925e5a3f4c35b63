"""Lock-step pacing: the sim's clock never runs ahead of the slowest paced node by more than
the bound; a silent node stops holding it back and the trial is no longer valid."""

from __future__ import annotations

import pytest

from raapwaste_sim.pacing import PaceConfig, Pacer, summary_from_values

CONFIG = PaceConfig(nodes=('scheduler', 'executor'), max_lag_s=0.05, silence_timeout_s=5.0)


def test_the_clock_waits_for_the_slowest_node() -> None:
    pacer = Pacer(CONFIG)
    assert not pacer.may_advance_to(0.01, wall_s=0.0)  # no one has reported yet
    pacer.report('scheduler', 1.0, wall_s=0.1)
    pacer.report('executor', 0.98, wall_s=0.1)
    assert pacer.may_advance_to(1.02, wall_s=0.1)
    assert not pacer.may_advance_to(1.04, wall_s=0.1)  # 0.06 ahead of the executor
    pacer.waited(0.02, 1.04)
    pacer.report('executor', 1.0, wall_s=0.12)
    assert pacer.may_advance_to(1.04, wall_s=0.12)
    summary = pacer.summary()
    assert summary['valid'] and summary['waits'] == 1
    nodes = summary['nodes']
    assert isinstance(nodes, dict)
    # the clock ran 0.04 s ahead of the executor at most: the 0.06 it asked for, it waited out
    assert nodes['executor']['max_lag_s'] == pytest.approx(0.04)
    assert nodes['executor']['held_wall_s'] == 0.02
    assert nodes['scheduler']['held_wall_s'] == 0.0


def test_a_silent_node_stops_holding_the_sim_and_makes_the_trial_invalid() -> None:
    pacer = Pacer(CONFIG)
    pacer.report('scheduler', 1.0, wall_s=0.0)
    pacer.report('executor', 1.0, wall_s=0.0)
    for wall_s in (1.0, 2.0, 4.0):
        pacer.report('scheduler', 1.0 + wall_s, wall_s=wall_s)
        assert not pacer.may_advance_to(1.0 + wall_s, wall_s)  # the executor is stuck
    pacer.report('scheduler', 7.0, wall_s=6.0)
    assert pacer.may_advance_to(7.0, wall_s=6.0)
    assert not pacer.valid
    assert summary_from_values(pacer.to_values()) == pacer.summary()


def test_reports_of_nodes_not_paced_or_not_finite_are_ignored() -> None:
    pacer = Pacer(CONFIG)
    assert not pacer.report('intruder', 1e9, wall_s=0.0)
    assert not pacer.report('executor', float('nan'), wall_s=0.0)
    assert not Pacer(PaceConfig()).enabled


@pytest.mark.parametrize(('max_lag_s', 'refused'), [(0.02, True), (0.026, True), (0.03, False)])
def test_a_lag_bound_the_sim_could_never_meet_is_refused_at_start_up(
        max_lag_s: float, refused: bool) -> None:
    """Below a /clock period (10 ms at 100 Hz) plus a batch of steps (4 at 240 Hz), no node
    could ever report close enough: the paced sim would wait forever."""
    from raapwaste_sim.errors import SimConfigError
    from raapwaste_sim.settings import SIM_PARAMS, SimSettings

    values = {spec.name: spec.default for spec in SIM_PARAMS}
    values.update({'pace.nodes': ['raapwaste_executor'], 'pace.max_lag_s': max_lag_s,
                   'clock.rate_hz': 100.0})
    if refused:
        with pytest.raises(SimConfigError, match=r'pace\.max_lag_s .* must be > 0\.0267'):
            SimSettings.from_values(values)
    else:
        assert SimSettings.from_values(values).pace.max_lag_s == max_lag_s
