"""A node's pace report: the sim time its work has reached, for the sim's lock-step pacing.

Every node of the closed loop makes one :class:`PaceReporter`. It publishes
``/raapwaste/pace`` (std_msgs/Header: ``frame_id`` the node's name with its namespace,
``stamp`` the sim time reached) from a wall-clock timer in the node's own executor: when the
node is idle, its clock; inside :meth:`PaceReporter.busy` (the scheduler's planning), the time
the work began plus the CPU time the work's thread has used × ``sim_s_per_cpu_s``. CPU time,
not wall time: on a shared machine the planner waits for a core, and that wait is the
machine's, not the cell's (on a controller with a core of its own the two are the same). A
node whose executor is stuck in a callback sends nothing, and the sim waits for it
(``raapwaste_sim.pacing``).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

from raapwaste_runtime.diagnostic_names import qualified_name
from raapwaste_runtime.stamps import s_to_time

if TYPE_CHECKING:
    from rclpy.node import Node

PACE_TOPIC = '/raapwaste/pace'
REPORT_PERIOD_S = 0.01
"""Wall time between two reports: well under the sim's lag bound at any real-time factor the
graph keeps up with. Not on every ``/clock`` tick: a node hears the clock before the backlog of
its other messages, so reporting it at once let the sim run ahead of a loaded node's real
progress (the delta's executor then judged the next plan's motion a disturbance)."""


class PaceReporter:
    """Reports ``node``'s pace every ``REPORT_PERIOD_S`` of wall time.

    Args:
        node: The node (on sim time).
        sim_s_per_cpu_s: How much sim time a CPU second of :meth:`busy` work takes.
    """

    def __init__(self, node: Node, sim_s_per_cpu_s: float = 1.0) -> None:
        from rclpy.clock import Clock, ClockType
        from std_msgs.msg import Header

        self._node = node
        self._name = qualified_name(node.get_namespace(), node.get_name())
        self._scale = sim_s_per_cpu_s
        self._lock = threading.Lock()
        self._busy_since: tuple[float, int, float] | None = None  # (sim s, CPU clock, CPU s)
        self._header = Header
        self._publisher = node.create_publisher(Header, PACE_TOPIC, 10)
        node.create_timer(REPORT_PERIOD_S, self._report,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _now_s(self) -> float:
        return self._node.get_clock().now().nanoseconds * 1e-9

    def reached_s(self) -> float:
        """The sim time this node's work has reached."""
        with self._lock:
            busy = self._busy_since
        if busy is None:
            return self._now_s()
        start_s, cpu_clock, cpu0 = busy
        return start_s + (time.clock_gettime(cpu_clock) - cpu0) * self._scale

    @contextmanager
    def busy(self) -> Iterator[None]:
        """Work that takes sim time as it takes CPU time on this thread (× ``sim_s_per_cpu_s``)."""
        cpu_clock = time.pthread_getcpuclockid(threading.get_ident())
        with self._lock:
            self._busy_since = (self._now_s(), cpu_clock, time.clock_gettime(cpu_clock))
        try:
            yield
        finally:
            with self._lock:
                self._busy_since = None

    def _report(self) -> None:
        reached = self.reached_s()  # 0 before the first /clock: the sim may start
        self._publisher.publish(self._header(frame_id=self._name,
                                             stamp=s_to_time(max(reached, 0.0))))
