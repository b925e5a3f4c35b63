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
