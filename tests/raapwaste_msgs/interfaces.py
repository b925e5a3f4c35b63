"""Every interface of raapwaste_msgs, and messages of them with every field set."""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

MSGS_DIR = Path(__file__).resolve().parents[2] / 'raapwaste_msgs'


def interface_names(kind: str) -> list[str]:
    """Names of the package's interfaces of one kind: 'msg', 'srv' or 'action'."""
    return sorted(p.stem for p in (MSGS_DIR / kind).glob(f'*.{kind}'))


def interface_type(kind: str, name: str) -> Any:
    return getattr(importlib.import_module(f'raapwaste_msgs.{kind}'), name)


def _value(field_type: str, seed: int) -> Any:
    scalars: dict[str, Any] = {
        'boolean': True, 'octet': bytes([seed % 256]), 'char': 'a', 'string': f's{seed}',
        'float': 0.5 + seed, 'double': 1.25 + seed, 'int8': -3, 'uint8': 7, 'int16': -300,
        'uint16': 300, 'int32': -70000 - seed, 'uint32': 70000 + seed, 'int64': -(2 ** 40),
        'uint64': 2 ** 40 + seed,
    }
    if field_type in scalars:
        return scalars[field_type]
    if field_type.startswith('sequence<'):
        inner = field_type[len('sequence<'):-1].split(',')[0]
        return [_value(inner, seed + i) for i in range(2)]
    if field_type.endswith(']'):
        inner, size = field_type[:-1].split('[')
        return [_value(inner, seed + i) for i in range(int(size))]
    package, name = field_type.split('/')
    return filled(getattr(importlib.import_module(f'{package}.msg'), name)(), seed + 1)


def filled(msg: Any, seed: int = 0) -> Any:
    """``msg`` with every field set to a non-default value, recursively."""
    for i, (field, field_type) in enumerate(msg.get_fields_and_field_types().items()):
        setattr(msg, field, _value(field_type, seed + i))
    return msg
