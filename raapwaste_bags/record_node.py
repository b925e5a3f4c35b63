"""The recorder node: writes the graph's topics, exactly as received, to a rosbag2 MCAP bag.

Messages are taken with ``raw=True`` subscriptions and written byte for byte: re-serialising in
rclpy would pad with bytes that vary run to run (and that ``rosbags`` rejects). Each message is
stamped with its receive time on the node's clock: sim time under ``use_sim_time`` (messages that
arrive before the first ``/clock`` are held, then stamped with it), else wall time.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.task import Future

from raapwaste_bags.conversions import message_class, qos_from_rclpy, qos_to_rclpy
from raapwaste_bags.errors import BagError
from raapwaste_bags.metadata import BagMetadata
from raapwaste_bags.qos import adapt_to_offers
from raapwaste_bags.writer import BagWriter, Compression
from raapwaste_runtime.node_main import EXIT_OK, ConfigurationError
from raapwaste_runtime.parameters import ParamSpec, declare_parameters

NODE_NAME = 'recorder'
DEFAULT_TOPICS = (
    '/camera/image_raw', '/camera/camera_info', '/raapwaste/detections', '/raapwaste/grasps',
    '/raapwaste/sim/events', '/raapwaste/metrics', '/joint_states', '/clock',
)
# Topics of the ROS machinery, never recorded by --all.
SKIPPED_BY_ALL = ('/rosout', '/parameter_events')
MAX_HELD = 10_000
COMPRESSIONS = {'zstd': Compression.ZSTD, 'lz4': Compression.LZ4, 'none': Compression.NONE}

PARAMS = (
    ParamSpec('topics', list(DEFAULT_TOPICS),
              'Topics to record; their types are discovered from the graph.'),
    ParamSpec('all_topics', False, 'Record every topic of the graph (but /rosout and '
              '/parameter_events) instead of `topics`.'),
    ParamSpec('output', '', 'Bag folder to create; must not exist. Empty: '
              'bags/raapwaste_<date>-<time> in the working directory.', read_only=True),
    ParamSpec('compression', 'zstd', 'MCAP chunk compression.', choices=tuple(COMPRESSIONS),
              read_only=True),
    ParamSpec('chunk_size_bytes', 1 << 20, 'Uncompressed MCAP chunk size, bytes.',
              min_value=1024, max_value=1 << 30, read_only=True),
    ParamSpec('queue_depth', 100, 'Depth of each subscription queue, messages.', min_value=1,
              max_value=100_000, read_only=True),
    ParamSpec('discovery_period_s', 0.2, 'How often the graph is searched for the topics, s.',
              min_value=0.01, max_value=60.0, read_only=True),
    ParamSpec('status_period_s', 10.0, 'How often the message count is logged, s (0: never).',
              min_value=0.0, max_value=3600.0, read_only=True),
    ParamSpec('max_duration_s', 0.0, 'Close the bag and end the process once the bag spans '
              'this long, s on the recording clock (0: record until stopped).',
              min_value=0.0, max_value=1e6, read_only=True),
)


@dataclass(frozen=True)
class RecorderConfig:
    """The recorder's parameters, checked."""

    topics: tuple[str, ...]
    all_topics: bool
    output: Path
    compression: Compression
    chunk_size_bytes: int
    queue_depth: int
    discovery_period_s: float
    status_period_s: float
    max_duration_s: float = 0.0

    @classmethod
    def from_values(cls, values: dict[str, Any]) -> RecorderConfig:
        topics = tuple(str(t) for t in values['topics'])
        bad = [t for t in topics if not t.startswith('/')]
        if bad:
            raise ConfigurationError(f'parameter \'topics\': {bad} are not absolute topic names '
                                     '(allowed: names starting with "/")')
        if not topics and not values['all_topics']:
            raise ConfigurationError('parameter \'topics\' is empty and all_topics is false: '
                                     'nothing to record')
        output = Path(values['output'] or default_output())
        return cls(topics, bool(values['all_topics']), output,
                   COMPRESSIONS[values['compression']],
                   int(values['chunk_size_bytes']), int(values['queue_depth']),
                   float(values['discovery_period_s']), float(values['status_period_s']),
                   float(values['max_duration_s']))


