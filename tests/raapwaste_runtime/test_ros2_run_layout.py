"""Each Python package is laid out as `ros2 run` expects, resolved as ros2run does."""

from __future__ import annotations

import os
import subprocess
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def scripts_by_package() -> dict[str, list[str]]:
    scripts = tomllib.loads((REPO / 'pyproject.toml').read_text())['project']['scripts']
    out: dict[str, list[str]] = {}
    for exe, target in scripts.items():
        out.setdefault(target.split('.')[0], []).append(exe)
    return out


def test_every_python_package_has_a_package_xml() -> None:
    packages = [p.name for p in REPO.glob('raapwaste_*') if (p / '__init__.py').exists()]
    assert packages
    for package in packages:
        assert (REPO / package / 'package.xml').exists(), package


@pytest.mark.parametrize('package, executables', sorted(scripts_by_package().items()))
def test_executables_resolve_through_the_ament_index(package: str,
                                                     executables: list[str]) -> None:
    from ament_index_python.packages import get_package_prefix, get_package_share_directory

    assert os.environ.get('AMENT_PREFIX_PATH'), 'run the tests through ./raapwaste test'
    prefix = Path(get_package_prefix(package))
    assert (Path(get_package_share_directory(package)) / 'package.xml').exists()
    for exe in executables:
        # ros2run looks for an executable file named exe in <prefix>/lib/<package>/.
        path = prefix / 'lib' / package / exe
        assert path.is_file() and os.access(path, os.X_OK), path
        done = subprocess.run([str(path), '--help'], capture_output=True, text=True,
                              timeout=60)
        assert done.returncode == 0, done.stderr
