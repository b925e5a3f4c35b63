"""Hold a ROS_DOMAIN_ID that no other test or benchmark on this machine uses right now.

An id is held through an exclusive lock file for as long as the caller runs, so two pytest runs
(a developer's and CI's) and a benchmark never share a domain.
"""

from __future__ import annotations

import fcntl
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

LOCK_DIR = Path(tempfile.gettempdir()) / 'raapwaste-ros-domains'
# Fast DDS maps a domain id to UDP ports; ids 1..101 stay below the port range's end.
DOMAIN_IDS = range(1, 102)


@contextmanager
def hold_domain(candidates: Iterable[int] = DOMAIN_IDS) -> Iterator[int]:
    """The first of ``candidates`` whose lock is free, held until the block ends."""
    LOCK_DIR.mkdir(exist_ok=True)
    for domain in candidates:
        handle: IO[str] = open(LOCK_DIR / f'{domain}.lock', 'w')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        try:
            yield domain
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)
            handle.close()
        return
    raise RuntimeError('no free ROS_DOMAIN_ID')
