"""The exception hierarchy of the perception package."""

from __future__ import annotations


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
