"""Reading and validating the YAML descriptions of robots, grippers and the cell.

The files are ROS parameter files (``/**: ros__parameters: <section>: ...``) so that a node can
load them as parameters too; the readers here also accept a bare mapping. Every bad value raises
:class:`RobotConfigError` naming the file, the dotted key and the allowed range.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from raapwaste_robots.model import FloatArray, RobotConfigError
from raapwaste_runtime.paths import CONFIG_DIR

DEFAULT_CONFIG_DIR = CONFIG_DIR
"""The repository's ``config/`` directory (robots in ``config/robots/``)."""


def read_parameters(path: Path, section: str) -> Section:
    """Read ``section`` of a ROS parameter file (or of a bare YAML mapping).

    Raises:
        RobotConfigError: the file is missing, not YAML, or has no such section.
    """
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as err:
        raise RobotConfigError(f'{path}: cannot read YAML: {err}') from err
    if not isinstance(data, Mapping):
        raise RobotConfigError(f'{path}: expected a mapping at the top level')
    for value in data.values():
        # Unwrap `node_name: ros__parameters: ...` (any node name, usually `/**`).
        if isinstance(value, Mapping) and 'ros__parameters' in value:
            data = value['ros__parameters']
            break
    if not isinstance(data, Mapping) or not isinstance(data.get(section), Mapping):
        raise RobotConfigError(f"{path}: missing section '{section}'")
    return Section(data[section], section, str(path))


class Section:
    """A validated view of one mapping of a config file."""

    def __init__(self, data: Mapping[str, Any], prefix: str, source: str) -> None:
        self._data = data
        self.prefix = prefix
        self.source = source

    def _where(self, key: str) -> str:
        return f"{self.source}: '{self.prefix}.{key}'"

    def has(self, key: str) -> bool:
        """True when ``key`` is present."""
        return key in self._data

    def keys(self) -> list[str]:
        """The keys of this mapping, in file order."""
        return [str(k) for k in self._data]

    def raw(self, key: str) -> Any:
        """The unvalidated value of ``key``."""
        if key not in self._data:
            raise RobotConfigError(f'{self._where(key)} is missing')
        return self._data[key]

    def section(self, key: str) -> Section:
        """The nested mapping ``key``."""
        value = self.raw(key)
        if not isinstance(value, Mapping):
            raise RobotConfigError(f'{self._where(key)} = {value!r}: must be a mapping')
        return Section(value, f'{self.prefix}.{key}', self.source)

    def string(self, key: str, default: str | None = None,
               allowed: tuple[str, ...] | None = None) -> str:
        """A string value, optionally one of ``allowed``."""
        if default is not None and key not in self._data:
            return default
        value = self.raw(key)
        if not isinstance(value, str) or not value:
            raise RobotConfigError(f'{self._where(key)} = {value!r}: must be a non-empty string')
        if allowed is not None and value not in allowed:
            raise RobotConfigError(f'{self._where(key)} = {value!r}: must be one of {allowed}')
        return value

    def real(self, key: str, low: float = -math.inf, high: float = math.inf,
             default: float | None = None) -> float:
        """A finite number in [low, high]."""
        if default is not None and key not in self._data:
            return default
        return self._check_real(key, self.raw(key), low, high)

    def _check_real(self, key: str, value: Any, low: float, high: float) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise RobotConfigError(
                f'{self._where(key)} = {value!r}: must be a number in [{low}, {high}]')
        number = float(value)
        if not math.isfinite(number) or not low <= number <= high:
            raise RobotConfigError(
                f'{self._where(key)} = {value!r}: must be a finite number in [{low}, {high}]')
        return number

    def reals(self, key: str, length: int, low: float = -math.inf, high: float = math.inf,
              default: tuple[float, ...] | None = None) -> FloatArray:
        """A list of ``length`` finite numbers, each in [low, high]."""
        if default is not None and key not in self._data:
            return np.array(default, dtype=float)
        value = self.raw(key)
        if not isinstance(value, (list, tuple)) or len(value) != length:
            raise RobotConfigError(
                f'{self._where(key)} = {value!r}: must be a list of {length} numbers '
                f'in [{low}, {high}]')
        return np.array([self._check_real(f'{key}[{i}]', v, low, high)
                         for i, v in enumerate(value)])

    def strings(self, key: str) -> tuple[str, ...]:
        """A non-empty list of non-empty strings."""
        value = self.raw(key)
        if (not isinstance(value, (list, tuple)) or not value
                or not all(isinstance(v, str) and v for v in value)):
            raise RobotConfigError(f'{self._where(key)} = {value!r}: must be a list of names')
        return tuple(value)
