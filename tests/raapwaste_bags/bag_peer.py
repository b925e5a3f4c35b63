"""A publisher of the sample traffic for the record tests, run as its own process.

``python -m tests.raapwaste_bags.bag_peer once``: waits (with a deadline) until every topic has
a subscriber, publishes ``samples()`` once, waits until every message is acknowledged, prints
``ACKED`` and keeps spinning. ``stream``: publishes the samples over and over at 100 Hz.
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy

from tests.raapwaste_bags.bag_samples import TOPICS, message_type, samples

RELIABLE = QoSProfile(depth=100, reliability=QoSReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=QoSReliabilityPolicy.RELIABLE,
                     durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)
SUBSCRIBER_DEADLINE_S = 60.0


def main() -> None:
    mode = sys.argv[1] if len(sys.argv) > 1 else 'once'
    rclpy.init()
    node = Node('bag_peer')
    publishers = {
        topic: node.create_publisher(
            message_type(type_name), topic,
            LATCHED if topic == '/camera/camera_info' else RELIABLE)
        for topic, type_name in TOPICS.items()}
    try:
        deadline = time.monotonic() + SUBSCRIBER_DEADLINE_S
        while (time.monotonic() < deadline
               and not all(p.get_subscription_count() for p in publishers.values())):
            rclpy.spin_once(node, timeout_sec=0.05)
        print('SUBSCRIBED', flush=True)
        traffic = samples()
        if mode == 'once':
            for topic, msg in traffic:
                publishers[topic].publish(msg)
            for publisher in publishers.values():
                publisher.wait_for_all_acked(Duration(seconds=30))
            print('ACKED', flush=True)
            rclpy.spin(node)
        else:
            i = 0
            while rclpy.ok():
                topic, msg = traffic[i % len(traffic)]
                publishers[topic].publish(msg)
                i += 1
                rclpy.spin_once(node, timeout_sec=0.01)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
