"""Fixtures of the raapwaste_sim tests (helpers live in sim_testing.py)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from sim_testing import GANTRY_URDF, make_world

from raapwaste_sim.world import SimWorld


@pytest.fixture
def gantry_urdf(tmp_path: Path) -> Path:
    path = tmp_path / 'test_gantry.urdf'
    path.write_text(GANTRY_URDF)
    return path


@pytest.fixture
def world(gantry_urdf: Path) -> Iterator[SimWorld]:
    w = make_world(gantry_urdf)
    w.setup()
    yield w
    w.close()
