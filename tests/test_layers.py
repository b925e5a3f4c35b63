"""The packages' layers hold: no package imports one above it, the cores import no rclpy, and
no modules import one another in a circle.

Layers, bottom up (docs/ARCHITECTURE.md):

0. ``raapwaste_runtime``: node main, parameters, time stamps, paths;
1. ``raapwaste_robots``: robot and gripper models, the cell;
2. the cores beside one another, each with its node adapter: ``raapwaste_executor``,
   ``raapwaste_scheduler``, ``raapwaste_sim``, ``raapwaste_bags``, ``raapwaste_line``;
3. what drives or learns from them: ``raapwaste_bt`` (asks the scheduler, runs the executor),
   ``raapwaste_perception`` (its classifier trains on the sim's renders);
4. ``raapwaste_launch``: the CLI, the launcher, trials, headless, sweeps.

A package may import its own modules and any package of a lower layer, never one of its own
layer or above. ``raapwaste_msgs`` (the interfaces) is below them all.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
LAYERS: tuple[tuple[str, ...], ...] = (
    ('raapwaste_runtime',),
    ('raapwaste_robots',),
    ('raapwaste_executor', 'raapwaste_scheduler', 'raapwaste_sim', 'raapwaste_bags',
     'raapwaste_line'),
    ('raapwaste_bt', 'raapwaste_perception'),
    ('raapwaste_launch',),
)
LEVEL = {package: level for level, packages in enumerate(LAYERS) for package in packages}
ROS_IMPORTS = ('rclpy', 'raapwaste_msgs', 'builtin_interfaces', 'sensor_msgs', 'geometry_msgs',
               'trajectory_msgs', 'std_msgs', 'std_srvs', 'diagnostic_msgs', 'rosgraph_msgs',
               'rcl_interfaces', 'action_msgs')
ADAPTER_NAMES = ('node', 'conversions', 'cli', 'stamps', 'node_main', 'parameters',
                 'pace_report')
"""Modules that are ROS adapters by name: nodes (``node.py``, ``*_node.py``), the message
conversions, command lines, and the runtime's ROS base (its pace reporter among them)."""
ROS_CORES_ALLOWED = {
    'raapwaste_bags/stream.py': 'checks a bag by deserialising its CDR messages',
    'raapwaste_bags/writer.py': 'serialises messages into the bag',
    'raapwaste_perception/projection.py': 'reads sensor_msgs/CameraInfo for the intrinsics',
    'raapwaste_sim/camera.py': 'fills sensor_msgs/Image and CameraInfo',
    'raapwaste_sim/controller.py': "speaks FollowJointTrajectory's result codes",
}
"""Core modules that touch ROS messages for a reason of their own (the reason), and no rclpy."""


def _imports(path: Path) -> list[tuple[int, str]]:
    """Every absolute import of a module, with its line (inside functions too)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.lineno, node.module))
    return out


def _modules() -> list[Path]:
    return sorted(p for package in LEVEL for p in (REPO / package).rglob('*.py'))


def test_every_package_has_a_layer() -> None:
    packages = {p.parent.name for p in REPO.glob('raapwaste_*/__init__.py')}
    assert packages <= set(LEVEL), f'give {sorted(packages - set(LEVEL))} a layer'


@pytest.mark.parametrize('path', _modules(), ids=lambda p: str(p.relative_to(REPO)))
def test_no_import_runs_up_or_across_the_layers(path: Path) -> None:
    own = path.relative_to(REPO).parts[0]
    bad = []
    for line, module in _imports(path):
        top = module.split('.')[0]
        if top in LEVEL and top != own and LEVEL[top] >= LEVEL[own]:
            bad.append(f'line {line}: {module} (layer {LEVEL[top]}, {own} is {LEVEL[own]})')
    assert bad == [], f'{path.relative_to(REPO)} imports from its own layer or above: {bad}'


@pytest.mark.parametrize('path', _modules(), ids=lambda p: str(p.relative_to(REPO)))
def test_the_cores_import_no_rclpy(path: Path) -> None:
    relative = str(path.relative_to(REPO))
    stem = path.stem
    if stem in ADAPTER_NAMES or stem.endswith('_node') or path.parts[-2] == 'raapwaste_launch':
        return  # an adapter: its job is ROS
    tops = {module.split('.')[0] for _, module in _imports(path)}
    if relative in ROS_CORES_ALLOWED:
        assert 'rclpy' not in tops, f'{relative}: messages only, no rclpy'
        return
    assert not tops & set(ROS_IMPORTS), (
        f'{relative} is a core module but imports {sorted(tops & set(ROS_IMPORTS))}: move the '
        'ROS part into the node or the conversions module')


def _module_graph() -> dict[str, set[str]]:
    """Each module's imports of the packages' own modules (``from package import module``
    counted as the module)."""
    names = {'.'.join(p.relative_to(REPO).with_suffix('').parts).removesuffix('.__init__'): p
             for p in _modules()}
    graph = {}
    for name, path in names.items():
        deps = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                deps |= {alias.name for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                deps |= {f'{node.module}.{alias.name}' if f'{node.module}.{alias.name}' in names
                         else node.module for alias in node.names}
        graph[name] = {d for d in deps if d in names and d != name}
    return graph


def test_no_modules_import_one_another_in_a_circle() -> None:
    graph = _module_graph()
    done: set[str] = set()

    def circle_from(name: str, path: list[str]) -> list[str]:
        for dep in sorted(graph[name]):
            if dep in path:
                return path[path.index(dep):] + [dep]
            if dep not in done:
                found = circle_from(dep, path + [dep])
                if found:
                    return found
        done.add(name)
        return []

    for name in sorted(graph):
        circle = circle_from(name, [name])
        assert circle == [], f'an import circle: {" -> ".join(circle)}'
