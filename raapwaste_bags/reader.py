"""Read rosbag2 MCAP bag folders: raw CDR messages in log-time order, with topic and type.

``BagReader`` opens a folder closed cleanly (with ``metadata.yaml``); ``recover_bag`` closes the
folder of an interrupted recording: it keeps every complete record of the partial ``.mcap``,
writes a complete one with summary and indexes, and then ``metadata.yaml``.
"""

from __future__ import annotations

import contextlib
import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader

from raapwaste_bags.errors import BagFormatError, BagTruncatedError
from raapwaste_bags.metadata import METADATA_FILE, BagMetadata, TopicInfo, read_metadata
from raapwaste_bags.qos import profiles_from_yaml
from raapwaste_bags.writer import BagWriter


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: raw CDR bytes, the topic, its type and the receive (log) time."""

    topic: str
    type_name: str
    log_time_ns: int
    data: bytes
    publish_time_ns: int = 0


class BagReader:
    """A bag folder opened for reading; use as a context manager or call ``close()``.

    Raises (from the constructor):
        BagIncompleteError: the recording was interrupted (no ``metadata.yaml``).
        BagFormatError: not a rosbag2 MCAP bag, or a storage file is missing or unreadable.
    """

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        self.metadata: BagMetadata = read_metadata(self.path)
        self._streams: list[IO[bytes]] = []
        self._readers: list[Any] = []
        self._definitions: dict[str, str] = {}
        try:
            for relative in self.metadata.relative_file_paths:
                check_not_truncated(self.path / relative)
                stream = open(self.path / relative, 'rb')
                self._streams.append(stream)
                reader = make_reader(stream)
                summary = reader.get_summary()
                if summary is None:
                    raise BagFormatError(f'{self.path / relative}: MCAP file has no summary')
                for schema in summary.schemas.values():
                    self._definitions.setdefault(schema.name, schema.data.decode('utf-8'))
                self._readers.append(reader)
        except (OSError, McapError, ValueError) as err:
            self.close()
            raise BagFormatError(f'{self.path}: cannot read storage file: {err}') from err
        except BagFormatError:
            self.close()
            raise

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        for stream in self._streams:
            stream.close()
        self._streams.clear()
        self._readers.clear()

    @property
    def topics(self) -> dict[str, TopicInfo]:
        """The bag's topics by name."""
        return {t.name: t for t in self.metadata.topics}

    @property
    def start_ns(self) -> int:
        return self.metadata.starting_time_ns

    @property
    def end_ns(self) -> int:
        return self.metadata.starting_time_ns + self.metadata.duration_ns

    def definition(self, type_name: str) -> str:
        """The full ``ros2msg`` definition stored in the bag for ``type_name``."""
        try:
            return self._definitions[type_name]
        except KeyError:
            raise BagFormatError(f'{self.path}: no definition of {type_name!r} in the bag '
                                 f'(types: {sorted(self._definitions)})') from None

    def definitions(self) -> dict[str, str]:
        """Every stored definition by type name."""
        return dict(self._definitions)

    def messages(self, topics: Iterable[str] | None = None, start_ns: int | None = None,
                 end_ns: int | None = None) -> Iterator[BagMessage]:
        """Messages in log-time order, optionally only ``topics`` and ``start_ns <= t < end_ns``.

        Raises:
            BagFormatError: a storage file is corrupt.
        """
        wanted = None if topics is None else list(topics)
        for reader in self._readers:
            try:
                for schema, channel, message in reader.iter_messages(
                        topics=wanted, start_time=start_ns, end_time=end_ns,
                        log_time_order=True):
                    yield BagMessage(channel.topic, schema.name if schema else '',
                                     message.log_time, bytes(message.data),
                                     message.publish_time)
            except (McapError, ValueError) as err:
                raise BagFormatError(f'{self.path}: corrupt storage file: {err}') from err


MCAP_MAGIC = b'\x89MCAP0\r\n'
"""The bytes an MCAP file begins and ends with (MCAP specification, "Magic")."""

RECOVER_COMMAND = 'raapwaste replay --recover {folder}'
"""The command that salvages what a bag folder holds (:func:`recover_bag`)."""


def check_not_truncated(mcap_path: Path) -> None:
    """Refuse an MCAP file that was cut short (a copy, a download or a disk that gave out).

    Raises:
        BagTruncatedError: it does not end with the MCAP magic bytes.
    """
    try:
        size = mcap_path.stat().st_size
        with open(mcap_path, 'rb') as stream:
            head = stream.read(len(MCAP_MAGIC))
            stream.seek(max(size - len(MCAP_MAGIC), 0))
            tail = stream.read(len(MCAP_MAGIC))
    except OSError as err:
        raise BagFormatError(f'{mcap_path}: cannot read storage file: {err}') from err
    if head != MCAP_MAGIC:
        raise BagFormatError(f'{mcap_path}: not an MCAP file (it does not begin with the MCAP '
                             'magic bytes)')
    if size < 2 * len(MCAP_MAGIC) or tail != MCAP_MAGIC:
        raise BagTruncatedError(
            f'{mcap_path}: truncated: the file ends after {size} bytes without its MCAP footer; '
            f'salvage its complete records with: '
            f'{RECOVER_COMMAND.format(folder=mcap_path.parent)}')


def recover_bag(path: Path | str) -> BagMetadata:
    """Close the folder of an interrupted recording, or of a truncated bag, so it reads as a
    complete bag (``raapwaste replay --recover FOLDER``).

    Every complete record of the partial ``.mcap`` is kept (messages of the chunk being built when
    the recorder died are lost). The partial file is replaced only once the new one is written.

    Raises:
        BagFormatError: the folder is complete and sound already, or holds no readable ``.mcap``.
    """
    folder = Path(path)
    if (folder / METADATA_FILE).exists():
        try:
            for mcap in sorted(folder.glob('*.mcap')):
                check_not_truncated(mcap)
        except BagTruncatedError:
            (folder / METADATA_FILE).unlink()  # rewritten from what the file still holds
        else:
            raise BagFormatError(f'{folder}: has {METADATA_FILE} and sound storage already; '
                                 'nothing to recover')
    partials = sorted(folder.glob('*.mcap'))
    if len(partials) != 1:
        raise BagFormatError(f'{folder}: expected one .mcap to recover, found {len(partials)}')
    partial = partials[0].rename(partials[0].with_suffix('.mcap.partial'))
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    writer = BagWriter(folder, allow_existing_folder=True)
    writer.file_name = partials[0].name
    writer.open()
    try:
        with open(partial, 'rb') as stream:
            # A cut-off record ends the salvage: whatever it raises, what came before is kept.
            with contextlib.suppress(McapError, ValueError, EOFError, struct.error):
                for record in StreamReader(stream).records:
                    if isinstance(record, Schema):
                        schemas[record.id] = record
                    elif isinstance(record, Channel):
                        channels[record.id] = record
                        schema = schemas[record.schema_id]
                        writer.add_topic(
                            record.topic, schema.name,
                            profiles_from_yaml(record.metadata.get('offered_qos_profiles')),
                            definition=schema.data.decode('utf-8'),
                            type_description_hash=record.metadata.get('topic_type_hash', ''))
                    elif isinstance(record, Message) and record.channel_id in channels:
                        writer.write(channels[record.channel_id].topic, record.log_time,
                                     record.data, record.publish_time)
    finally:
        metadata = writer.close()
    if metadata is None:
        raise BagFormatError(f'{folder}: recovery wrote no metadata')
    partial.unlink()
    return metadata
