"""Progress of long work: a tqdm bar with an ETA on a terminal, plain periodic lines elsewhere.

One mechanism for ``raapwaste run`` (sim seconds of the trial), ``headless`` (the same) and
``sweep`` (trials). On a terminal the bar redraws in place and other lines are printed above it
(:meth:`ProgressReport.write`). Piped or in CI, a carriage-return bar would be one endless line,
so the same work prints a plain line every ``step_fraction`` of the total, and at the end.
"""

from __future__ import annotations

import math
import os
import sys
import time
from typing import IO

from tqdm import tqdm


def is_terminal(stream: IO[str]) -> bool:
    """A terminal a bar can be drawn on (one of no width, as some ptys report, is not)."""
    try:
        return bool(stream.isatty()) and os.get_terminal_size(stream.fileno()).columns > 0
    except (AttributeError, ValueError, OSError):
        return False


class ProgressReport:
    """The progress of ``total`` units of work (``unit``: 's' of sim time, 'trials', ...).

    Args:
        total: How much work there is.
        description: What the work is (the line's first words).
        unit: The work's unit.
        stream: Where the bar or the lines go.
        terminal: Draw a bar (default: when ``stream`` is a terminal).
        step_fraction: Without a bar, a line each time this fraction of the total is done.
    """

    def __init__(self, total: float, description: str, unit: str, stream: IO[str] = sys.stderr,
                 terminal: bool | None = None, step_fraction: float = 0.1) -> None:
        self.total = float(total)
        self.done = 0.0
        self._description = description
        self._unit = unit
        self._stream = stream
        self._step = max(step_fraction, 1e-6) * self.total
        self._next_line = self._step
        self._t0 = time.monotonic()
        self._status = ''
        self._bar: tqdm | None = None  # type: ignore[type-arg]
        if is_terminal(stream) if terminal is None else terminal:
            self._bar = tqdm(total=self.total, desc=description, unit=f' {unit}', file=stream,
                             dynamic_ncols=True, leave=True, smoothing=0.1,
                             bar_format='{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f}'
                                        '{unit} [{elapsed}<{remaining}{postfix}]')

    @property
    def is_bar(self) -> bool:
        return self._bar is not None

    def update_to(self, done: float, status: str = '') -> None:
        """The work done so far (absolute), and a short status for the line's end."""
        done = min(max(done, self.done), self.total)
        if status:
            self._status = status
        if self._bar is not None:
            self._bar.update(done - self.done)
            if status:
                self._bar.set_postfix_str(status, refresh=True)
            self.done = done
            return
        self.done = done
        if done + 1e-9 >= self._next_line and done < self.total:
            self._next_line = self._step * (math.floor((done + 1e-9) / self._step) + 1)
            self._line()

    def advance(self, amount: float = 1.0, status: str = '') -> None:
        self.update_to(self.done + amount, status)

    def eta_s(self) -> float:
        """Seconds left at the rate so far (nan before any work is done)."""
        elapsed = time.monotonic() - self._t0
        if self.done <= 0:
            return math.nan
        return elapsed / self.done * (self.total - self.done)

    def _line(self) -> None:
        elapsed = time.monotonic() - self._t0
        eta = self.eta_s()
        eta_text = f'{eta:.0f} s' if math.isfinite(eta) else '?'
        pct = 100.0 * self.done / self.total if self.total > 0 else 100.0
        status = f'; {self._status}' if self._status else ''
        self._stream.write(f'{self._description}: {self.done:.0f}/{self.total:.0f} '
                           f'{self._unit} ({pct:.0f} %), {elapsed:.0f} s elapsed, ETA '
                           f'{eta_text}{status}\n')
        self._stream.flush()

    def write(self, line: str) -> None:
        """Print a line (above the bar, on a terminal)."""
        if self._bar is not None:
            self._bar.write(line, file=self._stream)
        else:
            self._stream.write(line + '\n')
            self._stream.flush()

    def close(self) -> None:
        """End the bar, or print the last line."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
            return
        self._line()


class LineSink:
    """A text stream whose whole lines go through :meth:`ProgressReport.write` (for writers
    such as the launcher that want a file)."""

    def __init__(self, progress: ProgressReport, terminal: bool) -> None:
        self._progress = progress
        self._terminal = terminal
        self._partial = ''

    def write(self, text: str) -> int:
        self._partial += text
        *lines, self._partial = self._partial.split('\n')
        for line in lines:
            self._progress.write(line)
        return len(text)

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return self._terminal
