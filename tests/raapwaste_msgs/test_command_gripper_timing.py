"""CommandGripper's timing fields survive serialization with every field set."""

from __future__ import annotations

from rclpy.serialization import deserialize_message, serialize_message

from raapwaste_msgs.srv import CommandGripper
from tests.raapwaste_msgs.interfaces import filled


def test_a_timed_request_and_its_answer_round_trip_with_every_field_set() -> None:
    request = filled(CommandGripper.Request(), seed=1)
    assert request.execute_at.sec != 0 and request.execute_at.nanosec != 0
    assert request.clear_queued and request.command.action != 0
    back = deserialize_message(serialize_message(request), CommandGripper.Request)
    assert back == request
    response = filled(CommandGripper.Response(), seed=2)
    assert response.queued and response.state.object_held
    assert deserialize_message(serialize_message(response), CommandGripper.Response) == response


def test_defaults_mean_at_once_without_a_clear() -> None:
    request = CommandGripper.Request()
    assert (request.execute_at.sec, request.execute_at.nanosec) == (0, 0)
    assert not request.clear_queued and not CommandGripper.Response().queued
