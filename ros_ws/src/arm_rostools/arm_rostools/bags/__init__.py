"""rosbag2-compatible (Jazzy, MCAP storage) bags without rosbag2; reads rosbag2's own MCAP
bags of Humble, Iron and Jazzy too (docs/rostools/bags.md).

ROS-free: writing, reading, reindexing/recovery and verification need only ``mcap``,
``mcap_ros2`` (verify), PyYAML and the interface files under ``<prefix>/share``.

    from arm_rostools.bags import BagWriter, BagReader, reindex, verify
"""

from .errors import (
                     BagCorruptError,
                     BagDecodeError,
                     BagError,
                     BagExistsError,
                     BagMissingError,
                     BagTruncatedError,
                     UnknownTopicError,
)
from .info import format_info
from .qos import dump_profiles, make_profile, parse_profiles, profile_from_rclpy
from .reader import BagMessage, BagReader, TopicInfo
from .reindex import ReindexReport, reindex
from .schema import message_definition, type_hash
from .verify import VerifyReport, verify
from .writer import LIBRARY, BagWriter

__all__ = [
    "BagCorruptError", "BagDecodeError", "BagError", "BagExistsError", "BagMessage",
    "BagMissingError", "BagReader", "BagTruncatedError", "BagWriter", "LIBRARY", "ReindexReport",
    "TopicInfo",
    "UnknownTopicError", "VerifyReport", "dump_profiles", "format_info", "make_profile",
    "message_definition", "parse_profiles", "profile_from_rclpy", "reindex", "type_hash",
    "verify",
]
