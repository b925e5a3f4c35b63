"""A peer node for the interface round-trip test, run as its own process.

It echoes every message type of raapwaste_msgs from ``/roundtrip/<Type>`` to
``/roundtrip/<Type>/echo``, answers every service with a fully set response, and serves every
action with one fully set feedback and a fully set result.
"""

from __future__ import annotations

import rclpy
from rclpy.action import ActionServer
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy

from tests.raapwaste_msgs.interfaces import filled, interface_names, interface_type

QOS = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE,
                 durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)


class EchoPeer(Node):
    def __init__(self) -> None:
        super().__init__('roundtrip_peer')
        self._keep: list[object] = []
        for name in interface_names('msg'):
            msg_type = interface_type('msg', name)
            pub = self.create_publisher(msg_type, f'/roundtrip/{name}/echo', QOS)
            self._keep.append(self.create_subscription(
                msg_type, f'/roundtrip/{name}', lambda m, p=pub: p.publish(m), QOS))
        for name in interface_names('srv'):
            srv_type = interface_type('srv', name)
            self._keep.append(self.create_service(
                srv_type, f'/roundtrip/{name}',
                lambda _req, resp: filled(resp, seed=5)))
        for name in interface_names('action'):
            action_type = interface_type('action', name)
            self._keep.append(ActionServer(
                self, action_type, f'/roundtrip/{name}',
                lambda handle, t=action_type: self._execute(handle, t)))

    def _execute(self, handle: object, action_type: object) -> object:
        handle.publish_feedback(filled(action_type.Feedback(), seed=3))  # type: ignore
        handle.succeed()  # type: ignore[attr-defined]
        return filled(action_type.Result(), seed=4)  # type: ignore[attr-defined]


def main() -> None:
    rclpy.init()
    node = EchoPeer()
    executor = MultiThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
