"""Helpers for tests that talk over DDS: a private ROS_DOMAIN_ID each, node processes.

A domain id is held through an exclusive lock file for as long as the test runs, so tests of
two pytest runs on one machine (a developer's and CI's) never share a domain. A node a test
started never outlives the test's domain: whatever still runs when the domain is released is
stopped, and every node names the test process as its launcher, so it ends if pytest dies.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from raapwaste_runtime.domains import hold_domain
from raapwaste_runtime.node_main import LAUNCHER_PID_ENV
from raapwaste_runtime.scoped import environment

REPO = Path(__file__).resolve().parent.parent
DDS_PROFILE = REPO / 'config' / 'fastdds.xml'
# The benchmarks take ids from the top (101 down); tests pick at random from these.
DOMAIN_IDS = range(1, 101)
_RUNNING: list[NodeProcess] = []  # started and not yet stopped, across every test of this run


@contextmanager
def private_domain() -> Iterator[int]:
    """Hold a free ROS_DOMAIN_ID and set it (and localhost discovery) in os.environ."""
    candidates = list(DOMAIN_IDS)
    random.shuffle(candidates)
    with hold_domain(candidates) as domain, environment(
            ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
            FASTRTPS_DEFAULT_PROFILES_FILE=str(DDS_PROFILE)):
        try:
            yield domain
        finally:
            # A test that failed before its own stop() would leave its nodes on this domain,
            # and they would talk to the next test that draws it.
            for node in list(_RUNNING):
                node.stop()


def venv_bin(name: str) -> str:
    """Path of a console script of this venv (the interpreter running the tests)."""
    return str(Path(sys.executable).parent / name)


class NodeProcess:
    """A node in its own process, its output kept in a file for the failure message."""

    def __init__(self, cmd: Sequence[str], name: str, log_dir: Path,
                 env: dict[str, str] | None = None) -> None:
        self.name = name
        self.log_path = log_dir / f'{name}.log'
        self._log = open(self.log_path, 'w')
        self.proc = subprocess.Popen(
            list(cmd), stdout=self._log, stderr=subprocess.STDOUT, cwd=REPO,
            env={**os.environ, LAUNCHER_PID_ENV: str(os.getpid()), **(env or {})},
            start_new_session=True)
        _RUNNING.append(self)

    def output(self) -> str:
        self._log.flush()
        return self.log_path.read_text(errors='replace')

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, timeout_s: float = 10.0) -> int:
        """SIGINT, then SIGKILL after the deadline; returns the exit code."""
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
            try:
                self.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(timeout=timeout_s)
        self._log.close()
        if self in _RUNNING:
            _RUNNING.remove(self)
        return int(self.proc.returncode)


def wait_for(predicate: Any, timeout_s: float, period_s: float = 0.05) -> bool:
    """Poll ``predicate()`` until it is truthy or the deadline passes."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(period_s)
    return bool(predicate())


@contextmanager
def spinning(*nodes: Any, threads: int = 2) -> Iterator[None]:
    """In-process ``nodes`` spun by a multi-threaded executor in the background; destroyed
    after."""
    import threading

    from rclpy.executors import MultiThreadedExecutor

    executor = MultiThreadedExecutor(num_threads=threads)
    for node in nodes:
        executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        yield
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        thread.join(timeout=5.0)
