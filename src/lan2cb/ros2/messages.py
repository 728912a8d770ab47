"""ROS 2 message types as Cyclone DDS IDL structs, with their ROS 2 DDS type names.

Each class mirrors one ROS 2 (Humble and later) message field by field, in ROS order, and is
registered under the name ROS 2's DDS middleware uses (``<pkg>::msg::dds_::<Type>_``), so a
Cyclone DDS reader or writer of these types interoperates with ``rclcpp``/``rclpy`` nodes on
the DDS topic ``rt/<namespace>/<topic>``. All structs are *final* (no extensibility
annotation), so ``cyclonedds`` serializes them as XCDR1 (plain CDR, encapsulation header
``00 01 00 00`` little-endian) by default, which is what ROS 2 sends; :func:`to_cdr` makes
that explicit.

Units follow ROS REP 103: metres, radians, metres per second, radians per second; time is
seconds plus nanoseconds since the epoch (or since the simulation started).

Importing this module needs the ``ros2`` extra (``pip install 'lan2cb[ros2]'``); without it,
the import raises :class:`lan2cb.ros2.MissingExtraError`.
"""

# No ``from __future__ import annotations``: cyclonedds reads the field types at class creation.

import math
from dataclasses import dataclass, field
from typing import TypeVar

from lan2cb.ros2 import require_cyclonedds

require_cyclonedds()

from cyclonedds.idl import Endianness, IdlStruct  # noqa: E402
from cyclonedds.idl.types import array, float64, int32, uint32  # noqa: E402

__all__ = [
    "NANOS_PER_SECOND",
    "Header",
    "Odometry",
    "Point",
    "Pose",
    "PoseStamped",
    "PoseWithCovariance",
    "Quaternion",
    "String",
    "Time",
    "Twist",
    "TwistStamped",
    "TwistWithCovariance",
    "Vector3",
    "from_cdr",
    "quaternion_to_yaw",
    "stamp",
    "stamp_to_seconds",
    "to_cdr",
    "yaw_to_quaternion",
]

NANOS_PER_SECOND = 1_000_000_000
_INT32_MIN, _INT32_MAX = -(2**31), 2**31 - 1


