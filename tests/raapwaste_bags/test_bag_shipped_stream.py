"""The shipped CDW stream (data/cdw_stream) is a whole, small rosbag2 bag any reader reads."""

from __future__ import annotations

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from raapwaste_bags import BagReader
from raapwaste_bags.stream import (
    CDW_STREAM_TOPICS,
    DETECTIONS_TOPIC,
    IMAGE_TOPIC,
    StreamSummary,
    check_stream,
    stream_problems,
    summarize_stream,
)
from raapwaste_bags.writer import storage_file_name
from raapwaste_launch.cdw_stream import SHIPPED_STREAM

MAX_SIZE_BYTES = 10_000_000


@pytest.fixture(scope='module')
def summary() -> StreamSummary:
    return summarize_stream(SHIPPED_STREAM)


def test_the_shipped_stream_is_small_and_spans_15_to_30_s_of_sim_time(
        summary: StreamSummary) -> None:
    assert sorted(p.name for p in SHIPPED_STREAM.iterdir()) == sorted(
        ['metadata.yaml', storage_file_name(SHIPPED_STREAM)])
    assert summary.size_bytes < MAX_SIZE_BYTES
    assert 15.0 <= summary.duration_s <= 30.0
    assert set(summary.counts) == set(CDW_STREAM_TOPICS)


def test_the_shipped_stream_is_whole_with_several_objects(summary: StreamSummary) -> None:
    assert check_stream(summary) is summary
    assert summary.image_size_px == (640, 480)
    assert len(summary.objects) >= 5 and len(summary.materials()) == 3
    assert summary.spawned >= len(summary.objects)
    assert len({o.object_id for o in summary.objects}) == len(summary.objects)  # each once


def test_rosbags_reads_every_message_of_the_shipped_stream(summary: StreamSummary) -> None:
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    typestore = get_typestore(Stores.EMPTY)
    counts: dict[str, int] = {}
    with Reader(SHIPPED_STREAM) as reader:
        for connection in reader.connections:
            # Types only from the bag's own definitions: nothing installed is consulted.
            typestore.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
        for connection, _, raw in reader.messages():
            typestore.deserialize_cdr(raw, connection.msgtype)
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
        offered = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    assert counts == dict(summary.counts)
    assert offered[IMAGE_TOPIC][0].reliability.name == 'BEST_EFFORT'  # the sim's sensor QoS


def test_mcap_ros2_decodes_every_message_of_the_shipped_stream(summary: StreamSummary) -> None:
    with open(SHIPPED_STREAM / storage_file_name(SHIPPED_STREAM), 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        header, mcap_summary = reader.get_header(), reader.get_summary()
        decoded = list(reader.iter_decoded_messages(log_time_order=True))
    assert header.profile == 'ros2'
    assert mcap_summary is not None and mcap_summary.statistics is not None
    assert {c.compression for c in mcap_summary.chunk_indexes} == {'zstd'}
    assert mcap_summary.statistics.message_count == sum(summary.counts.values()) == len(decoded)
    objects = [(o.id, o.material) for m in decoded if m.channel.topic == DETECTIONS_TOPIC
               for o in m.decoded_message.objects]
    assert objects == [(o.object_id, o.material) for o in summary.objects]


def test_the_bag_reader_gives_the_shipped_stream_in_time_order() -> None:
    with BagReader(SHIPPED_STREAM) as reader:
        stamps = [m.log_time_ns for m in reader.messages()]
    assert stamps == sorted(stamps) and len(stamps) == reader.metadata.message_count


def test_a_stream_that_lost_frames_is_not_whole(summary: StreamSummary) -> None:
    from dataclasses import replace

    frames = summary.frame_stamps_ns
    lost_by_recorder = replace(summary, frame_stamps_ns=frames[:5] + frames[6:])
    lost_by_perception = replace(summary, detection_stamps_ns=(
        summary.detection_stamps_ns[:5] + summary.detection_stamps_ns[6:]))
    assert 'frames lost by the recorder' in ' '.join(stream_problems(lost_by_recorder))
    assert 'frames lost by perception' in ' '.join(stream_problems(lost_by_perception))
    assert stream_problems(replace(summary, objects=())) == ['perception reported no object']
