"""Frames lost before the pipeline are counted from the publisher's sequence numbers."""

from __future__ import annotations

from raapwaste_perception.frame_sequence import FrameSequence


def test_consecutive_frames_lose_nothing() -> None:
    seq = FrameSequence()
    assert [seq.update(n) for n in (5, 6, 7)] == [0, 0, 0]
    assert seq.lost == 0 and seq.last == 7


def test_a_gap_counts_every_missing_frame() -> None:
    seq = FrameSequence()
    assert [seq.update(n) for n in (1, 2, 12, 13, 15)] == [0, 0, 9, 0, 1]
    assert seq.lost == 10


def test_unknown_or_restarted_numbers_count_no_gap() -> None:
    seq = FrameSequence()
    assert [seq.update(n) for n in (10, None, 20, 3, 4, 0, 9, 2 ** 64 - 1, 30)] == [0] * 9
    assert seq.lost == 0 and seq.last == 30


def test_the_node_counts_and_logs_a_gap_and_asks_the_graph_only_then() -> None:
    from collections import Counter
    from types import SimpleNamespace

    from raapwaste_perception.perception_node import PerceptionNode

    warnings: list[str] = []
    asked: list[str] = []

    def count_publishers(topic: str) -> int:
        asked.append(topic)
        return publishers

    logger = SimpleNamespace(warning=lambda text, **_kw: warnings.append(text))
    node = SimpleNamespace(_sequence=FrameSequence(), _counts=Counter(), _lost_since_report=0,
                           _queue_depth=1, count_publishers=count_publishers,
                           get_logger=lambda: logger)
    publishers = 1
    for n in (1, 2, 12):
        PerceptionNode._count_lost(node, {'publication_sequence_number': n}, 0.1 * n)  # type: ignore[arg-type]
    assert node._counts['frames_lost'] == 9 and node._lost_since_report == 9
    assert len(asked) == 1, 'the graph is asked only when there is a gap'
    assert warnings and '9 camera frames lost' in warnings[0] and '(9 in all)' in warnings[0]
    publishers = 2  # two cameras: their numbers interleave, a gap means nothing
    PerceptionNode._count_lost(node, {'publication_sequence_number': 20}, 2.0)  # type: ignore[arg-type]
    assert node._counts['frames_lost'] == 9 and len(warnings) == 1
