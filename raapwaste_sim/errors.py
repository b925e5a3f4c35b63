"""The exception hierarchy of raapwaste_sim."""

from __future__ import annotations


class SimError(Exception):
    """Base of every error raised by raapwaste_sim."""


class SimConfigError(SimError, ValueError):
    """A configuration value is missing or out of its allowed range."""


class SimNotConnectedError(SimError, RuntimeError):
    """The world was used before ``setup()`` connected it to a physics server (or after close)."""


class SimSetupError(SimError, RuntimeError):
    """Building the scene failed (a URDF did not load, a joint name is unknown, ...)."""
