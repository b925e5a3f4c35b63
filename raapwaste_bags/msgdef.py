"""Full ``ros2msg`` message definitions and type hashes, built from the installed interfaces.

rosbag2 stores with each topic the text a reader needs to decode it without the interface
packages: the type's ``.msg`` file, then every type it uses, recursively and each once, after a
line of 80 ``=`` and ``MSG: pkg/Type``. The text comes from the ament index
(``<prefix>/share/<pkg>/msg/<Type>.msg``) of ``AMENT_PREFIX_PATH`` (and this interpreter's
prefix, where the ROS wheels install), exactly as rosbag2's local definition source builds it
(dependencies depth first, in sorted order per level). The type hash (``RIHS01_...``) is read
from the ``<Type>.json`` that rosidl generates next to the ``.msg``.
"""

from __future__ import annotations

import json
import os
import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from raapwaste_bags.errors import MessageDefinitionError

DELIMITER = '=' * 80
PRIMITIVES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32',
    'uint32', 'int64', 'uint64', 'string', 'wstring',
})
_TYPE_NAME = re.compile(r'^(?P<pkg>[A-Za-z_]\w*)/(?:msg/)?(?P<name>[A-Za-z_]\w*)$')


@dataclass(frozen=True)
class MessageType:
    """A message type by package and name; ``str()`` is the ROS 2 form ``pkg/msg/Name``."""

    package: str
    name: str

    @classmethod
    def parse(cls, type_name: str) -> MessageType:
        """``pkg/msg/Name`` or ``pkg/Name`` into a MessageType; ValueError otherwise."""
        match = _TYPE_NAME.match(type_name.strip())
        if match is None:
            raise ValueError(f'message type {type_name!r}: expected pkg/msg/Name or pkg/Name')
        return cls(match['pkg'], match['name'])

    @property
    def short(self) -> str:
        """``pkg/Name``, the form used after ``MSG:`` in a full definition."""
        return f'{self.package}/{self.name}'

    def __str__(self) -> str:
        return f'{self.package}/msg/{self.name}'


def default_prefixes() -> tuple[Path, ...]:
    """The install prefixes searched: ``AMENT_PREFIX_PATH``, then ``sys.prefix``."""
    prefixes = [Path(p) for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    prefixes.append(Path(sys.prefix))
    unique: list[Path] = []
    for prefix in prefixes:
        if prefix not in unique:
            unique.append(prefix)
    return tuple(unique)


def _interface_file(msg_type: MessageType, suffix: str, prefixes: Sequence[Path]) -> Path:
    for prefix in prefixes:
        path = prefix / 'share' / msg_type.package / 'msg' / f'{msg_type.name}{suffix}'
        if path.is_file():
            return path
    searched = ', '.join(str(p) for p in prefixes)
    raise MessageDefinitionError(
        f'{msg_type}: no share/{msg_type.package}/msg/{msg_type.name}{suffix} under any prefix '
        f'({searched}); is the interface package installed and AMENT_PREFIX_PATH set?')


def dependencies(text: str, package: str) -> list[MessageType]:
    """The message types a ``.msg`` text uses, sorted; unqualified names are in ``package``."""
    found: set[MessageType] = set()
    for line in text.splitlines():
        tokens = line.split('#', 1)[0].split()
        if not tokens:
            continue
        base = re.sub(r'\[[^\]]*\]$', '', tokens[0])  # arrays: T[], T[3], T[<=3]
        base = base.split('<=', 1)[0]  # bounded strings: string<=10
        if base in PRIMITIVES:
            continue
        found.add(MessageType.parse(base if '/' in base else f'{package}/{base}'))
    return sorted(found, key=lambda t: (t.package, t.name))


@lru_cache(maxsize=512)
def _msg_text(msg_type: MessageType, prefixes: tuple[Path, ...]) -> str:
    return _interface_file(msg_type, '.msg', prefixes).read_text(encoding='utf-8')


def message_definition(type_name: str, prefixes: Sequence[Path] | None = None) -> str:
    """The full ``ros2msg`` definition of ``type_name`` with every nested dependency.

    Raises:
        MessageDefinitionError: the type or one of its dependencies is not installed.
        ValueError: ``type_name`` is not of the form ``pkg/msg/Name``.
    """
    search = tuple(prefixes) if prefixes is not None else default_prefixes()
    root = MessageType.parse(type_name)
    seen: set[MessageType] = {root}

    def append(msg_type: MessageType, depth: int) -> str:
        if depth > 50:
            raise MessageDefinitionError(f'{root}: dependencies nest deeper than 50 levels')
        text = _msg_text(msg_type, search)
        result = text
        for dep in dependencies(text, msg_type.package):
            if dep not in seen:
                seen.add(dep)
                result += f'\n{DELIMITER}\nMSG: {dep.short}\n' + append(dep, depth + 1)
        return result

    return append(root, 0)


@lru_cache(maxsize=512)
def _type_hash(msg_type: MessageType, prefixes: tuple[Path, ...]) -> str:
    try:
        path = _interface_file(msg_type, '.json', prefixes)
        hashes = json.loads(path.read_text(encoding='utf-8'))['type_hashes']
    except (MessageDefinitionError, OSError, ValueError, KeyError):
        return ''
    for entry in hashes:
        if entry.get('type_name') == str(msg_type):
            return str(entry.get('hash_string', ''))
    return ''


def type_hash(type_name: str, prefixes: Sequence[Path] | None = None) -> str:
    """The RIHS01 type hash rosidl generated for ``type_name``, or '' when there is none."""
    search = tuple(prefixes) if prefixes is not None else default_prefixes()
    return _type_hash(MessageType.parse(type_name), search)
