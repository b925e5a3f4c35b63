"""Parameter specs refuse bad values with a message naming the parameter and the range."""

from __future__ import annotations

import math

import pytest

from raapwaste_runtime.node_main import ConfigurationError
from raapwaste_runtime.parameters import ParamSpec, check_value

SPEED = ParamSpec('belt_speed_mps', 0.35, 'Belt speed, m/s.', min_value=0.0, max_value=2.0)
RULE = ParamSpec('rule', 'SPT', 'Scheduling rule.', choices=('FIFO', 'SPT'))
FLAG = ParamSpec('use_sim_time_flag', True, 'A flag.')
CELLS = ParamSpec('cell', 'a', 'A cell, or one per robot of a line.', choices=('a', 'b'),
                  joined=True)


@pytest.mark.parametrize('spec, value', [
    (SPEED, 0.0), (SPEED, 2.0), (SPEED, 1), (RULE, 'FIFO'), (FLAG, False), (CELLS, 'b'),
    (CELLS, 'a,b'), (CELLS, 'b, b'),
])
def test_allowed_values_pass(spec: ParamSpec, value: object) -> None:
    check_value(spec, value)


@pytest.mark.parametrize('spec, value, words', [
    (SPEED, -0.1, ['belt_speed_mps', '[0, 2]']),
    (SPEED, 2.5, ['belt_speed_mps', 'out of range']),
    (SPEED, math.nan, ['belt_speed_mps', 'NaN']),
    (SPEED, 'fast', ['belt_speed_mps', 'expected float']),
    (RULE, 'XYZ', ['rule', "'FIFO', 'SPT'"]),
    (FLAG, 1, ['use_sim_time_flag', 'bool']),
    (CELLS, 'a,c', ['cell', "'a', 'b', or several joined by commas"]),
    (RULE, 'FIFO,SPT', ['rule', "'FIFO', 'SPT'"]),
])
def test_bad_values_name_parameter_and_range(spec: ParamSpec, value: object,
                                             words: list[str]) -> None:
    with pytest.raises(ConfigurationError) as err:
        check_value(spec, value)
    for word in words:
        assert word in str(err.value)
