"""The replay node: plays a bag into the graph on its original timeline, with ``/clock``.

Messages are published as the recorded CDR bytes (rclpy's ``Publisher.publish`` takes
``bytes`` and publishes them raw), each topic with the QoS its publishers offered when it was
recorded, except that a best-effort topic is offered RELIABLE (``reliable``, the default): that
still matches every best-effort subscriber, and a reliable subscriber then gets every message
even after it stalled for a while (what a busy perception node missed is sent again, from a
history of ``history_depth`` messages), so a replay reproduces its run. ``/clock``
(rosgraph_msgs/Clock) carries the bag time, so nodes with ``use_sim_time`` run on the bag's
timeline; the bag's own ``/clock`` messages are then not replayed. Remap topics with ROS
remapping (``--ros-args -r /from:=/to``).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from rclpy.task import Future
from rosgraph_msgs.msg import Clock

from raapwaste_bags.conversions import clock_message, message_class, qos_to_rclpy
from raapwaste_bags.errors import BagError
from raapwaste_bags.reader import BagMessage, BagReader
from raapwaste_bags.timeline import Playback, PlaybackResult
from raapwaste_runtime.node_main import EXIT_FAILED, EXIT_OK, ConfigurationError
from raapwaste_runtime.parameters import ParamSpec, declare_parameters

NODE_NAME = 'replay'
CLOCK_TOPIC = '/clock'
CLOCK_QOS = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE,
                       durability=QoSDurabilityPolicy.VOLATILE)
ACK_TIMEOUT_S = 2.0

PARAMS = (
    ParamSpec('bag', '', 'Bag folder to play.', read_only=True),
    ParamSpec('rate', 1.0, 'Playback speed (2 = twice as fast as recorded).',
              min_value=0.01, max_value=1000.0, read_only=True),
    ParamSpec('topics', [''], 'Topics to play; empty: every topic of the bag.', read_only=True),
    ParamSpec('publish_clock', True, 'Publish /clock with the bag time.', read_only=True),
    ParamSpec('clock_rate_hz', 100.0, 'How often /clock is published, Hz (wall).',
              min_value=1.0, max_value=10_000.0, read_only=True),
    ParamSpec('start_offset_s', 0.0, 'Start this far into the bag, s (bag time).',
              min_value=0.0, read_only=True),
    ParamSpec('wait_for_subscribers_s', 0.0, 'Before playing, wait up to this long until every '
              'topic has a subscriber, s (0: do not wait).', min_value=0.0, max_value=3600.0,
              read_only=True),
    ParamSpec('exit_when_done', True, 'End the process when the bag has been played.',
              read_only=True),
    ParamSpec('reliable', True, 'Offer best-effort topics RELIABLE (matches best-effort and '
              'reliable subscribers; false: exactly the recorded QoS).', read_only=True),
    ParamSpec('history_depth', 30, 'Messages kept for resending on a topic offered reliable '
              'in place of best effort.', min_value=1, max_value=10_000, read_only=True),
)


@dataclass(frozen=True)
class ReplayConfig:
    """The replay node's parameters, checked."""

    bag: Path
    rate: float
    topics: tuple[str, ...]
    publish_clock: bool
    clock_rate_hz: float
    start_offset_s: float
    wait_for_subscribers_s: float
    exit_when_done: bool
    reliable: bool
    history_depth: int

    @classmethod
    def from_values(cls, values: dict[str, Any]) -> ReplayConfig:
        if not values['bag']:
            raise ConfigurationError('parameter \'bag\' is empty: name the bag folder to play')
        return cls(Path(values['bag']), float(values['rate']),
                   tuple(t for t in values['topics'] if t), bool(values['publish_clock']),
                   float(values['clock_rate_hz']), float(values['start_offset_s']),
                   float(values['wait_for_subscribers_s']), bool(values['exit_when_done']),
                   bool(values['reliable']), int(values['history_depth']))