def _zeros36() -> list[float]:
    return [0.0] * 36


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    """``builtin_interfaces/msg/Time``: a point in time.

    Fields: ``sec`` (int32, whole seconds; may be negative) and ``nanosec`` (uint32,
    nanoseconds past ``sec``, 0 to 999 999 999). See :func:`stamp` and
    :func:`stamp_to_seconds`.
    """

    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    """``std_msgs/msg/Header``: when and in which frame data was taken.

    Fields: ``stamp`` (:class:`Time`) and ``frame_id`` (string, UTF-8; the coordinate frame,
    e.g. ``"odom"``).
    """

    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class String(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    """``std_msgs/msg/String``: one UTF-8 string, ``data``."""

    data: str = ""


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    """``geometry_msgs/msg/Vector3``: a free vector ``x``, ``y``, ``z`` (float64).

    The unit is that of the field it fills: m/s for a linear velocity, rad/s for an angular one.
    """

    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    """``geometry_msgs/msg/Point``: a position ``x``, ``y``, ``z`` (float64, metres)."""

    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    """``geometry_msgs/msg/Quaternion``: an orientation ``x``, ``y``, ``z``, ``w`` (float64).

    Unitless and normally of norm 1; the default is the identity (``w = 1.0``), as in ROS 2.
    For planar robots see :func:`yaw_to_quaternion` and :func:`quaternion_to_yaw`.
    """

    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    """``geometry_msgs/msg/Pose``: ``position`` (:class:`Point`, metres) and ``orientation``
    (:class:`Quaternion`)."""

    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    """``geometry_msgs/msg/PoseStamped``: ``header`` (:class:`Header`) and ``pose``
    (:class:`Pose`, in ``header.frame_id``)."""

    header: Header = field(default_factory=Header)
    pose: Pose = field(default_factory=Pose)


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    """``geometry_msgs/msg/Twist``: a velocity, what ``cmd_vel`` carries.

    Fields: ``linear`` (:class:`Vector3`, m/s) and ``angular`` (:class:`Vector3`, rad/s). A
    differential-drive robot reads ``linear.x`` (forward) and ``angular.z`` (yaw rate).
    """

    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class TwistStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TwistStamped_"):
    """``geometry_msgs/msg/TwistStamped``: ``header`` (:class:`Header`) and ``twist``
    (:class:`Twist`: m/s and rad/s)."""

    header: Header = field(default_factory=Header)
    twist: Twist = field(default_factory=Twist)


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    """``geometry_msgs/msg/PoseWithCovariance``: ``pose`` (:class:`Pose`) and ``covariance``.

    ``covariance`` is float64[36], the row-major 6x6 covariance of (x, y, z, rotation about X,
    rotation about Y, rotation about Z), in m², m·rad and rad².
    """

    pose: Pose = field(default_factory=Pose)
    covariance: array[float64, 36] = field(default_factory=_zeros36)


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    """``geometry_msgs/msg/TwistWithCovariance``: ``twist`` (:class:`Twist`) and ``covariance``.

    ``covariance`` is float64[36], the row-major 6x6 covariance of (vx, vy, vz, wx, wy, wz), in
    (m/s)², m/s·rad/s and (rad/s)².
    """

    twist: Twist = field(default_factory=Twist)
    covariance: array[float64, 36] = field(default_factory=_zeros36)


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    """``nav_msgs/msg/Odometry``: a robot's estimated pose and velocity.

    Fields: ``header`` (:class:`Header`; ``frame_id`` is the pose's frame, e.g. ``"odom"``),
    ``child_frame_id`` (string; the twist's frame, e.g. ``"base_link"``), ``pose``
    (:class:`PoseWithCovariance`, metres) and ``twist`` (:class:`TwistWithCovariance`, m/s and
    rad/s, in ``child_frame_id``).
    """

    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


_Msg = TypeVar("_Msg", bound=IdlStruct)


def to_cdr(msg: IdlStruct) -> bytes:
    """``msg`` as ROS 2 sends it: XCDR1 little-endian, with the ``00 01 00 00`` header."""
    return msg.serialize(endianness=Endianness.Little, use_version_2=False)


def from_cdr(cls: type[_Msg], data: bytes) -> _Msg:
    """A ``cls`` read from CDR bytes that start with the 4-byte encapsulation header."""
    return cls.deserialize(bytes(data))


def yaw_to_quaternion(yaw: float) -> Quaternion:
    """The orientation turned ``yaw`` radians about +Z (counter-clockwise seen from above).

    Returns ``Quaternion(0, 0, sin(yaw/2), cos(yaw/2))``, a unit quaternion.
    """
    half = 0.5 * float(yaw)
    return Quaternion(x=0.0, y=0.0, z=math.sin(half), w=math.cos(half))


def quaternion_to_yaw(q: Quaternion) -> float:
    """The yaw (rotation about +Z) of ``q``, in radians in [-pi, pi].

    Uses the Z-Y-X (yaw-pitch-roll) convention, so it also works for tilted orientations;
    ``q`` need not be normalized (any non-zero multiple gives the same yaw).
    """
    sin_cos = 2.0 * (q.w * q.z + q.x * q.y)
    cos_cos = q.w * q.w + q.x * q.x - q.y * q.y - q.z * q.z
    return math.atan2(sin_cos, cos_cos)


def stamp(seconds: float) -> Time:
    """``seconds`` as a :class:`Time`, rounded to the nearest nanosecond.

    ``sec`` is the floor, so ``nanosec`` is always in [0, 1e9) (``stamp(-0.25)`` is
    ``Time(sec=-1, nanosec=750_000_000)``), as ``rclcpp`` and ``rclpy`` do.

    Raises:
        ValueError: ``seconds`` is not finite or does not fit ``sec``'s int32.
    """
    seconds = float(seconds)
    if not math.isfinite(seconds):
        raise ValueError(f"a time stamp must be finite, not {seconds!r}")
    sec = math.floor(seconds)
    nanosec = round((seconds - sec) * NANOS_PER_SECOND)
    if nanosec >= NANOS_PER_SECOND:
        sec, nanosec = sec + 1, nanosec - NANOS_PER_SECOND
    if not _INT32_MIN <= sec <= _INT32_MAX:
        raise ValueError(f"a time stamp must fit an int32 of seconds, not {seconds!r}")
    return Time(sec=sec, nanosec=nanosec)


def stamp_to_seconds(t: Time) -> float:
    """The :class:`Time` ``t`` as float seconds (``sec + nanosec / 1e9``)."""
    return t.sec + t.nanosec / NANOS_PER_SECOND
