"""Run a launch description: one process a node, prefixed coloured logs, clean shutdown.

The launch ends when
- Ctrl-C (SIGINT) or SIGTERM arrives: every node gets SIGINT, then SIGTERM and SIGKILL after
  deadlines; exit code ``EXIT_INTERRUPTED``;
- a required node dies: the others are shut down; ``EXIT_REQUIRED_NODE_DIED``;
- a node marked ``ends_launch`` exits with 0 (e.g. the trial is over): ``EXIT_OK``, or its own
  non-zero code passed on; killed by a signal, it counts as a required node that died;
- every node has exited by itself: ``EXIT_OK`` if all exited with 0, else ``EXIT_NODE_FAILED``.
A node marked ``respawn`` is restarted after ``respawn_delay_s``, at most ``max_respawns``
times.

The nodes end with the launcher however it ends, ``kill -9`` included: each is told the
launcher's pid (``raapwaste_runtime.node_main.watch_launcher``). The merged parameter files live
in a temporary folder named with the launcher's pid; it is removed when the launch ends, and a
folder whose launcher is gone is removed by the next launch.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path
from typing import IO

from raapwaste_launch.description import LaunchDescription, NodeSpec
from raapwaste_runtime.node_main import LAUNCHER_PID_ENV, default_discovery_env
from raapwaste_runtime.quiet import verbose

COLOURS = ('\033[36m', '\033[32m', '\033[33m', '\033[35m', '\033[34m', '\033[91m', '\033[96m',
           '\033[92m')
RESET = '\033[0m'
LOG_FORMAT = '[{severity}] {message}'
"""rcutils' line format for the nodes (with ``--verbose``: rcutils' own, with stamps)."""


class LaunchExit(IntEnum):
    """Exit codes of ``raapwaste launch`` (and of ``raapwaste run``)."""

    OK = 0
    """Every node finished cleanly, or the node that ends the launch exited with 0."""
    NODE_FAILED = 1
    """A node that is not required exited with an error and nothing else ended the launch."""
    BAD_DESCRIPTION = 2
    """The launch description was refused before any node started."""
    REQUIRED_NODE_DIED = 3
    """A required node exited (or could not start); the rest were shut down."""
    NOT_VALID = 4
    """(``raapwaste run``) The trial ran, but the graph did not keep pace: not valid."""
    CELL_CONTACT = 5
    """(``raapwaste run`` and ``headless``) The trial ran, but the robot touched the cell: it
    failed."""
    INTERRUPTED = 130
    """Ctrl-C or SIGTERM."""


PARAMS_DIR_PREFIX = 'raapwaste-launch-'
"""Prefix of the launcher's temporary folders: ``<prefix><launcher pid>-<random>``."""


def remove_orphaned_params_dirs(root: Path | None = None) -> list[Path]:
    """Remove the temporary folders of launchers that are no longer running; return them."""
    removed = []
    for path in Path(root or tempfile.gettempdir()).glob(f'{PARAMS_DIR_PREFIX}*'):
        pid = path.name[len(PARAMS_DIR_PREFIX):].split('-', 1)[0]
        if pid.isdigit() and not _running(int(pid)):
            shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
    return removed


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's
    return True


@dataclass
class _Running:
    spec: NodeSpec
    proc: subprocess.Popen[bytes]
    respawns: int = 0
    exit_code: int | None = None


def executable_path(name: str) -> str:
    """A console script of this interpreter's environment, else whatever PATH finds."""
    local = Path(sys.executable).parent / name
    return str(local) if local.exists() else name


