"""The scheduler's exception hierarchy.

Bad *input* (a NaN pose, an unknown bin, an empty queue) is never raised: it is answered with a
reason. These exceptions are for programming and configuration errors.
"""


class SchedulerError(Exception):
    """Base of every error raised by ``raapwaste_scheduler``."""


class SchedulerConfigError(SchedulerError, ValueError):
    """A scheduler parameter is missing or out of its allowed range."""


class UnknownRuleError(SchedulerError, KeyError):
    """A scheduling rule name is not in the registry."""
