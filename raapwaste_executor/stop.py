"""The protective-stop latch: once stopped, nothing moves until an explicit reset.

This is a supervisory stop in software, for the sorting cell's logic. Real safety (emergency
and protective stops, speed and separation monitoring) belongs to the certified robot
controller and its safety PLC; this latch never replaces them.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class ProtectiveStopLatch:
    """Latched by :meth:`trigger`, released only by :meth:`reset`."""

    latched: bool = False
    reason: str = ''
    since_s: float = 0.0
    stops: int = 0
    resets: int = 0

    def trigger(self, reason: str, now_s: float) -> bool:
        """Latch the stop; True when it was not latched before."""
        if self.latched:
            return False
        self.latched, self.reason, self.since_s = True, reason, now_s
        self.stops += 1
        return True

    def reset(self) -> bool:
        """Release the latch; True when it was latched."""
        if not self.latched:
            return False
        self.latched, self.reason = False, ''
        self.resets += 1
        return True
