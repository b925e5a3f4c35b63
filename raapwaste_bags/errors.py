"""The exceptions of raapwaste_bags: one base class, one subclass per thing that goes wrong."""

from __future__ import annotations


class BagError(Exception):
    """Base class of every error raised by raapwaste_bags."""


class BagExistsError(BagError):
    """The output folder of a new bag exists already (a bag is never overwritten)."""


class BagFormatError(BagError):
    """A bag folder or file is not a readable rosbag2 MCAP bag."""


class BagIncompleteError(BagFormatError):
    """A bag was not closed cleanly: it has no ``metadata.yaml`` (see ``raapwaste replay
    --recover``)."""


class BagTruncatedError(BagFormatError):
    """A storage file was cut short: it has no MCAP footer (salvage it with recover_bag)."""


class BagWriteError(BagError):
    """A write was refused: closed writer, unknown topic, out-of-range stamp."""


class MessageDefinitionError(BagError):
    """A message type's ``.msg`` file (or one of its dependencies) is not installed."""


class StreamError(BagError):
    """A recorded CDW stream is unreadable or not whole (frames or detections lost)."""
