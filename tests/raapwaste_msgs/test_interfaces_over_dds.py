"""Every raapwaste_msgs interface crosses DDS between two processes unchanged."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import pytest

from tests.raapwaste_msgs.interfaces import filled, interface_names, interface_type
from tests.ros_helpers import NodeProcess, wait_for

pytestmark = pytest.mark.graph

TIMEOUT_S = 20.0


@pytest.fixture
def peer(ros_domain: int, tmp_path: Path) -> Any:
    process = NodeProcess([sys.executable, '-m', 'tests.raapwaste_msgs.echo_peer'],
                          'roundtrip_peer', tmp_path)
    yield process
    process.stop()


@pytest.fixture
def node(rclpy_context: Any) -> Any:
    from rclpy.node import Node

    test_node = Node('roundtrip_client', context=rclpy_context)
    yield test_node
    test_node.destroy_node()


def spin_until(node: Any, done: Any, timeout_s: float = TIMEOUT_S) -> bool:
    import rclpy

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not done():
        rclpy.spin_once(node, timeout_sec=0.05)
    return bool(done())


def test_every_interface_is_defined() -> None:
    assert len(interface_names('msg')) >= 10
    assert {'GetPlan', 'CommandGripper'} <= set(interface_names('srv'))
    assert {'FollowJointTrajectory', 'ExecutePlan'} <= set(interface_names('action'))


def test_every_message_type_round_trips(peer: NodeProcess, node: Any) -> None:
    from tests.raapwaste_msgs.echo_peer import QOS

    received: dict[str, Any] = {}
    sent: dict[str, Any] = {}
    publishers = {}
    for i, name in enumerate(interface_names('msg')):
        msg_type = interface_type('msg', name)
        sent[name] = filled(msg_type(), seed=i)
        publishers[name] = node.create_publisher(msg_type, f'/roundtrip/{name}', QOS)
        node.create_subscription(msg_type, f'/roundtrip/{name}/echo',
                                 lambda m, n=name: received.__setitem__(n, m), QOS)

    def all_back() -> bool:
        for name, pub in publishers.items():
            if name not in received and pub.get_subscription_count() > 0:
                pub.publish(sent[name])
        return len(received) == len(sent)

    assert spin_until(node, all_back), (
        f'missing echoes: {sorted(set(sent) - set(received))}\n{peer.output()}')
    for name, msg in sent.items():
        assert received[name] == msg, name


@pytest.mark.parametrize('name', interface_names('srv'))
def test_every_service_round_trips(peer: NodeProcess, node: Any, name: str) -> None:
    srv_type = interface_type('srv', name)
    client = node.create_client(srv_type, f'/roundtrip/{name}')
    assert spin_until(node, client.service_is_ready), peer.output()
    future = client.call_async(filled(srv_type.Request(), seed=1))
    assert spin_until(node, future.done), peer.output()
    assert future.result() == filled(srv_type.Response(), seed=5)


@pytest.mark.parametrize('name', interface_names('action'))
def test_every_action_round_trips(peer: NodeProcess, node: Any, name: str) -> None:
    from rclpy.action import ActionClient

    action_type = interface_type('action', name)
    client = ActionClient(node, action_type, f'/roundtrip/{name}')
    assert spin_until(node, client.server_is_ready), peer.output()
    feedback: list[Any] = []
    goal_future = client.send_goal_async(filled(action_type.Goal(), seed=2),
                                         feedback_callback=feedback.append)
    assert spin_until(node, goal_future.done), peer.output()
    handle = goal_future.result()
    assert handle.accepted
    result_future = handle.get_result_async()
    assert spin_until(node, result_future.done), peer.output()
    assert result_future.result().result == filled(action_type.Result(), seed=4)
    assert wait_for(lambda: spin_until(node, lambda: bool(feedback), 1.0), TIMEOUT_S)
    assert feedback[0].feedback == filled(action_type.Feedback(), seed=3)
    client.destroy()
