"""raapwaste_bags: record the RaapWaste graph to rosbag2 MCAP bags and replay them.

A bag is a rosbag2 folder (``metadata.yaml``, format version 9 as ROS 2 Jazzy writes it, plus one
``.mcap``) that ``ros2 bag``, Foxglove and the ``rosbags`` library read. The pure core has no
rclpy: ``msgdef`` (full ``ros2msg`` definitions from the installed ``.msg`` files), ``qos``,
``metadata``, ``writer`` (``BagWriter``), ``reader`` (``BagReader``, ``recover_bag``) and
``timeline`` (the replay clock). The nodes are ``record_node`` and ``replay_node`` (with
``conversions``); ``cli`` holds ``record_main`` and ``replay_main``; ``sample`` makes the small
CDW stream the project ships (``data/cdw_stream``) and ``stream`` describes and checks one.
"""

from raapwaste_bags.errors import (
    BagError,
    BagExistsError,
    BagFormatError,
    BagIncompleteError,
    BagTruncatedError,
    BagWriteError,
    MessageDefinitionError,
    StreamError,
)
from raapwaste_bags.metadata import BagMetadata, TopicInfo
from raapwaste_bags.msgdef import message_definition, type_hash
from raapwaste_bags.qos import QosProfile
from raapwaste_bags.reader import BagMessage, BagReader, recover_bag
from raapwaste_bags.writer import BagWriter, Compression

__all__ = [
    'BagError', 'BagExistsError', 'BagFormatError', 'BagIncompleteError', 'BagMessage',
    'BagMetadata', 'BagReader', 'BagTruncatedError', 'BagWriteError', 'BagWriter', 'Compression',
    'MessageDefinitionError', 'QosProfile', 'StreamError', 'TopicInfo', 'message_definition',
    'recover_bag', 'type_hash',
]
