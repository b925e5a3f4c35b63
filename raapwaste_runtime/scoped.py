"""Changes to the process for the length of a ``with`` block: environment variables, and where
file descriptor 1 (the C-level stdout, where pybullet prints) goes."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def environment(**values: str) -> Iterator[None]:
    """Set environment variables; restore (or remove) them afterwards."""
    saved = {name: os.environ.get(name) for name in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


@contextmanager
def stdout_fd_to(target_fd: int | None) -> Iterator[None]:
    """Point file descriptor 1 at ``target_fd`` (None: /dev/null), C-level prints included."""
    sys.stdout.flush()
    saved = os.dup(1)
    source = os.open(os.devnull, os.O_WRONLY) if target_fd is None else target_fd
    devnull = source if target_fd is None else None  # ours to close
    os.dup2(source, 1)
    try:
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        if devnull is not None:
            os.close(devnull)
