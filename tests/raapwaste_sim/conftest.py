"""Fixtures of the raapwaste_sim tests (helpers live in sim_testing.py)."""

from __future__ import annotations

from pathlib import Path
from typing import Iterator

import pytest

from raapwaste_sim.world import SimWorld
from sim_testing import GANTRY_URDF, make_world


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
