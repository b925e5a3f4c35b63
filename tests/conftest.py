"""Fixtures shared by every test folder."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.ros_helpers import private_domain


@pytest.fixture
def ros_domain() -> Iterator[int]:
    """A private ROS_DOMAIN_ID for this test, with localhost discovery."""
    with private_domain() as domain:
        yield domain


@pytest.fixture
def rclpy_context(ros_domain: int) -> Iterator[object]:
    """rclpy's default context, initialised on the test's private domain, then shut down."""
    import rclpy

    rclpy.init()
    try:
        yield rclpy.get_default_context()
    finally:
        rclpy.try_shutdown()


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Give tests that run node processes over DDS two more tries.

    They run against wall-clock deadlines on machines shared with other work (CI runs on a
    2-core box); a real defect fails all three tries, a stall of the machine does not.
    """
    for item in items:
        if item.get_closest_marker('graph') is not None:
            item.add_marker(pytest.mark.flaky(reruns=2, reruns_delay=2))
