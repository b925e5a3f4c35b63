"""The exception hierarchy of the perception package."""

from __future__ import annotations

from enum import Enum


class PerceptionError(Exception):
    """Base of every error raised by :mod:`raapwaste_perception`."""


class PerceptionConfigError(PerceptionError, ValueError):
    """A configuration value is missing or outside its allowed range."""


class ModelError(PerceptionError):
    """A classifier model cannot be trained, saved or loaded."""


class DatasetError(PerceptionError):
    """An evaluation dataset is missing or malformed."""


def require_range(name: str, value: float, low: float, high: float) -> float:
    """Return ``value`` as float when ``low <= value <= high``, else raise a config error.

    Args:
        name: The parameter's name, quoted in the message.
        value: The value to check; NaN is always rejected.
        low: Smallest allowed value (inclusive).
        high: Largest allowed value (inclusive).

    Raises:
        PerceptionConfigError: When the value is not a finite number in the range.
    """
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise PerceptionConfigError(
            f'{name} must be a number in [{low}, {high}], got {value!r}') from exc
    if not low <= v <= high:  # also False for NaN
        raise PerceptionConfigError(f'{name} must lie in [{low}, {high}], got {v}')
    return v


class ImageIssue(Enum):
    """Why a camera frame was not processed (counted by the node, never fatal)."""

    EMPTY = 'empty'
    """The image has no pixels (zero width or height, or no data)."""
    UNSUPPORTED_ENCODING = 'unsupported_encoding'
    """Not one of the 8-bit colour encodings the pipeline reads (rgb8, bgr8, rgba8, bgra8)."""
    TRUNCATED = 'truncated'
    """``step`` is shorter than a row or ``data`` shorter than ``height * step``."""
    WRONG_SIZE = 'wrong_size'
    """The size differs from the camera's calibrated size."""


class ImageError(PerceptionError):
    """A camera frame cannot be used; ``issue`` says why, the message gives the values."""

    def __init__(self, issue: ImageIssue, message: str) -> None:
        super().__init__(message)
        self.issue = issue
