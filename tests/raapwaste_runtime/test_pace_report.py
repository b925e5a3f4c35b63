"""The pace report charges planning by the CPU time the planner used, not by wall time."""

from __future__ import annotations

import threading
import time

import pytest


def _reached_from_another_thread(reporter: object) -> float:
    """reached_s as the report timer sees it: from a thread other than the planner's."""
    out: list[float] = []
    thread = threading.Thread(target=lambda: out.append(reporter.reached_s()))  # type: ignore[attr-defined]
    thread.start()
    thread.join()
    return out[0]


def _burn_cpu(seconds: float) -> None:
    end = time.thread_time() + seconds
    while time.thread_time() < end:
        pass


def test_busy_work_reaches_sim_time_by_its_cpu_time(rclpy_context: object) -> None:
    import rclpy

    from raapwaste_runtime.pace_report import PaceReporter

    node = rclpy.create_node('pace_report_test')
    try:
        reporter = PaceReporter(node, sim_s_per_cpu_s=2.0)
        with reporter.busy():
            r0 = _reached_from_another_thread(reporter)
            time.sleep(0.3)  # waiting for a core (or anything) is no work done
            r1 = _reached_from_another_thread(reporter)
            _burn_cpu(0.1)
            r2 = _reached_from_another_thread(reporter)
        assert r1 - r0 < 0.05
        assert r2 - r1 == pytest.approx(2.0 * 0.1, abs=0.05)
    finally:
        node.destroy_node()
