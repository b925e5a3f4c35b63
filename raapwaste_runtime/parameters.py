"""Declare a node's parameters once, completely, and read them into plain values.

A ``ParamSpec`` names a parameter, its default, its description and its allowed range or
choices. ``declare_parameters`` declares them all on a node with descriptors (so ``ros2 param
describe`` shows the range) and checks every value, raising ``ConfigurationError`` that names
the parameter and the allowed range. ``check_value`` is the same check as pure code, for
set-parameter callbacks and tests; ``config_from_values`` fills a node's frozen config
dataclass from checked values (the nodes and headless read one config the same way).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any, TypeVar

from raapwaste_runtime.node_main import ConfigurationError

if TYPE_CHECKING:
    from rclpy.node import Node

ParamValue = bool | int | float | str | list[float] | list[str] | list[int]
C = TypeVar('C')


_EXPECTED_TYPES: dict[type, tuple[type, ...]] = {float: (int, float), list: (list, tuple)}


@dataclass(frozen=True)
class ParamSpec:
    """One parameter of a node: default, description, unit and allowed values."""

    name: str
    default: ParamValue
    description: str
    min_value: float | None = None
    max_value: float | None = None
    choices: tuple[str, ...] = ()
    read_only: bool = False
    joined: bool = False
    """The value may join several of the ``choices`` by commas: one per robot of a line."""

    def allowed(self) -> str:
        if self.choices:
            joined = ', or several joined by commas' if self.joined else ''
            return 'one of ' + ', '.join(repr(c) for c in self.choices) + joined
        lo = '-inf' if self.min_value is None else f'{self.min_value:g}'
        hi = 'inf' if self.max_value is None else f'{self.max_value:g}'
        return f'[{lo}, {hi}]'


def check_value(spec: ParamSpec, value: Any) -> None:
    """Raise ``ConfigurationError`` when ``value`` is not allowed for ``spec``."""
    if isinstance(spec.default, bool):
        if not isinstance(value, bool):
            raise ConfigurationError(f'parameter {spec.name!r}: expected a bool, got {value!r}')
        return
    expected = _EXPECTED_TYPES.get(type(spec.default), (type(spec.default),))
    if isinstance(value, bool) or not isinstance(value, expected):
        raise ConfigurationError(
            f'parameter {spec.name!r}: expected {type(spec.default).__name__}, got {value!r}')
    items = [v.strip() for v in str(value).split(',')] if spec.joined else [value]
    if spec.choices and any(item not in spec.choices for item in items):
        raise ConfigurationError(
            f'parameter {spec.name!r} = {value!r} is not allowed: {spec.allowed()}')
    numbers = value if isinstance(value, (list, tuple)) else [value]
    for number in numbers:
        if isinstance(number, (int, float)) and not isinstance(number, bool):
            if math.isnan(float(number)):
                raise ConfigurationError(f'parameter {spec.name!r} is NaN; allowed '
                                         f'{spec.allowed()}')
            if ((spec.min_value is not None and number < spec.min_value)
                    or (spec.max_value is not None and number > spec.max_value)):
                raise ConfigurationError(
                    f'parameter {spec.name!r} = {value!r} is out of range: allowed '
                    f'{spec.allowed()}')


def config_from_values(cls: type[C], specs: tuple[ParamSpec, ...],
                       values: Mapping[str, Any]) -> C:
    """Fill the frozen dataclass ``cls`` from parameter values, checking each by its spec.

    Only the dataclass's fields are taken (a node may declare more); ints become floats where
    the spec's default is a float.
    """
    by_name = {spec.name: spec for spec in specs}
    kwargs: dict[str, Any] = {}
    for f in fields(cls):  # type: ignore[arg-type]
        if f.name in values:
            spec = by_name[f.name]
            check_value(spec, values[f.name])
            kwargs[f.name] = float(values[f.name]) if isinstance(spec.default, float) \
                else values[f.name]
    return cls(**kwargs)


Detail = str | tuple[str, float | None, float | None]
"""A parameter's description, or its description and allowed range ``(low, high)``."""


def dataclass_specs(cls: type, details: Mapping[str, Detail]) -> tuple[ParamSpec, ...]:
    """One ``ParamSpec`` per field of the frozen dataclass ``cls``, in field order: its default
    is the field's, declared once there; its description and range come from ``details``.

    Raises:
        ValueError: ``details`` misses a field or names one that ``cls`` does not have.
    """
    names = [f.name for f in fields(cls)]
    missing, extra = set(names) - set(details), set(details) - set(names)
    if missing or extra:
        raise ValueError(f'{cls.__name__}: parameters without a description {sorted(missing)}, '
                         f'descriptions of no field {sorted(extra)}')
    specs = []
    for f in fields(cls):
        detail = details[f.name]
        text, low, high = (detail, None, None) if isinstance(detail, str) else detail
        specs.append(ParamSpec(f.name, f.default, text, low, high))  # type: ignore[arg-type]
    return tuple(specs)


def declare_parameters(node: Node, specs: Sequence[ParamSpec]) -> dict[str, Any]:
    """Declare every spec on ``node`` and return the checked values by name."""
    from rcl_interfaces.msg import ParameterDescriptor

    values: dict[str, Any] = {}
    for spec in specs:
        descriptor = ParameterDescriptor(
            description=f'{spec.description} Allowed: {spec.allowed()}.',
            read_only=spec.read_only, dynamic_typing=True)
        value = node.declare_parameter(spec.name, spec.default, descriptor).value
        if isinstance(spec.default, float) and isinstance(value, int):
            value = float(value)
        check_value(spec, value)
        values[spec.name] = value
    return values
