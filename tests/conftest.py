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

