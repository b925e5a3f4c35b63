"""Camera frames that never reached the pipeline, counted from the publisher's sequence numbers.

A DDS publisher numbers its samples 1, 2, 3, ... (rmw's ``publication_sequence_number``). A
subscriber that gets number ``n`` right after ``m`` missed the ``n - m - 1`` frames between: the
subscription queue overflowed while the node was busy or stalled, or a best-effort transport
dropped them while the process was not scheduled. Without this count such frames vanish without a
trace; the tracker then sees a longer gap and the objects are reported in other frames.
"""

from __future__ import annotations

# rmw's RMW_MESSAGE_INFO_SEQUENCE_NUMBER_UNSUPPORTED is UINT64_MAX; anything this large is unknown
_UNSUPPORTED_FROM = 2 ** 63


class FrameSequence:
    """Follows one publisher's sequence numbers and counts the frames missing between them."""

    def __init__(self) -> None:
        self._last: int | None = None
        self.lost = 0
        """Frames missed so far (all gaps added up)."""

    @property
    def last(self) -> int | None:
        """The last sequence number seen, None before the first (or after an unknown one)."""
        return self._last

    def update(self, sequence: int | None) -> int:
        """Take the next frame's sequence number; returns the frames missed just before it.

        The first frame counts no gap (the publisher may have sent before this subscriber
        matched). An unknown number (None, <= 0, or rmw's "unsupported") and a number not above
        the last (a restarted publisher, or another one) start the count afresh: those gaps
        cannot be attributed, so none is counted.
        """
        if sequence is None or sequence <= 0 or sequence >= _UNSUPPORTED_FROM:
            self._last = None
            return 0
        gap = 0 if self._last is None or sequence <= self._last else sequence - self._last - 1
        self._last = int(sequence)
        self.lost += gap
        return gap
