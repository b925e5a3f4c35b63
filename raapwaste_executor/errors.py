"""The executor's small exception hierarchy."""

from __future__ import annotations


class ExecutorError(Exception):
    """Base of every error raised by raapwaste_executor."""


class InvalidPlanError(ExecutorError, ValueError):
    """A plan is malformed (no segments, bad joint names, times that do not increase...)."""
