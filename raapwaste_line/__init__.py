"""raapwaste_line: several robots in series along one belt.

``claims`` is the decentralised claiming protocol: each robot keeps its own
:class:`~raapwaste_line.claims.ClaimBook`, announces the pieces it claims (its whole claim set,
which is also its heartbeat) and hears the others'. There is no central scheduler: a conflict
between two claims on one piece resolves the same way in every book (the earlier predicted pick
wins, then the lower robot id), and a silent robot's claims lapse. Plain Python, no rclpy.
"""

from raapwaste_line.claims import (
    Announcement,
    Claim,
    ClaimBook,
    ClaimCounts,
    ClaimRefusal,
    HeardOutcome,
)

__all__ = ['Announcement', 'Claim', 'ClaimBook', 'ClaimCounts', 'ClaimRefusal', 'HeardOutcome']