class Launcher:
    """Starts and watches the processes of one launch description.

    Args:
        description: what to run.
        out: where the prefixed log lines go (stdout by default).
        colour: colour the prefixes (default: when ``out`` is a terminal).
        env: extra environment for every node.
        shutdown_timeout_s: how long a node may take to stop after SIGINT before SIGTERM,
            and again before SIGKILL.
    """

    def __init__(self, description: LaunchDescription, out: IO[str] | None = None,
                 colour: bool | None = None, env: dict[str, str] | None = None,
                 shutdown_timeout_s: float = 10.0) -> None:
        self.description = description
        self._out = out or sys.stdout
        self._colour = self._out.isatty() if colour is None else colour
        self._env = {**os.environ, 'PYTHONUNBUFFERED': '1', **(env or {}),
                     LAUNCHER_PID_ENV: str(os.getpid())}
        default_discovery_env(self._env)
        if not verbose():
            # The launcher's prefix names the node: a line needs only its level and text.
            self._env.setdefault('RCUTILS_CONSOLE_OUTPUT_FORMAT', LOG_FORMAT)
        self._shutdown_timeout_s = shutdown_timeout_s
        self._running: dict[str, _Running] = {}
        self._params_dir = Path()  # made by run
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._width = max(len(n.qualified_name) for n in description.nodes)
        self.line_hook: Callable[[str, str], bool] | None = None
        """Sees each node's line first; returns True when it took the line (not printed)."""

    # -- output -----------------------------------------------------------------------------
    def _prefix(self, name: str) -> str:
        names = [n.qualified_name for n in self.description.nodes]
        index = names.index(name) if name in names else 0
        text = f'[{name:<{self._width}}]'
        return f'{COLOURS[index % len(COLOURS)]}{text}{RESET}' if self._colour else text

    def say(self, name: str, line: str) -> None:
        with self._lock:
            self._out.write(f'{self._prefix(name)} {line}\n')
            self._out.flush()

    def _pump(self, name: str, stream: IO[bytes]) -> None:
        for raw in iter(stream.readline, b''):
            line = raw.decode(errors='replace').rstrip('\n')
            if self.line_hook is not None and self.line_hook(name, line):
                continue
            self.say(name, line)
        stream.close()

    # -- processes --------------------------------------------------------------------------
    def _start(self, spec: NodeSpec, respawns: int = 0) -> None:
        try:
            cmd = [executable_path(spec.executable)] + spec.ros_args(self._params_dir)
            proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                    env=self._env, start_new_session=True)
        except (OSError, ValueError) as err:
            self.say(spec.qualified_name, f'cannot start {spec.executable}: {err}')
            raise
        name = spec.qualified_name
        self._running[name] = _Running(spec, proc, respawns)
        threading.Thread(target=self._pump, args=(name, proc.stdout), daemon=True).start()
        self.say(name, f'started (pid {proc.pid})')

    def _signal_all(self, sig: int) -> None:
        for running in self._running.values():
            if running.proc.poll() is None:
                try:
                    os.killpg(running.proc.pid, sig)
                except ProcessLookupError:
                    pass

    def _wait_all(self, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if all(r.proc.poll() is not None for r in self._running.values()):
                return True
            time.sleep(0.05)
        return all(r.proc.poll() is not None for r in self._running.values())

    def shutdown(self) -> None:
        """SIGINT every node; SIGTERM, then SIGKILL the ones that do not stop in time."""
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            self._signal_all(sig)
            if self._wait_all(self._shutdown_timeout_s):
                break
            names = [n for n, r in self._running.items() if r.proc.poll() is None]
            self.say('launch', f'still running after {sig.name}: {", ".join(names)}')

    def kill(self, namespace: str) -> list[str]:
        """Kill every node in ``namespace`` (``robot1``) at once, as a fault would (a robot of
        a line whose stack dies); the names killed. They are not respawned."""
        killed = []
        for name, running in list(self._running.items()):
            if name.startswith(namespace.strip('/') + '/') and running.proc.poll() is None:
                running.respawns = running.spec.max_respawns
                try:
                    os.killpg(running.proc.pid, signal.SIGKILL)
                except ProcessLookupError:
                    continue
                killed.append(name)
        self.say('launch', f'killed {", ".join(killed) or "nothing"} (a failure injected)')
        return killed

    def request_stop(self) -> None:
        """Ask ``run`` to shut everything down (thread- and signal-safe)."""
        self._stop.set()

    def run(self, poll_s: float = 0.1) -> LaunchExit | int:
        """Start every node, watch them, and return the launch's exit code."""
        previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
        in_main = threading.current_thread() is threading.main_thread()
        if in_main:
            for sig in previous:
                signal.signal(sig, lambda *_: self._stop.set())
        remove_orphaned_params_dirs()
        self._params_dir = Path(tempfile.mkdtemp(prefix=f'{PARAMS_DIR_PREFIX}{os.getpid()}-'))
        try:
            for spec in self.description.nodes:
                try:
                    self._start(spec)
                except (OSError, ValueError):
                    self.shutdown()
                    return LaunchExit.REQUIRED_NODE_DIED if spec.required else (
                        LaunchExit.NODE_FAILED)
            return self._watch(poll_s)
        finally:
            shutil.rmtree(self._params_dir, ignore_errors=True)
            if in_main:
                for sig, handler in previous.items():
                    signal.signal(sig, handler)

    def _watch(self, poll_s: float) -> LaunchExit | int:
        failed = False
        while not self._stop.wait(poll_s):
            for name, running in list(self._running.items()):
                code = running.proc.poll()
                if code is None or running.exit_code is not None:
                    continue
                running.exit_code = code
                spec = running.spec
                self.say(name, f'exited with code {code}' if code >= 0 else
                         f'killed by {signal.Signals(-code).name}')
                if spec.ends_launch and code >= 0:
                    self.say('launch', f'{name} ended the launch; shutting down the rest')
                    self.shutdown()
                    return LaunchExit.OK if code == 0 else code
                if spec.required or spec.ends_launch:
                    self.say('launch', f'required node {name} died (code {code}); '
                                       'shutting down the graph')
                    self.shutdown()
                    return LaunchExit.REQUIRED_NODE_DIED
                if spec.respawn and running.respawns < spec.max_respawns:
                    self.say('launch', f'respawning {name} in {spec.respawn_delay_s:g} s '
                                       f'({running.respawns + 1}/{spec.max_respawns})')
                    if self._stop.wait(spec.respawn_delay_s):
                        break
                    self._start(spec, running.respawns + 1)
                    continue
                failed = failed or code != 0
            if all(r.exit_code is not None for r in self._running.values()):
                return LaunchExit.NODE_FAILED if failed else LaunchExit.OK
        self.say('launch', 'interrupted: shutting down')
        self.shutdown()
        return LaunchExit.INTERRUPTED

    def exit_codes(self) -> dict[str, int | None]:
        return {n: r.proc.poll() for n, r in self._running.items()}