def default_output() -> str:
    """``bags/raapwaste_YYYY_MM_DD-HH_MM_SS`` (rosbag2's naming, with the project's prefix)."""
    return str(Path('bags') / datetime.now().strftime('raapwaste_%Y_%m_%d-%H_%M_%S'))


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """Ignore SIGINT and SIGTERM inside the block (main thread only), then restore them."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = {sig: signal.signal(sig, signal.SIG_IGN) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in saved.items():
            signal.signal(sig, handler if handler is not None else signal.SIG_DFL)


class RecorderNode(Node):
    """Records topics of the graph to a bag folder.

    Node name: ``recorder``.
    Subscriptions: every topic of ``topics`` (or every topic, ``all_topics``), raw CDR, with a
        QoS adapted to what its publishers offer (best effort if any is, transient local if all
        are), subscribed as soon as the topic has a publisher in the graph.
    Publishers, services, actions: none.
    Parameters: ``topics`` (string[], the graph's topics), ``all_topics`` (bool, false),
        ``output`` (string, bag folder; default ``bags/raapwaste_<date>-<time>``),
        ``compression`` (zstd | lz4 | none), ``chunk_size_bytes`` (int, 1 MiB, >= 1024),
        ``queue_depth`` (int, 100), ``discovery_period_s`` (double, 0.2 s),
        ``status_period_s`` (double, 10 s; logs the message count), ``max_duration_s``
        (double, 0 s = unlimited), ``use_sim_time``.

    The bag is created at construction and closed (summary, indexes, ``metadata.yaml``) by
    ``close_bag()``, which ``destroy_node()`` calls: on Ctrl-C or SIGTERM the bag is complete.
    With ``max_duration_s``, the bag is closed once it spans that long and ``done`` (a Future,
    else None) completes with exit code 0, so ``run_node`` ends the process (and a launch
    description can end the launch with it).
    """

    def __init__(self, parameter_overrides: Sequence[Any] = (), context: Any = None) -> None:
        super().__init__(NODE_NAME, parameter_overrides=list(parameter_overrides),
                         context=context)
        self.config = RecorderConfig.from_values(declare_parameters(self, PARAMS))
        self._lock = threading.Lock()
        self._held: list[tuple[str, bytes]] = []
        self._warned: set[str] = set()
        self._recorded: dict[str, Any] = {}
        # run_node() spins until this completes and exits with its int result.
        self.done: Future | None = Future() if self.config.max_duration_s > 0.0 else None
        self._max_duration_ns = round(self.config.max_duration_s * 1e9)
        self._finishing = False
        self.writer = BagWriter(self.config.output, compression=self.config.compression,
                                chunk_size_bytes=self.config.chunk_size_bytes)
        try:
            self.writer.open()
        except (BagError, OSError) as err:
            raise ConfigurationError(f'parameter \'output\': {err}') from err
        self._sim_time = bool(self.get_parameter('use_sim_time').value)
        self.get_logger().info(f'recording to {self.config.output} '
                               f'({"sim" if self._sim_time else "wall"} time)')
        self._discover()
        # Steady timers: under use_sim_time, node-clock timers stand still until a /clock comes,
        # and the recorder must find topics (and report) before that.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.config.discovery_period_s, self._discover, clock=steady)
        self._logged_count = 0
        if self.config.status_period_s > 0.0:
            self.create_timer(self.config.status_period_s, self._log_status, clock=steady)

    def _wanted(self, topic: str) -> bool:
        if self.config.all_topics:
            return topic not in SKIPPED_BY_ALL
        return topic in self.config.topics

    def _discover(self) -> None:
        if not self.writer.is_open:
            return
        for topic, types in self.get_topic_names_and_types():
            if topic in self._recorded or not self._wanted(topic):
                continue
            if len(types) != 1:
                self._warn_once(topic, f'{topic}: published with {len(types)} types {types}; '
                                       'not recorded')
                continue
            self._subscribe(topic, types[0])

    def _subscribe(self, topic: str, type_name: str) -> None:
        offers = [qos_from_rclpy(i.qos_profile)
                  for i in self.get_publishers_info_by_topic(topic)]
        if not offers:
            # Known only from a subscription (or its publisher is not fully discovered yet):
            # without an offer the QoS cannot be matched (a reliable subscription never hears a
            # best-effort camera), so wait for the next discovery round.
            return
        try:
            msg_type = message_class(type_name)
            self.writer.add_topic(topic, type_name, offers)
        except (BagError, ValueError) as err:
            self._warn_once(topic, f'{topic}: not recorded: {err}')
            return
        qos = qos_to_rclpy(adapt_to_offers(offers, self.config.queue_depth))
        self._recorded[topic] = self.create_subscription(
            msg_type, topic, lambda data, t=topic: self._on_message(t, data), qos, raw=True)
        self.get_logger().info(f'recording {topic} [{type_name}]')

    def _on_message(self, topic: str, data: bytes) -> None:
        stamp_ns = self.get_clock().now().nanoseconds
        with self._lock:
            if self._sim_time and stamp_ns == 0:
                # No /clock yet: hold (bounded) and stamp with the first sim time seen.
                if len(self._held) < MAX_HELD:
                    self._held.append((topic, data))
                return
            held, self._held = self._held, []
            try:
                for held_topic, held_data in held:
                    self.writer.write(held_topic, stamp_ns, held_data)
                self.writer.write(topic, stamp_ns, data)
            except BagError:
                return  # the bag was closed during shutdown; later messages are not recorded
            long_enough = (self.done is not None and not self._finishing
                           and self.writer.metadata().duration_ns >= self._max_duration_ns)
            self._finishing = self._finishing or long_enough
        if long_enough:
            self._finish()

    def _finish(self) -> None:
        """The bag spans ``max_duration_s``: close it and let the process end."""
        metadata = self.close_bag()
        if metadata is not None:
            self.get_logger().info(f'recorded {metadata.duration_ns * 1e-9:.3f} s, '
                                   f'{metadata.message_count} messages: done')
        if self.done is not None:
            self.done.set_result(EXIT_OK)

    def _log_status(self) -> None:
        count = sum(t.message_count for t in self.writer.topics())
        if count != self._logged_count:
            self._logged_count = count
            self.get_logger().info(f'recorded {count} messages')

    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().warning(text)

    def close_bag(self) -> BagMetadata | None:
        """Finish the bag (idempotent); returns its metadata.

        A second Ctrl-C or SIGTERM while the bag is being finished waits until it is done.
        """
        with self._lock, signals_deferred():
            if self._held:
                self.get_logger().warning(
                    f'{len(self._held)} messages arrived before any /clock and are not '
                    'recorded (no sim time to stamp them with; record with --wall-time?)')
                self._held = []
            return self.writer.close()

    def destroy_node(self) -> None:
        self.close_bag()
        super().destroy_node()
