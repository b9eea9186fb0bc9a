"""Njord's topics in ``run.mcap`` as ROS 2 messages, so that ROS tools can replay a run.

The topics the vessel side reads from a simulator or a vessel (``/nav/pose``, ``/nav/twist``
and, with cameras, ``/optical/Front/image_raw`` and each other chosen camera's topic, as its
image_transport ``compressed`` stream ``/optical/Front/image_raw/compressed``: JPEG frames, a
sixteenth of the raw ones' size) are logged under their own names as ROS 2 messages:
CDR-serialised (``message_encoding`` ``cdr``) with the ``ros2msg`` schema that rosbag2 writes
(name ``pkg/msg/Type``, the definition text of the message and every type it uses), the same
types and conversions as the ROS 2 runtime (:mod:`seahelm.ros.convert`).

Why ROS 2's CDR and not ROS 1's encoding: ``ros2 bag play`` reads an MCAP file directly
(``ros2 bag play -s mcap run.mcap --topics /nav/pose /nav/twist
/optical/Front/image_raw/compressed``:
the file's other channels are JSON and protobuf, which a ROS 2 player cannot publish), as
Foxglove does; ROS 1 has no MCAP player (rosbag plays ``.bag`` files only), so ROS 1 users
would go through a bridge or a conversion either way. The serialisation is rosbags' (its
``ROS2_KILTED`` typestore: the kilted wheels' definitions), so writing the log needs no ROS.
rosbags' AnyReader does not open run.mcap as a whole (the header's profile is not ``ros2``
and the other channels are not ROS 2 ones); these channels decode with the definitions they
carry.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import foxglove
import numpy as np

from seahelm.messages import Image
from seahelm.ros.convert import RosbagsTypes, ros_type, to_ros

__all__ = ["SCHEMA_ENCODING", "Ros2Channels", "ros2_type_name"]

SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"


def ros2_type_name(kind: type) -> str:
    """The rosbag2 name (``pkg/msg/Type``) of the ROS 2 type that carries ``kind``."""
    pkg, _, base = ros_type(kind, ros2=True).partition("/")
    return f"{pkg}/msg/{base}"


class Ros2Channels:
    """Makes loggers of seahelm messages as ROS 2 messages on channels of ``context``."""

    def __init__(self, context: foxglove.Context) -> None:
        from rosbags.typesys import Stores, get_typestore

        self.context = context
        self.types = RosbagsTypes(get_typestore(Stores.ROS2_KILTED))

    def _log(self, topic: str, name: str) -> Callable[[bytes, int, None], None]:
        definition, _ = self.types.store.generate_msgdef(name, ros_version=2)
        schema = foxglove.Schema(name=name, encoding=SCHEMA_ENCODING, data=definition.encode())
        channel = foxglove.Channel(
            topic, schema=schema, message_encoding=MESSAGE_ENCODING, context=self.context
        )
        return channel.base.log

    def channel(self, topic: str, kind: type) -> Callable[[float, Any], None]:
        """``log(t_s, msg)``: ``msg`` (of class ``kind``) on ``topic`` at log time ``t_s``."""
        store, types = self.types.store, self.types
        name = ros2_type_name(kind)
        log = self._log(topic, name)
        serialize = store.serialize_cdr

        def write(t_s: float, msg: Any) -> None:
            log(bytes(serialize(to_ros(msg, types, ros2=True), name)), round(t_s * 1e9), None)

        return write

    def compressed_image(self, topic: str) -> Callable[[float, Image, bytes], None]:
        """``log(t_s, image, jpeg)``: a sensor_msgs/CompressedImage (format "jpeg") of
        ``image`` on ``topic``, image_transport's ``compressed`` transport of a raw topic."""
        name = "sensor_msgs/msg/CompressedImage"
        store, types = self.types.store, self.types
        log = self._log(topic, name)
        cls, header_cls = store.types[name], types.get("std_msgs/Header")
        time_cls = types.get("builtin_interfaces/Time")

        def write(t_s: float, image: Image, jpeg: bytes) -> None:
            stamp_s = image.header.stamp_s
            sec = math.floor(stamp_s)
            stamp = time_cls(sec=sec, nanosec=min(999_999_999, round((stamp_s - sec) * 1e9)))
            header = header_cls(stamp=stamp, frame_id=image.header.frame_id)
            msg = cls(header=header, format="jpeg", data=np.frombuffer(jpeg, dtype=np.uint8))
            log(bytes(store.serialize_cdr(msg, name)), round(t_s * 1e9), None)

        return write
