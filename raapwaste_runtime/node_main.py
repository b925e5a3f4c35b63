"""The one canonical ``main()`` of every RaapWaste node process.

``run_node`` owns ``rclpy.init`` / spin / ``try_shutdown`` (in ``try/finally``, the Jazzy way),
keeps DDS discovery on the local host unless the caller chose otherwise, turns a refused
configuration into a one-line error and exit code 2 instead of a traceback, and exits 0 on
Ctrl-C or an external shutdown.
"""

from __future__ import annotations

import inspect
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, MutableMapping, Sequence
from typing import TYPE_CHECKING

from raapwaste_runtime.paths import CONFIG_DIR

if TYPE_CHECKING:
    from rclpy.node import Node

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_CONFIG = 2


class ConfigurationError(ValueError):
    """A node's parameters were refused at start-up; the message names the parameter."""


DDS_PROFILE = CONFIG_DIR / 'fastdds.xml'


def default_discovery_env(env: MutableMapping[str, str] = os.environ) -> None:
    """Keep discovery on this host and use the project's DDS profile, unless the user chose.

    The profile (``config/fastdds.xml``) lets a camera frame through shared memory (the
    default segment is smaller than one 640x480 frame, and frames over UDP got lost).
    """
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    if DDS_PROFILE.exists():
        env.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(DDS_PROFILE))


def node_help(make_node: Callable[[], Node]) -> str:
    """The node's interface contract (its docstring) and how to pass ROS arguments."""
    doc = inspect.getdoc(make_node) or ''
    module_doc = inspect.getdoc(sys.modules.get(getattr(make_node, '__module__', ''), None))
    text = doc if len(doc) > len(module_doc or '') else (module_doc or doc)
    return (f'{text}\n\nusage: <executable> [--ros-args -p name:=value '
            '--params-file file.yaml -r from:=to ...]')


SPIN_PERIOD_S = 0.1
"""Longest a stop request (SIGINT, SIGTERM) waits for the spin loop to notice it, wall s."""
CALLBACK_DRAIN_S = 2.0
"""Longest the shutdown waits for callbacks already running, wall s."""


def run_node(make_node: Callable[[], Node], args: Sequence[str] | None = None,
             threads: int = 2) -> int:
    """Initialise rclpy, build the node, spin it until shutdown; return the exit code.

    A node that ends by itself (a trial runner, a player) has a ``done`` attribute, an
    ``rclpy.task.Future``: spinning stops when it completes, and an int result is the exit code.

    SIGINT and SIGTERM stop the spin loop; then the node's ``prepare_shutdown()`` (if it has
    one) ends its long-running callbacks, the callbacks under way finish, the node is destroyed,
    and only then is the context shut down. rclpy's own handlers shut the context down first,
    under callbacks still running: they then fail on the invalid context and say so in the
    log at the end of every run.
    """
    argv = list(args) if args is not None else sys.argv
    own = argv[1:argv.index('--ros-args')] if '--ros-args' in argv else argv[1:]
    if '-h' in own or '--help' in own:
        print(node_help(make_node))
        return EXIT_OK
    default_discovery_env()
    import rclpy
    from rclpy.exceptions import InvalidParameterValueException, ParameterException
    from rclpy.executors import (
        ExternalShutdownException,
        MultiThreadedExecutor,
        SingleThreadedExecutor,
    )
    from rclpy.signals import SignalHandlerOptions

    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda _signum, _frame: stop.set())
                for sig in (signal.SIGINT, signal.SIGTERM)}
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    executor = None
    try:
        try:
            node = make_node()
        except (ConfigurationError, InvalidParameterValueException, ParameterException) as err:
            print(f'error: bad configuration: {err}', file=sys.stderr)
            return EXIT_BAD_CONFIG
        executor = SingleThreadedExecutor() if threads <= 1 else \
            MultiThreadedExecutor(num_threads=threads)
        executor.add_node(node)
        done = getattr(node, 'done', None)
        if done is not None:
            done.add_done_callback(lambda _f: executor.wake())  # no SPIN_PERIOD_S wait
        while not stop.is_set() and rclpy.ok() and (done is None or not done.done()):
            executor.spin_once(timeout_sec=SPIN_PERIOD_S)
        if done is not None and done.done():
            result = done.result()
            return int(result) if isinstance(result, int) else EXIT_OK
    except ExternalShutdownException:
        pass
    finally:
        try:
            prepare = getattr(node, 'prepare_shutdown', None)
            if prepare is not None:
                prepare()
            if executor is not None:
                _drain_callbacks(executor)  # before shutdown(): it destroys what they signal
                executor.shutdown(timeout_sec=0.0)
        finally:
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
            for sig, handler in previous.items():
                signal.signal(sig, handler)
    return EXIT_OK


def _drain_callbacks(executor: object) -> None:
    """Wait (at most ``CALLBACK_DRAIN_S``) for the callbacks a MultiThreadedExecutor has handed
    to its threads. Its ``shutdown()`` does not wait for them in Jazzy's rclpy (it tests the flag
    it has just set) and destroys the guard condition each of them triggers when it ends."""
    deadline = time.monotonic() + CALLBACK_DRAIN_S
    for future in list(getattr(executor, '_futures', ())):
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.01)
