"""Checks every trial test makes of its report."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from raapwaste_sim.metrics import Fate

BUCKETS = tuple(fate.value for fate in Fate)
"""Where a spawned piece ended: each in exactly one (``raapwaste_sim.metrics.Fate``)."""


def assert_every_piece_accounted(report: Mapping[str, Any], clean: bool = True) -> None:
    """spawned = the sum of the terminal buckets, overall and per material; ``clean``: nothing
    was rejected either (a trial of the sim alone tells one consistent story)."""
    for name, counts in (('all', report['counts']), *report['by_material'].items()):
        buckets = {bucket: counts[bucket] for bucket in BUCKETS}
        assert counts['spawned'] == sum(buckets.values()), (name, counts['spawned'], buckets)
    if clean:
        assert report['rejected'] == {}, report['rejected']
