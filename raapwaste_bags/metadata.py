"""A rosbag2 bag folder's ``metadata.yaml`` (format version 9, as ROS 2 Jazzy writes it).

``metadata.yaml`` is written last, atomically (temporary file + rename), only when a bag is
closed cleanly: a folder with an ``.mcap`` but no ``metadata.yaml`` is an interrupted recording,
never a complete-looking bag.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from raapwaste_bags.errors import BagFormatError, BagIncompleteError
from raapwaste_bags.qos import QosProfile, dump_yaml, profiles_from_yaml

METADATA_FILE = 'metadata.yaml'
VERSION = 9
STORAGE_ID = 'mcap'
ROS_DISTRO = 'jazzy'


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag: its type, what its publishers offered, and how many messages."""

    name: str
    type_name: str
    offered_qos_profiles: tuple[QosProfile, ...] = ()
    type_description_hash: str = ''
    message_count: int = 0
    serialization_format: str = 'cdr'


@dataclass(frozen=True)
class FileInfo:
    """One storage file of a bag, relative to the bag folder."""

    path: str
    starting_time_ns: int
    duration_ns: int
    message_count: int


@dataclass(frozen=True)
class BagMetadata:
    """The content of ``metadata.yaml``. Times in ns since the epoch (or of the sim clock)."""

    topics: tuple[TopicInfo, ...]
    files: tuple[FileInfo, ...]
    starting_time_ns: int
    duration_ns: int
    message_count: int
    version: int = VERSION
    storage_identifier: str = STORAGE_ID
    ros_distro: str = ROS_DISTRO
    compression_format: str = ''
    compression_mode: str = ''
    custom_data: dict[str, str] | None = field(default=None)

    @property
    def relative_file_paths(self) -> list[str]:
        return [f.path for f in self.files]

    def to_dict(self) -> dict[str, Any]:
        """The ``rosbag2_bagfile_information`` mapping, keys in rosbag2's order."""
        return {
            'version': self.version,
            'storage_identifier': self.storage_identifier,
            'duration': {'nanoseconds': self.duration_ns},
            'starting_time': {'nanoseconds_since_epoch': self.starting_time_ns},
            'message_count': self.message_count,
            'topics_with_message_count': [
                {
                    'topic_metadata': {
                        'name': t.name,
                        'type': t.type_name,
                        'serialization_format': t.serialization_format,
                        'offered_qos_profiles': [q.to_dict() for q in t.offered_qos_profiles],
                        'type_description_hash': t.type_description_hash,
                    },
                    'message_count': t.message_count,
                }
                for t in self.topics
            ],
            'compression_format': self.compression_format,
            'compression_mode': self.compression_mode,
            'relative_file_paths': self.relative_file_paths,
            'files': [
                {
                    'path': f.path,
                    'starting_time': {'nanoseconds_since_epoch': f.starting_time_ns},
                    'duration': {'nanoseconds': f.duration_ns},
                    'message_count': f.message_count,
                }
                for f in self.files
            ],
            'custom_data': self.custom_data,
            'ros_distro': self.ros_distro,
        }

    def to_yaml(self) -> str:
        return dump_yaml({'rosbag2_bagfile_information': self.to_dict()})

    @classmethod
    def from_dict(cls, info: dict[str, Any]) -> BagMetadata:
        """Parse the ``rosbag2_bagfile_information`` mapping; BagFormatError if malformed."""
        try:
            topics = tuple(
                TopicInfo(
                    name=str(t['topic_metadata']['name']),
                    type_name=str(t['topic_metadata']['type']),
                    serialization_format=str(t['topic_metadata']['serialization_format']),
                    offered_qos_profiles=tuple(profiles_from_yaml(
                        t['topic_metadata'].get('offered_qos_profiles'))),
                    type_description_hash=str(
                        t['topic_metadata'].get('type_description_hash', '')),
                    message_count=int(t['message_count']))
                for t in info.get('topics_with_message_count') or [])
            files = tuple(
                FileInfo(str(f['path']), int(f['starting_time']['nanoseconds_since_epoch']),
                         int(f['duration']['nanoseconds']), int(f['message_count']))
                for f in info.get('files') or [])
            if not files:
                files = tuple(FileInfo(str(p), 0, 0, 0)
                              for p in info.get('relative_file_paths') or [])
            return cls(
                topics=topics, files=files,
                starting_time_ns=int(info['starting_time']['nanoseconds_since_epoch']),
                duration_ns=int(info['duration']['nanoseconds']),
                message_count=int(info['message_count']),
                version=int(info['version']),
                storage_identifier=str(info['storage_identifier']),
                ros_distro=str(info.get('ros_distro', '')),
                compression_format=str(info.get('compression_format') or ''),
                compression_mode=str(info.get('compression_mode') or ''),
                custom_data=info.get('custom_data'))
        except (KeyError, TypeError, ValueError) as err:
            raise BagFormatError(f'{METADATA_FILE}: malformed: {err!r}') from err


def write_metadata(folder: Path, metadata: BagMetadata) -> Path:
    """Write ``folder/metadata.yaml`` atomically; returns its path."""
    path = folder / METADATA_FILE
    tmp = folder / f'.{METADATA_FILE}.tmp'
    tmp.write_text(metadata.to_yaml(), encoding='utf-8')
    os.replace(tmp, path)
    return path


def read_metadata(folder: Path) -> BagMetadata:
    """Read a bag folder's metadata.

    Raises:
        BagIncompleteError: the folder holds an ``.mcap`` but no ``metadata.yaml``.
        BagFormatError: not a bag folder, or a bag this reader does not handle.
    """
    path = folder / METADATA_FILE
    if not path.is_file():
        partial = sorted(folder.glob('*.mcap')) if folder.is_dir() else []
        if partial:
            raise BagIncompleteError(
                f'{folder}: {partial[0].name} has no {METADATA_FILE}: the recording was '
                f'interrupted; close it with: raapwaste replay --recover {folder}')
        raise BagFormatError(f'{folder}: not a bag folder (no {METADATA_FILE})')
    try:
        document = yaml.safe_load(path.read_text(encoding='utf-8'))
        info = document['rosbag2_bagfile_information']
    except (OSError, yaml.YAMLError, KeyError, TypeError) as err:
        raise BagFormatError(f'{path}: not a rosbag2 metadata file: {err}') from err
    metadata = BagMetadata.from_dict(info)
    if metadata.storage_identifier != STORAGE_ID:
        raise BagFormatError(f'{folder}: storage {metadata.storage_identifier!r} is not '
                             f'supported (only {STORAGE_ID!r})')
    if metadata.compression_mode:
        raise BagFormatError(f'{folder}: rosbag2 compression {metadata.compression_mode!r} '
                             'is not supported (MCAP chunk compression is)')
    return metadata


def topics_summary(topics: Sequence[TopicInfo]) -> str:
    """One line per topic: name, type, count (for CLI output)."""
    return '\n'.join(f'  {t.name}  [{t.type_name}]  {t.message_count} msgs' for t in topics)
