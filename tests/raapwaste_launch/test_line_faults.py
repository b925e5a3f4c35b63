"""``--fail-robot`` in the graph: the launcher kills a robot's nodes when the metrics node's
progress passes the failure's sim time."""

from __future__ import annotations

import pytest

from raapwaste_launch.trial import check_failures, failure_hook


class FakeLauncher:
    def __init__(self) -> None:
        self.killed: list[str] = []

    def kill(self, namespace: str) -> list[str]:
        self.killed.append(namespace)
        return []


def progress(t_s: float) -> str:
    return f'[INFO] {t_s:.0f} of 60 s: 3 spawned, 1 sorted, 2 on the belt; ST 1.0/min, SR 9 %'


def test_a_robot_dies_once_the_trial_passes_its_time_and_progress_shows_at_its_period() -> None:
    launcher = FakeLauncher()
    hook = failure_hook(launcher, {'robot1': 12.0}, 5.0, None)  # type: ignore[arg-type]
    shown = [t for t in range(1, 20) if not hook('raapwaste_metrics', progress(t))]
    assert launcher.killed == ['robot1']  # once
    assert shown == [5, 10, 15]
    assert hook('robot1/raapwaste_executor', 'any line') is False  # other lines pass


def test_a_failure_names_a_robot_of_the_line_at_a_time_of_the_trial() -> None:
    assert check_failures(('delta', 'ur5e'), {'robot2': 30.0}) == {'robot2': 30.0}
    for robots, failures, words in ((('delta',), {'robot1': 1.0}, 'no line'),
                                    (('delta', 'ur5e'), {'robot3': 1.0}, 'robot1, robot2'),
                                    (('delta', 'ur5e'), {'robot1': -1.0}, '>= 0')):
        with pytest.raises(ValueError, match=words):
            check_failures(robots, failures)
