"""A bag written by BagWriter reads back equal with rosbags, mcap_ros2 and BagReader."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import deserialize_message, serialize_message

from raapwaste_bags import (
    BagExistsError,
    BagFormatError,
    BagIncompleteError,
    BagReader,
    BagTruncatedError,
    BagWriteError,
    BagWriter,
    Compression,
    QosProfile,
    recover_bag,
)
from raapwaste_bags.qos import Durability, Reliability, profiles_from_yaml
from tests.raapwaste_bags.bag_samples import TOPICS, message_type, same_values, samples

LATCHED = QosProfile(depth=1, durability=Durability.TRANSIENT_LOCAL)
T0_NS = 1_700_000_000_000_000_000


def write_samples(path: Path, compression: Compression = Compression.ZSTD,
                  chunk_size_bytes: int = 4096) -> list[tuple[str, int, Any]]:
    """Write the sample traffic, 10 ms apart; returns (topic, stamp, message) as written."""
    written = []
    with BagWriter(path, compression=compression, chunk_size_bytes=chunk_size_bytes) as bag:
        for topic, type_name in TOPICS.items():
            qos = LATCHED if topic == '/camera/camera_info' else QosProfile()
            bag.add_topic(topic, type_name, [qos])
        for i, (topic, msg) in enumerate(samples()):
            stamp = T0_NS + i * 10_000_000
            bag.write(topic, stamp, serialize_message(msg))
            written.append((topic, stamp, msg))
    return written


@pytest.fixture
def bag(tmp_path: Path) -> tuple[Path, list[tuple[str, int, Any]]]:
    path = tmp_path / 'sample_bag'
    return path, write_samples(path)


def test_rosbags_reads_every_message_equal(bag: Any) -> None:
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    path, written = bag
    typestore = get_typestore(Stores.EMPTY)
    with Reader(path) as reader:
        for connection in reader.connections:
            # Types only from the bag's own definitions: nothing installed is consulted.
            typestore.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
        read = [(c.topic, t, typestore.deserialize_cdr(raw, c.msgtype))
                for c, t, raw in reader.messages()]
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    assert [(t, s) for t, s, _ in read] == [(t, s) for t, s, _ in written]
    for (_, _, got), (topic, _, sent) in zip(read, written, strict=True):
        assert same_values(sent, got), topic
    assert qos['/camera/camera_info'][0].durability.name == 'TRANSIENT_LOCAL'


def test_mcap_ros2_decodes_every_message_equal(bag: Any) -> None:
    path, written = bag
    with open(path / 'sample_bag_0.mcap', 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        read = list(reader.iter_decoded_messages(log_time_order=True))
    assert header.profile == 'ros2'
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == len(written)
    assert summary.statistics.chunk_count > 1  # small chunks: indexed, several of them
    assert len(summary.chunk_indexes) == summary.statistics.chunk_count
    assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
    assert {c.message_encoding for c in summary.channels.values()} == {'cdr'}
    for channel in summary.channels.values():
        profiles = profiles_from_yaml(channel.metadata['offered_qos_profiles'])
        assert profiles[0].reliability == Reliability.RELIABLE
        assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
    assert [(m.channel.topic, m.message.log_time) for m in read] == [
        (t, s) for t, s, _ in written]
    for decoded, (topic, _, sent) in zip(read, written, strict=True):
        assert same_values(sent, decoded.decoded_message), topic


@pytest.mark.parametrize('compression', list(Compression))
def test_bag_reader_gives_the_bytes_in_time_order(tmp_path: Path,
                                                  compression: Compression) -> None:
    written = write_samples(tmp_path / 'bag', compression)
    with BagReader(tmp_path / 'bag') as reader:
        read = list(reader.messages())
        assert set(reader.topics) == set(TOPICS)
        assert reader.start_ns == T0_NS
        assert reader.end_ns == written[-1][1]
        only = [m.topic for m in reader.messages(topics=['/raapwaste/detections'])]
    assert [(m.topic, m.type_name, m.log_time_ns) for m in read] == [
        (t, TOPICS[t], s) for t, s, _ in written]
    for message, (_, _, sent) in zip(read, written, strict=True):
        assert deserialize_message(message.data, message_type(message.type_name)) == sent
    assert only == ['/raapwaste/detections'] * 3


def test_metadata_is_rosbag2_version_9(bag: Any) -> None:
    path, written = bag
    info = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9
    assert info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['sample_bag_0.mcap']
    assert info['message_count'] == len(written)
    assert info['starting_time']['nanoseconds_since_epoch'] == T0_NS
    assert info['duration']['nanoseconds'] == written[-1][1] - T0_NS
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert {n: t['message_count'] for n, t in topics.items()} == {n: 3 for n in TOPICS}
    camera_info = topics['/camera/camera_info']['topic_metadata']
    assert camera_info['type'] == 'sensor_msgs/msg/CameraInfo'
    assert camera_info['serialization_format'] == 'cdr'
    assert camera_info['offered_qos_profiles'][0]['durability'] == 'transient_local'
    assert camera_info['offered_qos_profiles'][0]['deadline'] == {
        'sec': 9223372036, 'nsec': 854775807}
    assert camera_info['type_description_hash'].startswith('RIHS01_')


def test_schema_holds_the_full_definition(bag: Any) -> None:
    path, _ = bag
    with BagReader(path) as reader:
        text = reader.definition('raapwaste_msgs/msg/DetectedObjectArray')
    sections = text.split('\n' + '=' * 80 + '\n')
    assert sections[0].startswith('# All objects newly reported')
    names = [s.split('\n', 1)[0] for s in sections[1:]]
    assert names == sorted(set(names), key=names.index)  # each dependency once
    assert set(names) == {'MSG: raapwaste_msgs/DetectedObject', 'MSG: std_msgs/Header',
                          'MSG: builtin_interfaces/Time', 'MSG: geometry_msgs/Polygon',
                          'MSG: geometry_msgs/Point32', 'MSG: geometry_msgs/Point',
                          'MSG: geometry_msgs/Vector3'}


def test_an_existing_folder_is_never_overwritten(tmp_path: Path) -> None:
    (tmp_path / 'taken').mkdir()
    with pytest.raises(BagExistsError, match='exists already'):
        BagWriter(tmp_path / 'taken').open()


def test_writes_outside_the_contract_are_refused(tmp_path: Path) -> None:
    writer = BagWriter(tmp_path / 'bag')
    with pytest.raises(BagWriteError, match='not open'):
        writer.write('/x', 0, b'')
    writer.open()
    with pytest.raises(BagWriteError, match='add_topic'):
        writer.write('/unknown', 0, b'')
    writer.add_topic('/t', 'std_msgs/msg/String')
    with pytest.raises(BagWriteError, match='recorded as std_msgs/msg/String'):
        writer.add_topic('/t', 'std_msgs/msg/Bool')
    with pytest.raises(BagWriteError, match='outside'):
        writer.write('/t', -1, b'')
    writer.close()
    assert writer.close() is None  # idempotent
    with pytest.raises(BagWriteError, match='closed'):
        writer.write('/t', 0, b'')


def test_an_unclosed_bag_is_refused_then_recovered(tmp_path: Path) -> None:
    path = tmp_path / 'cut'
    writer = BagWriter(path, chunk_size_bytes=1024).open()
    writer.add_topic('/raapwaste/detections', TOPICS['/raapwaste/detections'])
    sent = [sample_detection(i) for i in range(40)]
    for i, msg in enumerate(sent):
        writer.write('/raapwaste/detections', T0_NS + i, serialize_message(msg))
    # The recorder dies here: no close(), so no summary and no metadata.yaml.
    with pytest.raises(BagIncompleteError, match=f'raapwaste replay --recover {path}'):
        BagReader(path)
    metadata = recover_bag(path)
    with BagReader(path) as reader:
        got = [deserialize_message(m.data, type(sent[0])) for m in reader.messages()]
    assert 0 < metadata.message_count == len(got) <= len(sent)
    assert got == sent[:len(got)]  # what was flushed to disk is kept, in order
    assert not list(path.glob('*.partial'))


@pytest.mark.parametrize('keep', [0.5, 0.98])
def test_a_truncated_bag_is_called_truncated_and_can_be_salvaged(tmp_path: Path,
                                                                 keep: float) -> None:
    from raapwaste_bags.cli import replay_main

    path = tmp_path / 'cut'
    written = write_samples(path, chunk_size_bytes=1024)
    storage = next(path.glob('*.mcap'))
    data = storage.read_bytes()
    storage.write_bytes(data[:int(len(data) * keep)])
    with pytest.raises(BagTruncatedError,
                       match=f'truncated.*raapwaste replay --recover {path}'):
        BagReader(path)
    assert replay_main([str(path), '--recover']) == 0
    with BagReader(path) as reader:
        got = [(m.topic, m.log_time_ns) for m in reader.messages()]
    assert 0 < len(got) <= len(written)  # cut in the summary: every message is still there
    assert got == [(topic, stamp) for topic, stamp, _ in written][:len(got)]


def test_a_folder_that_is_no_bag_is_refused(tmp_path: Path) -> None:
    with pytest.raises(BagFormatError, match='not a bag folder'):
        BagReader(tmp_path)


def sample_detection(index: int) -> Any:
    from tests.raapwaste_bags.bag_samples import sample

    return sample('/raapwaste/detections', index)
