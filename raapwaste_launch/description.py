"""Launch descriptions: which nodes, with which parameter files, overrides and remaps.

A description is YAML (see ``config/launch/*.yaml``)::

    name: sorting_trial
    settings:                 # named values; ``${name}`` in any string below is replaced
      robot: ur5e
      cell: ${robot}          # a setting may name another (after the overrides)
    nodes:
      - name: scheduler       # node name (also the log prefix)
        executable: raapwaste-scheduler
        params_files: [config/scheduler.yaml]
        parameters: {robot: '${robot}'}
        remaps: {/raapwaste/grasps: /grasps}
        required: true        # when it dies, the whole graph is shut down
        respawn: false        # restart it when it dies (required nodes are never respawned)
        ends_launch: false    # when it exits with 0, the launch is over (e.g. a trial runner)
        only_if: {detector: perception}   # started only when these settings have these values
        paced: true           # the sim waits for it (lock-step): it is in ${paced_nodes}
        per_robot: true       # one copy per robot of a line (below)
        required_in_line: false  # a per-robot copy in a line is required only with this
    line:                     # a line of robots along one belt (optional)
      robots: robot           # the setting that names them, joined by commas, upstream first
      per_robot: [cell]       # settings that may give one value per robot the same way
      spacing_m: ${station_spacing_m}  # how far downstream of the one before each stands

``${paced_nodes}`` is a setting of its own: the names of the nodes started that are ``paced``
(qualified by their namespace: ``robot1/raapwaste_scheduler``).

In a line of N > 1 robots, a ``per_robot`` node is started N times, copy k in the namespace
``/robot<k>`` (k = 1 upstream), the settings ``robots`` names and ``per_robot`` lists bound
to robot k's value, and settings of its own: ``${line_robot_id}`` k (0 for a robot alone),
``${line_robots}`` N, ``${station_offset_m}`` (k - 1) x ``spacing_m``,
``${line_downstream_m}`` (N - k) x ``spacing_m`` (the line after it) and ``${namespace}``.
A copy is not ``required`` unless ``required_in_line``: one robot's death does not end the
line. The other nodes (one sim, one metrics) get the joined values. A line of one is the
description as if it had no ``line``.

Pure code: no rclpy, no processes.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from raapwaste_robots.line import line_members, station_name, station_values
from raapwaste_runtime.diagnostic_names import qualified_name

_SUBSTITUTION = re.compile(r'\$\{([A-Za-z_][A-Za-z0-9_]*)\}')
_NODE_KEYS = {'name', 'executable', 'params_files', 'parameters', 'remaps', 'required',
              'respawn', 'respawn_delay_s', 'max_respawns', 'ends_launch', 'args', 'only_if',
              'paced', 'per_robot', 'required_in_line'}
_LINE_KEYS = {'robots', 'per_robot', 'spacing_m'}


class LaunchDescriptionError(ValueError):
    """The description is malformed; the message names the file and the key."""


@dataclass(frozen=True)
class NodeSpec:
    """One node process of a launch description."""

    name: str
    executable: str
    namespace: str = ''
    """'' (the root) or ``/robot<k>`` for a robot's copy in a line."""
    params_files: tuple[Path, ...] = ()
    parameters: Mapping[str, Any] = field(default_factory=dict)
    remaps: Mapping[str, str] = field(default_factory=dict)
    args: tuple[str, ...] = ()
    required: bool = True
    respawn: bool = False
    respawn_delay_s: float = 1.0
    max_respawns: int = 3
    ends_launch: bool = False

    @property
    def qualified_name(self) -> str:
        """The node's name with its namespace (``robot1/raapwaste_scheduler``): unique in a
        description, the launcher's name for it, and what it reports its pace as."""
        return qualified_name(self.namespace, self.name)

    def merged_parameters(self) -> dict[str, Any]:
        """This node's parameters: its files' ``/**`` and own sections in order, then overrides.

        One merged file is what the node gets, because rclpy does not let a ``-p`` value on the
        command line reliably beat the same parameter in a ``--params-file``.
        """
        merged: dict[str, Any] = {}
        for path in self.params_files:
            try:
                content = yaml.safe_load(path.read_text()) or {}
            except (OSError, yaml.YAMLError) as err:
                raise LaunchDescriptionError(
                    f'node {self.name}: cannot read {path}: {err}') from err
            if not isinstance(content, dict):
                raise LaunchDescriptionError(f'node {self.name}: {path} is not a parameter file')
            for section in ('/**', self.name, '/' + self.name):
                params = (content.get(section) or {}).get('ros__parameters') or {}
                merged.update(params)
        merged.update(self.parameters)
        return merged

    def ros_args(self, params_dir: Path | None = None) -> list[str]:
        """The node's command-line arguments in rclpy's ``--ros-args`` syntax.

        With ``params_dir`` the merged parameters go to ``<params_dir>/<name>.yaml`` and only
        that file is passed; without it, the files and ``-p`` overrides are passed as given.
        """
        out = list(self.args) + ['--ros-args', '-r', f'__node:={self.name}']
        if self.namespace:
            out += ['-r', f'__ns:={self.namespace}']
        if params_dir is not None:
            path = params_dir / f'{self.qualified_name.replace("/", ".")}.yaml'
            # '/**': a node's name alone does not match it in a namespace; the file is its own
            path.write_text(yaml.safe_dump({'/**': {'ros__parameters':
                                                    self.merged_parameters()}}))
            out += ['--params-file', str(path)]
        else:
            for file in self.params_files:
                out += ['--params-file', str(file)]
            for key, value in self.parameters.items():
                out += ['-p', f'{key}:={format_value(value)}']
        for source, target in self.remaps.items():
            out += ['-r', f'{source}:={target}']
        return out


