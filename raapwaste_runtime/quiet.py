"""Library noise kept out of the trial's log: C-level prints silenced at the file descriptors.

pybullet's C code prints to file descriptors 1 and 2 with C stdio, not through Python: its
build banner when imported, ``argv[0]=`` when a client connects, and a "No inertial data for
link" warning for each massless link of a URDF. Python's ``sys.stdout`` never sees them, so
only pointing the descriptors elsewhere silences them. C stdio buffers a pipe's output, so the
buffers are flushed before the descriptors are restored; else the text would surface later,
glued to a node's next log line.

``RAAPWASTE_VERBOSE=1`` in the environment (``--verbose`` sets it, and the launcher passes it
to every node) lets everything through.
"""

from __future__ import annotations

import ctypes
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager

VERBOSE_ENV = 'RAAPWASTE_VERBOSE'

_LIBC = ctypes.CDLL(None)


def verbose() -> bool:
    """Whether library output is wanted (``RAAPWASTE_VERBOSE`` set to 1)."""
    return os.environ.get(VERBOSE_ENV, '') == '1'


def _flush_all() -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (AttributeError, ValueError, OSError):  # closed or replaced by a test
            pass
    _LIBC.fflush(None)  # every C stdio stream


@contextmanager
def c_output_quieted(fds: tuple[int, ...] = (1, 2)) -> Iterator[None]:
    """Send what is written to ``fds`` inside the block to /dev/null (unless :func:`verbose`).

    Keep the block short: another thread's output to these descriptors is lost with it.
    """
    if verbose():
        yield
        return
    _flush_all()
    saved = [os.dup(fd) for fd in fds]
    devnull = os.open(os.devnull, os.O_WRONLY)
    for fd in fds:
        os.dup2(devnull, fd)
    os.close(devnull)
    try:
        yield
    finally:
        _flush_all()
        for fd, copy in zip(fds, saved):
            os.dup2(copy, fd)
            os.close(copy)
