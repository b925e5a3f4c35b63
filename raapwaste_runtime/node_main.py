"""The one canonical ``main()`` of every RaapWaste node process.

``run_node`` owns ``rclpy.init`` / spin / ``try_shutdown`` (in ``try/finally``, the Jazzy way),
keeps DDS discovery on the local host unless the caller chose otherwise, turns a refused
configuration into a one-line error and exit code 2 instead of a traceback, and exits 0 on
Ctrl-C or an external shutdown.

Two departures from a bare ``rclpy.spin``, each for a user's sake:

- ``-p name:=value`` wins over ``--params-file``, wherever it stands among the ROS arguments
  (ROS 2 itself lets the later one win, so ``-p`` before a file was silently ignored).
- A node started by the launcher ends when the launcher dies, even by ``kill -9``: the
  launcher names itself in ``RAAPWASTE_LAUNCHER_PID``, and the node asks the kernel for a
  SIGTERM when its parent dies (Linux ``PR_SET_PDEATHSIG``) and checks its parent every spin.
"""

from __future__ import annotations

import inspect
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Mapping, MutableMapping, Sequence
from typing import TYPE_CHECKING, Any

from raapwaste_runtime.paths import CONFIG_DIR

if TYPE_CHECKING:
    from rclpy.node import Node

LAUNCHER_PID_ENV = 'RAAPWASTE_LAUNCHER_PID'
"""The environment variable in which the launcher names its pid to the nodes it starts."""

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


def parameters_last(argv: Sequence[str]) -> list[str]:
    """``argv`` with every ``-p``/``--param`` of its ROS arguments moved after the rest.

    rcl applies parameter sources in their order on the command line, the later winning; a
    value given with ``-p`` is meant to override the files, wherever the user typed it.
    """
    out: list[str] = []
    params: list[str] = []
    in_ros = False
    items = list(argv)
    i = 0
    while i < len(items):
        item = items[i]
        if item == '--ros-args':
            in_ros = True
        elif item == '--':
            in_ros = False
        elif in_ros and item in ('-p', '--param') and i + 1 < len(items):
            params += [item, items[i + 1]]
            i += 2
            continue
        out.append(item)
        i += 1
    if not params:
        return out
    last = len(out) - 1 - out[::-1].index('--ros-args')  # the last section gets them
    end = out.index('--', last) if '--' in out[last:] else len(out)
    return out[:end] + params + out[end:]


def watch_launcher(env: Mapping[str, str] = os.environ) -> int | None:
    """End this process with SIGTERM when the launcher named in the environment dies.

    Returns:
        The launcher's pid, to check against ``os.getppid()``, or None when no launcher
        started this process. If it is already gone, SIGTERM is raised at once.
    """
    try:
        launcher = int(env.get(LAUNCHER_PID_ENV, ''))
    except ValueError:
        return None
    if os.getppid() != launcher:
        return None  # started by something else (a shell under the launcher, a test)
    if sys.platform.startswith('linux'):
        import ctypes

        pr_set_pdeathsig = 1
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(pr_set_pdeathsig, signal.SIGTERM, 0, 0, 0)
    if os.getppid() != launcher:  # it died before the request took effect
        os.kill(os.getpid(), signal.SIGTERM)
    return launcher


ACTION_RESULT_TIMEOUT_S = 60.0
"""How long an action server keeps a finished goal's result for a client to fetch, wall s.

rclpy's default (900 s) keeps every result of a trial's thousands of goals (about 50 kB a
plan in the executor); a client asks for its result as soon as the goal is accepted, so a
minute is ample."""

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
    argv = parameters_last(argv)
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
    launcher = watch_launcher()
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
            if launcher is not None and os.getppid() != launcher:
                print('the launcher is gone: shutting down', file=sys.stderr)
                break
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
                _run_pending_tasks(executor)
                _drain_callbacks(executor)  # before shutdown(): it destroys what they signal
                executor.shutdown(timeout_sec=0.0)
        finally:
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
            for sig, handler in previous.items():
                signal.signal(sig, handler)
    return EXIT_OK


def _run_pending_tasks(executor: Any) -> None:
    """Give the tasks created but not yet run (an action goal accepted just before the stop)
    their turn, at most ``CALLBACK_DRAIN_S``: destroyed unrun, each would leave "coroutine ...
    was never awaited" in the log. Once stopping, they end at once."""
    deadline = time.monotonic() + CALLBACK_DRAIN_S
    # A context shut down already (by the node, or an external shutdown) cannot spin: its
    # tasks are lost with it, and spinning would raise instead of ending the node cleanly.
    while executor.context.ok() and time.monotonic() < deadline and any(
            not task.done() for task, *_ in list(getattr(executor, '_tasks', ()))):
        executor.spin_once(timeout_sec=0.01)


def _drain_callbacks(executor: object) -> None:
    """Wait (at most ``CALLBACK_DRAIN_S``) for the callbacks a MultiThreadedExecutor has handed
    to its threads. Its ``shutdown()`` does not wait for them in Jazzy's rclpy (it tests the flag
    it has just set) and destroys the guard condition each of them triggers when it ends."""
    deadline = time.monotonic() + CALLBACK_DRAIN_S
    for future in list(getattr(executor, '_futures', ())):
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.01)