@dataclass(frozen=True)
class LaunchDescription:
    name: str
    nodes: tuple[NodeSpec, ...]
    settings: Mapping[str, Any] = field(default_factory=dict)


def format_value(value: Any) -> str:
    """A parameter value as ``-p name:=value`` wants it (YAML syntax)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(format_value(v) for v in value) + ']'
    return str(value)


def _substitute(value: Any, settings: Mapping[str, Any], where: str) -> Any:
    if isinstance(value, str):
        whole = _SUBSTITUTION.fullmatch(value)
        if whole:  # keep the setting's own type (a number stays a number)
            return _setting(whole.group(1), settings, where)
        return _SUBSTITUTION.sub(lambda m: str(_setting(m.group(1), settings, where)), value)
    if isinstance(value, list):
        return [_substitute(v, settings, where) for v in value]
    if isinstance(value, dict):
        return {k: _substitute(v, settings, where) for k, v in value.items()}
    return value


def _setting(name: str, settings: Mapping[str, Any], where: str) -> Any:
    if name not in settings:
        raise LaunchDescriptionError(
            f'{where}: ${{{name}}} is not a setting; settings: {", ".join(sorted(settings))}')
    return settings[name]


def _node(raw: Any, index: int, base: Path, settings: Mapping[str, Any],
          source: str, in_line: bool = False) -> NodeSpec:
    where = f'{source}: nodes[{index}]'
    if not isinstance(raw, dict):
        raise LaunchDescriptionError(f'{where}: expected a mapping, got {raw!r}')
    unknown = set(raw) - _NODE_KEYS
    if unknown:
        raise LaunchDescriptionError(f'{where}: unknown keys {sorted(unknown)}; '
                                     f'allowed: {sorted(_NODE_KEYS)}')
    for key in ('name', 'executable'):
        if not isinstance(raw.get(key), str) or not raw[key]:
            raise LaunchDescriptionError(f'{where}.{key}: a non-empty string is required')
    raw = _substitute(raw, settings, where)
    files = tuple(base / p for p in raw.get('params_files', []))
    for path in files:
        if not path.is_file():
            raise LaunchDescriptionError(f'{where}.params_files: {path} does not exist')
    delay = float(raw.get('respawn_delay_s', 1.0))
    if delay < 0:
        raise LaunchDescriptionError(f'{where}.respawn_delay_s: must be >= 0, got {delay}')
    required = bool(raw.get('required_in_line', False)) if in_line else bool(
        raw.get('required', True))
    return NodeSpec(
        name=raw['name'], executable=raw['executable'],
        namespace=str(settings.get('namespace', '')) if in_line else '', params_files=files,
        parameters=dict(raw.get('parameters') or {}), remaps=dict(raw.get('remaps') or {}),
        args=tuple(str(a) for a in raw.get('args', [])), required=required,
        respawn=bool(raw.get('respawn', False)), respawn_delay_s=delay,
        max_respawns=int(raw.get('max_respawns', 3)),
        ends_launch=bool(raw.get('ends_launch', False)))


def _included(raw: Any, index: int, settings: Mapping[str, Any], source: str) -> bool:
    condition = raw.get('only_if') if isinstance(raw, dict) else None
    if condition is None:
        return True
    if not isinstance(condition, dict):
        raise LaunchDescriptionError(f'{source}: nodes[{index}].only_if: expected a mapping '
                                     'of setting names to values')
    for name, value in condition.items():
        if _setting(name, settings, f'{source}: nodes[{index}].only_if') != value:
            return False
    return True


def load_description(path: Path, overrides: Mapping[str, Any] | None = None,
                     base: Path | None = None) -> LaunchDescription:
    """Read a launch description; ``overrides`` replace its settings before substitution.

    Relative ``params_files`` are resolved against ``base`` (the repository root by default:
    the folder above ``config/``).
    """
    try:
        raw = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as err:
        raise LaunchDescriptionError(f'{path}: cannot read: {err}') from err
    if not isinstance(raw, dict) or not isinstance(raw.get('nodes'), list) or not raw['nodes']:
        raise LaunchDescriptionError(f'{path}: a mapping with a non-empty "nodes" list is needed')
    settings = dict(raw.get('settings') or {})
    for key, value in (overrides or {}).items():
        if key not in settings:
            raise LaunchDescriptionError(
                f'{path}: no setting {key!r} to override; settings: {", ".join(sorted(settings))}')
        settings[key] = value
    # settings that name other settings (``cell: ${robot}``), once, after the overrides
    settings = {key: _substitute(value, settings, f'{path}: settings.{key}')
                for key, value in settings.items()}
    root = base if base is not None else path.resolve().parent.parent.parent
    robots = _line(raw.get('line'), settings, str(path))
    included = [(i, n) for i, n in enumerate(raw['nodes']) if _included(n, i, settings, str(path))]
    copies = [(i, n, robot) for i, n in included
              for robot in (robots if isinstance(n, dict) and n.get('per_robot') else [None])]
    settings['paced_nodes'] = [qualified_name(robot['namespace'] if robot else '', n['name'])
                               for _, n, robot in copies
                               if isinstance(n, dict) and n.get('paced') is True]
    nodes = tuple(_node(n, i, root, {**settings, **(robot or {})}, str(path),
                        in_line=bool(robot and robot['namespace']))
                  for i, n, robot in copies)
    names = [n.qualified_name for n in nodes]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise LaunchDescriptionError(f'{path}: node names used twice: {duplicates}')
    return LaunchDescription(name=str(raw.get('name', path.stem)), nodes=nodes,
                             settings=settings)


def _line(raw: Any, settings: Mapping[str, Any], source: str) -> list[dict[str, Any]]:
    """Each robot's own settings (one robot without a ``line``)."""
    alone = {'line_robot_id': 0, 'line_robots': 1, 'station_offset_m': 0.0,
             'line_downstream_m': 0.0, 'namespace': ''}
    if raw is None:
        return [alone]
    where = f'{source}: line'
    if not isinstance(raw, dict) or set(raw) - _LINE_KEYS or 'robots' not in raw:
        raise LaunchDescriptionError(f'{where}: a mapping with "robots" and optionally '
                                     f'"per_robot" and "spacing_m" is needed, got {raw!r}')
    line = _substitute(raw, settings, where)
    key = str(line['robots'])
    count = len(line_members(_setting(key, settings, where)))
    if count == 1:
        return [alone]
    per_robot = [key, *[str(n) for n in line.get('per_robot') or []]]
    try:
        spacing_m = float(line.get('spacing_m', 0.0))
        values = {name: station_values(_setting(name, settings, where), count, name)
                  for name in per_robot}
    except (TypeError, ValueError) as err:
        raise LaunchDescriptionError(f'{where}: {err}') from err
    return [{**{name: values[name][k] for name in per_robot}, 'line_robot_id': k + 1,
             'line_robots': count, 'station_offset_m': k * spacing_m,
             'line_downstream_m': (count - 1 - k) * spacing_m,
             'namespace': '/' + station_name(k, count)} for k in range(count)]


def with_node(description: LaunchDescription, spec: NodeSpec) -> LaunchDescription:
    """The description with ``spec`` added (or replacing the node of the same name)."""
    nodes = tuple(n for n in description.nodes
                  if n.qualified_name != spec.qualified_name) + (spec,)
    return replace(description, nodes=nodes)
