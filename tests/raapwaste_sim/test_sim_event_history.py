"""A trial's world hands each step's events out and keeps none: a long run does not grow."""

from __future__ import annotations

from raapwaste_sim.settings import SIM_PARAMS, SimSettings, build_world


def test_the_trials_world_keeps_no_event_history() -> None:
    values = {spec.name: spec.default for spec in SIM_PARAMS}
    values.update({'spawn.rate_per_min': 120.0, 'camera.enabled': False})
    with build_world(SimSettings.from_values(values)) as world:
        handed_out = world.run_until(5.0)
        assert any(e.kind.value == 'spawned' for e in handed_out)
        assert world.events == ()  # nothing kept beyond what step() returned
