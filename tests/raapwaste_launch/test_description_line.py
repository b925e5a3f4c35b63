"""A launch description's line of robots: one copy of each per-robot node per robot, in its own
namespace, with that robot's settings; a line of one is the description without a line."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from raapwaste_launch.description import LaunchDescriptionError, load_description

DESCRIPTION = '''
settings: {robot: ur5e, cell: '${robot}', gripper: vacuum, spacing: 2.5}
line:
  robots: robot
  per_robot: [cell, gripper]
  spacing_m: ${spacing}
nodes:
  - {name: sim, executable: s, parameters: {robot: '${robot}', cell: '${cell}'},
     paced: false}
  - name: planner
    executable: p
    per_robot: true
    paced: true
    parameters: {robot: '${robot}', cell: '${cell}', gripper: '${gripper}',
                 id: '${line_robot_id}', offset: '${station_offset_m}', n: '${line_robots}'}
  - {name: tree, executable: t, per_robot: true, required_in_line: true}
  - {name: metrics, executable: m, parameters: {paced: '${paced_nodes}'}, ends_launch: true}
'''


@pytest.fixture
def path(tmp_path: Path) -> Path:
    out = tmp_path / 'd.yaml'
    out.write_text(DESCRIPTION)
    return out


def test_a_line_starts_each_per_robot_node_once_per_robot_in_its_namespace(path: Path) -> None:
    description = load_description(path, {'robot': 'delta,ur5e'}, base=path.parent)
    nodes = {n.qualified_name: n for n in description.nodes}
    assert list(nodes) == ['sim', 'robot1/planner', 'robot2/planner', 'robot1/tree',
                           'robot2/tree', 'metrics']
    first, second = nodes['robot1/planner'], nodes['robot2/planner']
    assert (first.name, first.namespace) == ('planner', '/robot1')
    # robot k's own values, the others the line's: cell follows the robot, gripper is shared
    assert first.parameters == {'robot': 'delta', 'cell': 'delta', 'gripper': 'vacuum',
                                'id': 1, 'offset': 0.0, 'n': 2}
    assert second.parameters == {'robot': 'ur5e', 'cell': 'ur5e', 'gripper': 'vacuum',
                                 'id': 2, 'offset': 2.5, 'n': 2}
    # the nodes of the whole line get the joined values
    assert nodes['sim'].parameters == {'robot': 'delta,ur5e', 'cell': 'delta,ur5e'}
    assert nodes['metrics'].parameters['paced'] == ['robot1/planner', 'robot2/planner']
    # one robot's death does not end the line, unless its node says so
    assert not first.required and nodes['robot2/tree'].required
    assert nodes['sim'].required


def test_a_robots_node_runs_in_its_namespace_with_its_own_parameter_file(
        path: Path, tmp_path: Path) -> None:
    description = load_description(path, {'robot': 'delta,ur5e'}, base=path.parent)
    second = next(n for n in description.nodes if n.qualified_name == 'robot2/planner')
    args = second.ros_args(tmp_path)
    assert args[:6] == ['--ros-args', '-r', '__node:=planner', '-r', '__ns:=/robot2',
                        '--params-file']
    written = yaml.safe_load(Path(args[6]).read_text())
    assert written['/**']['ros__parameters']['robot'] == 'ur5e'
    assert Path(args[6]).name == 'robot2.planner.yaml'


def test_a_line_of_one_is_the_description_without_a_line(path: Path) -> None:
    description = load_description(path, {'robot': 'delta'}, base=path.parent)
    assert [n.qualified_name for n in description.nodes] == ['sim', 'planner', 'tree',
                                                             'metrics']
    planner = description.nodes[1]
    assert planner.namespace == '' and planner.required
    assert planner.parameters == {'robot': 'delta', 'cell': 'delta', 'gripper': 'vacuum',
                                  'id': 0, 'offset': 0.0, 'n': 1}
    assert '__ns:=' not in ' '.join(planner.ros_args())
    assert description.settings['paced_nodes'] == ['planner']


def test_one_value_each_needs_one_for_every_robot(path: Path) -> None:
    with pytest.raises(LaunchDescriptionError, match='gripper'):
        load_description(path, {'robot': 'delta,ur5e', 'gripper': 'vacuum,finger,vacuum'},
                         base=path.parent)


def test_the_shipped_trial_runs_a_line_as_one_stack_per_robot() -> None:
    from raapwaste_launch.trial import TRIAL_DESCRIPTION

    description = load_description(TRIAL_DESCRIPTION, {'robot': 'delta,ur5e'})
    names = [n.qualified_name for n in description.nodes]
    for robot in ('robot1', 'robot2'):
        for node in ('raapwaste_grasp_generator', 'raapwaste_scheduler', 'raapwaste_executor',
                     'raapwaste_sorting_controller'):
            assert f'{robot}/{node}' in names
    assert names.count('raapwaste_sim') == 1 and names.count('raapwaste_metrics') == 1
    nodes = {n.qualified_name: n for n in description.nodes}
    assert nodes['robot2/raapwaste_scheduler'].merged_parameters()['station.offset_m'] == 2.0
    tree = nodes['robot1/raapwaste_sorting_controller'].merged_parameters()
    assert (tree['line.robot_id'], tree['line.downstream_m']) == (1, 2.0)  # robot2 after it
    assert nodes['raapwaste_sim'].merged_parameters()['robot'] == 'delta,ur5e'
