"""The sorting controller's small exception hierarchy."""

from __future__ import annotations


class SortingError(Exception):
    """Base of every error raised by raapwaste_bt."""


class HomeMotionError(SortingError):
    """No motion home could be made from the current joint state."""
