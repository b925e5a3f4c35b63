"""Lock-step pacing: the sim's clock never runs ahead of the slowest paced node by more than
the bound; a silent node stops holding it back and the trial is no longer valid."""

from __future__ import annotations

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
    assert nodes['executor']['max_lag_s'] == 0.06 and nodes['executor']['held_wall_s'] == 0.02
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
