"""The one canonical ``main()`` of every RaapWaste node process.

``run_node`` owns ``rclpy.init`` / spin / ``try_shutdown`` (in ``try/finally``, the Jazzy way),
keeps DDS discovery on the local host unless the caller chose otherwise, turns a refused
configuration into a one-line error and exit code 2 instead of a traceback, and exits 0 on
Ctrl-C or an external shutdown.
"""

from __future__ import annotations

import inspect
import os
import sys
from collections.abc import Callable, MutableMapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rclpy.node import Node

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_CONFIG = 2


class ConfigurationError(ValueError):
    """A node's parameters were refused at start-up; the message names the parameter."""


DDS_PROFILE = Path(__file__).resolve().parent.parent / 'config' / 'fastdds.xml'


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


def run_node(make_node: Callable[[], Node], args: Sequence[str] | None = None,
             threads: int = 2) -> int:
    """Initialise rclpy, build the node, spin it until shutdown; return the exit code.

    A node that ends by itself (a trial runner, a player) has a ``done`` attribute, an
    ``rclpy.task.Future``: spinning stops when it completes, and an int result is the exit code.
    """
    argv = list(args) if args is not None else sys.argv
    own = argv[1:argv.index('--ros-args')] if '--ros-args' in argv else argv[1:]
    if '-h' in own or '--help' in own:
        print(node_help(make_node))
        return EXIT_OK
    default_discovery_env()
    import rclpy
    from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
    from rclpy.exceptions import InvalidParameterValueException, ParameterException

    rclpy.init(args=argv)
    node = None
    try:
        try:
            node = make_node()
        except (ConfigurationError, InvalidParameterValueException, ParameterException) as err:
            print(f'error: bad configuration: {err}', file=sys.stderr)
            return EXIT_BAD_CONFIG
        executor = MultiThreadedExecutor(num_threads=threads)
        executor.add_node(node)
        done = getattr(node, 'done', None)
        if done is None:
            executor.spin()
        else:
            executor.spin_until_future_complete(done)
            result = done.result()
            return int(result) if isinstance(result, int) else EXIT_OK
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return EXIT_OK