class ReplayNode(Node):
    """Plays a bag into the graph.

    Node name: ``replay``.
    Publishers: every played topic of the bag (its recorded type and offered QoS, raw CDR);
        ``/clock`` (rosgraph_msgs/Clock, reliable) unless ``publish_clock`` is false.
    Subscriptions, services, actions: none.
    Parameters: ``bag`` (string, required), ``rate`` (double, 1.0, [0.01, 1000]), ``topics``
        (string[], empty = all), ``publish_clock`` (bool, true), ``clock_rate_hz`` (double,
        100 Hz), ``start_offset_s`` (double, 0 s), ``wait_for_subscribers_s`` (double, 0 s),
        ``exit_when_done`` (bool, true), ``reliable`` (bool, true), ``history_depth`` (int, 30,
        [1, 10000]). ``use_sim_time`` is forced false: this node is the clock.

    Playback runs in its own thread, started by ``start()``; ``destroy_node()`` stops it. With
    ``exit_when_done``, ``done`` (a Future) completes with the exit code when playback ends.
    """

    def __init__(self, parameter_overrides: Sequence[Any] = ()) -> None:
        overrides = [*parameter_overrides, Parameter('use_sim_time', value=False)]
        super().__init__(NODE_NAME, parameter_overrides=overrides)
        self.config = ReplayConfig.from_values(declare_parameters(self, PARAMS))
        try:
            self._reader = BagReader(self.config.bag)
        except BagError as err:
            raise ConfigurationError(f'parameter \'bag\': {err}') from err
        unknown = sorted(set(self.config.topics) - set(self._reader.topics))
        if unknown:
            self._reader.close()
            raise ConfigurationError(
                f'parameter \'topics\': {unknown} are not in the bag (it has '
                f'{sorted(self._reader.topics)})')
        selected = self.config.topics or tuple(self._reader.topics)
        if self.config.publish_clock:
            selected = tuple(t for t in selected if t != CLOCK_TOPIC)
        self._played: dict[str, Any] = {}
        for topic in selected:
            info = self._reader.topics[topic]
            offered = info.offered_qos_profiles
            qos = qos_to_rclpy(offered[0]) if offered else QoSProfile(depth=10)
            if self.config.reliable and qos.reliability == QoSReliabilityPolicy.BEST_EFFORT:
                qos.reliability = QoSReliabilityPolicy.RELIABLE
                qos.depth = max(qos.depth, self.config.history_depth)
            try:
                msg_type = message_class(info.type_name)
            except BagError as err:
                self.get_logger().warning(f'{topic}: not played: {err}')
                continue
            self._played[topic] = self.create_publisher(msg_type, topic, qos)
        self._clock_pub = (self.create_publisher(Clock, CLOCK_TOPIC, CLOCK_QOS)
                           if self.config.publish_clock else None)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.result: PlaybackResult | None = None
        # run_node() spins until this completes and exits with its int result.
        self.done = Future() if self.config.exit_when_done else None

    def start(self) -> None:
        """Start playing in a thread (once)."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._play, name='replay', daemon=True)
            self._thread.start()

    def _wait_for_subscribers(self) -> None:
        deadline = time.monotonic() + self.config.wait_for_subscribers_s
        publishers = list(self._played.values())
        while time.monotonic() < deadline and not self._stop.is_set():
            if all(p.get_subscription_count() > 0 for p in publishers):
                return
            self._stop.wait(0.05)
        missing = [t for t, p in self._played.items() if p.get_subscription_count() == 0]
        if missing and not self._stop.is_set():
            self.get_logger().warning(f'playing with no subscriber on {missing}')

    def _publish(self, message: BagMessage) -> None:
        publisher = self._played.get(message.topic)
        if publisher is not None:
            publisher.publish(message.data)

    def _publish_clock(self, stamp_ns: int) -> None:
        if self._clock_pub is not None:
            self._clock_pub.publish(clock_message(stamp_ns))

    def _play(self) -> None:
        try:
            if self.config.wait_for_subscribers_s > 0.0:
                self._wait_for_subscribers()
            start_ns = self._reader.start_ns + round(self.config.start_offset_s * 1e9)
            playback = Playback(
                self._reader.messages(topics=list(self._played), start_ns=start_ns),
                rate=self.config.rate,
                clock_period_s=1.0 / self.config.clock_rate_hz if self._clock_pub else 0.0,
                now=time.monotonic, wait=self._stop.wait)
            self.get_logger().info(f'playing {self.config.bag} at rate {self.config.rate:g}')
            self.result = playback.run(self._publish, self._publish_clock)
            code = EXIT_OK
            for publisher in self._played.values():
                publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
            self.get_logger().info(f'played {self.result.messages} messages, '
                                   f'{self.result.clock_ticks} clock ticks')
        except Exception as err:  # noqa: BLE001 - the thread must report, not die silently
            code = EXIT_FAILED
            if not self._stop.is_set():
                self.get_logger().error(f'playback failed: {err!r}')
        if self.done is not None and not self.done.done():
            self.done.set_result(code)

    def destroy_node(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        self._reader.close()
        super().destroy_node()
