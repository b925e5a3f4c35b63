"""Write a rosbag2 bag folder: one chunked, indexed ``.mcap`` plus ``metadata.yaml``.

The MCAP file follows rosbag2's MCAP storage plugin (Jazzy): header profile ``ros2``; one
``ros2msg`` schema per type carrying the full message definition; one ``cdr`` channel per topic
with ``offered_qos_profiles`` (YAML) and ``topic_type_hash`` in its metadata; the bag metadata as
a ``rosbag2`` metadata record; zstd-compressed chunks, message indexes and a Statistics record in
the summary. Data is written as given (raw CDR bytes, never re-serialised).

Usage::

    with BagWriter(Path('bags/run1')) as bag:
        bag.add_topic('/raapwaste/detections', 'raapwaste_msgs/msg/DetectedObjectArray')
        bag.write('/raapwaste/detections', stamp_ns, cdr_bytes)

The writer is thread-safe (subscription callbacks of a multi-threaded executor may call it).
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import dataclass, replace
from enum import Enum
from pathlib import Path
from typing import IO, Any

from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

from raapwaste_bags.errors import BagExistsError, BagWriteError
from raapwaste_bags.metadata import BagMetadata, FileInfo, TopicInfo, write_metadata
from raapwaste_bags.msgdef import MessageType, message_definition, type_hash
from raapwaste_bags.qos import QosProfile, profiles_to_yaml

PROFILE = 'ros2'
LIBRARY = 'raapwaste_bags 0.1.0'
MAX_STAMP_NS = 2 ** 64 - 1


class Compression(Enum):
    """Compression of MCAP chunks (rosbag2's MCAP plugin defaults to zstd)."""

    NONE = ''
    ZSTD = 'zstd'
    LZ4 = 'lz4'


_MCAP_COMPRESSION = {Compression.NONE: CompressionType.NONE,
                     Compression.ZSTD: CompressionType.ZSTD, Compression.LZ4: CompressionType.LZ4}


@dataclass
class _Channel:
    channel_id: int
    info: TopicInfo
    first_ns: int | None = None
    last_ns: int | None = None


def storage_file_name(folder: Path) -> str:
    """The name rosbag2 gives a bag's first storage file: ``<folder name>_0.mcap``."""
    return f'{folder.name}_0.mcap'


class BagWriter:
    """Writes one bag folder; create, ``open()`` (or ``with``), add topics, write, ``close()``.

    Args:
        path: the bag folder; it must not exist (a bag is never overwritten) unless
            ``allow_existing_folder`` (used by recovery, which writes into the old folder).
        compression: chunk compression.
        chunk_size_bytes: uncompressed size at which a chunk is closed and indexed.
        prefixes: install prefixes to find ``.msg`` files in (default: the ament index).
        custom_data: free ``custom_data`` strings for ``metadata.yaml``.
    """

    def __init__(self, path: Path | str, compression: Compression = Compression.ZSTD,
                 chunk_size_bytes: int = 1 << 20, prefixes: Sequence[Path] | None = None,
                 custom_data: dict[str, str] | None = None,
                 allow_existing_folder: bool = False) -> None:
        if chunk_size_bytes < 1024:
            raise ValueError(f'chunk_size_bytes = {chunk_size_bytes}: allowed >= 1024')
        self.path = Path(path)
        self.compression = compression
        self._chunk_size = chunk_size_bytes
        self._prefixes = prefixes
        self._custom_data = custom_data
        self._allow_existing = allow_existing_folder
        self._lock = threading.Lock()
        self._stream: IO[bytes] | None = None
        self._mcap: McapWriter | None = None
        self._closed = False
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, _Channel] = {}
        self.file_name = storage_file_name(self.path)

    # -- lifecycle -------------------------------------------------------------------------
    def open(self) -> BagWriter:
        """Create the folder and start the ``.mcap``; BagExistsError if the folder exists."""
        with self._lock:
            if self._mcap is not None or self._closed:
                raise BagWriteError(f'{self.path}: bag writer was opened already')
            if self.path.exists() and not self._allow_existing:
                raise BagExistsError(f'{self.path}: exists already; choose another output')
            self.path.mkdir(parents=True, exist_ok=self._allow_existing)
            self._stream = open(self.path / self.file_name, 'xb')
            self._mcap = McapWriter(self._stream, chunk_size=self._chunk_size,
                                    compression=_MCAP_COMPRESSION[self.compression])
            self._mcap.start(profile=PROFILE, library=LIBRARY)
        return self

    def __enter__(self) -> BagWriter:
        return self.open()

    def __exit__(self, *exc: Any) -> None:
        self.close()

    @property
    def is_open(self) -> bool:
        return self._mcap is not None

    # -- content ---------------------------------------------------------------------------
    def add_topic(self, name: str, type_name: str,
                  offered_qos_profiles: Sequence[QosProfile] = (),
                  definition: str | None = None, type_description_hash: str | None = None,
                  ) -> TopicInfo:
        """Register a topic (idempotent for the same type); returns its TopicInfo.

        Args:
            name: the topic name, e.g. ``/camera/image_raw``.
            type_name: ``pkg/msg/Type`` (``pkg/Type`` is accepted and normalised).
            offered_qos_profiles: what the topic's publishers offered.
            definition: the full ``ros2msg`` text; default: built from the installed ``.msg``.
            type_description_hash: RIHS01 hash; default: read from the installed ``.json``.

        Raises:
            BagWriteError: writer not open, or the topic exists with another type.
            MessageDefinitionError: the type's ``.msg`` is not installed.
        """
        type_name = str(MessageType.parse(type_name))
        with self._lock:
            mcap = self._require_open()
            if name in self._channels:
                known = self._channels[name].info
                if known.type_name != type_name:
                    raise BagWriteError(f'topic {name!r}: recorded as {known.type_name}, '
                                        f'refused as {type_name}')
                return known
            if definition is None:
                definition = message_definition(type_name, self._prefixes)
            if type_description_hash is None:
                type_description_hash = type_hash(type_name, self._prefixes)
            if type_name not in self._schemas:
                self._schemas[type_name] = mcap.register_schema(
                    name=type_name, encoding='ros2msg', data=definition.encode('utf-8'))
            info = TopicInfo(name=name, type_name=type_name,
                             offered_qos_profiles=tuple(offered_qos_profiles),
                             type_description_hash=type_description_hash)
            channel_id = mcap.register_channel(
                topic=name, message_encoding='cdr', schema_id=self._schemas[type_name],
                metadata={'offered_qos_profiles': profiles_to_yaml(info.offered_qos_profiles),
                          'topic_type_hash': type_description_hash})
            self._channels[name] = _Channel(channel_id, info)
            return info

    def write(self, topic: str, log_time_ns: int, data: bytes,
              publish_time_ns: int | None = None) -> None:
        """Append one serialized (CDR) message received at ``log_time_ns``.

        Raises:
            BagWriteError: writer not open, topic not added, or stamp outside [0, 2**64).
        """
        if not 0 <= log_time_ns <= MAX_STAMP_NS:
            raise BagWriteError(f'topic {topic!r}: log_time_ns = {log_time_ns} is outside '
                                f'[0, {MAX_STAMP_NS}]')
        with self._lock:
            mcap = self._require_open()
            channel = self._channels.get(topic)
            if channel is None:
                raise BagWriteError(f'topic {topic!r} was not added; add_topic() it first')
            mcap.add_message(channel_id=channel.channel_id, log_time=log_time_ns,
                             data=bytes(data), sequence=channel.info.message_count,
                             publish_time=log_time_ns if publish_time_ns is None
                             else publish_time_ns)
            channel.info = replace(channel.info, message_count=channel.info.message_count + 1)
            channel.first_ns = (log_time_ns if channel.first_ns is None
                                else min(channel.first_ns, log_time_ns))
            channel.last_ns = (log_time_ns if channel.last_ns is None
                               else max(channel.last_ns, log_time_ns))

    def topics(self) -> list[TopicInfo]:
        """The topics so far, with their message counts."""
        with self._lock:
            return [c.info for c in self._channels.values()]

    def metadata(self) -> BagMetadata:
        """The bag's metadata as it stands now."""
        with self._lock:
            return self._metadata()

    # -- closing ---------------------------------------------------------------------------
    def close(self) -> BagMetadata | None:
        """Finish the ``.mcap`` (summary, indexes, statistics), then write ``metadata.yaml``.

        Idempotent; returns the metadata written, or None when the writer was never opened.
        """
        with self._lock:
            mcap, stream = self._mcap, self._stream
            if mcap is None or stream is None:
                return None
            # No second attempt: a close cut short leaves no metadata.yaml, never a bag that
            # looks complete but is not.
            self._mcap = self._stream = None
            self._closed = True
            metadata = self._metadata()
            info_yaml = metadata.to_yaml().split('\n', 1)[1]  # the inner mapping, as rosbag2
            try:
                mcap.add_metadata('rosbag2', {'serialized_metadata': info_yaml})
                mcap.finish()
                stream.flush()
            finally:
                stream.close()
            write_metadata(self.path, metadata)
            return metadata

    def _require_open(self) -> McapWriter:
        if self._mcap is None:
            state = 'closed' if self._closed else 'not open'
            raise BagWriteError(f'{self.path}: bag writer is {state}')
        return self._mcap

    def _metadata(self) -> BagMetadata:
        firsts = [c.first_ns for c in self._channels.values() if c.first_ns is not None]
        lasts = [c.last_ns for c in self._channels.values() if c.last_ns is not None]
        start = min(firsts) if firsts else 0
        duration = (max(lasts) - start) if lasts else 0
        count = sum(c.info.message_count for c in self._channels.values())
        return BagMetadata(
            topics=tuple(c.info for c in self._channels.values()),
            files=(FileInfo(self.file_name, start, duration, count),),
            starting_time_ns=start, duration_ns=duration, message_count=count,
            custom_data=self._custom_data)
