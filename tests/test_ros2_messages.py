"""lan2cb.ros2.messages: ROS 2 types as Cyclone DDS structs, byte-for-byte against rosbags.

rosbags is an independent pure-Python CDR serializer with the ROS 2 Humble message definitions;
every sample here must serialize to exactly the bytes rosbags produces (XCDR1 little-endian, with
the ``00 01 00 00`` encapsulation header) and read back from rosbags' bytes unchanged.
"""

from __future__ import annotations

import dataclasses
import math
import os
import struct
import subprocess
import sys
import textwrap
from typing import Any

import numpy as np
import pytest

pytest.importorskip("cyclonedds")
pytest.importorskip("rosbags")

from cyclonedds.idl import Endianness
from hypothesis import given, settings
from hypothesis import strategies as st
from rosbags.typesys import Stores, get_typestore
from tests.dds_fixtures import fresh_domain, need_loopback_dds

from lan2cb.errors import Lan2cbError
from lan2cb.ros2 import INSTALL_HINT, MissingExtraError
from lan2cb.ros2 import messages as m
from lan2cb.ros2.dds import LOOPBACK_CONFIG

TYPESTORE = get_typestore(Stores.ROS2_HUMBLE)
XCDR1_LE_HEADER = b"\x00\x01\x00\x00"


def ros_name(cls: type) -> str:
    """``geometry_msgs::msg::dds_::Twist_`` -> ``geometry_msgs/msg/Twist``."""
    pkg, msg, dds, name = cls.__idl_typename__.split("::")
    assert (msg, dds) == ("msg", "dds_") and name.endswith("_")
    return f"{pkg}/msg/{name[:-1]}"


def to_rosbags(value: Any) -> Any:
    """The rosbags message equal to a cyclonedds one (recursively, field by field)."""
    if dataclasses.is_dataclass(value):
        cls = TYPESTORE.types[ros_name(type(value))]
        kwargs = {f.name: to_rosbags(getattr(value, f.name)) for f in dataclasses.fields(value)}
        return cls(**kwargs)
    if isinstance(value, list):
        return np.array(value, dtype=np.float64)
    return value


def rosbags_cdr(msg: Any) -> bytes:
    return bytes(TYPESTORE.serialize_cdr(to_rosbags(msg), ros_name(type(msg))))


def cov(offset: float) -> list[float]:
    """36 distinct covariance entries (so a transposed or shifted array would show)."""
    return [offset + i * 0.125 - (i % 5) * 1e-7 for i in range(36)]


HUGE = 1.7976931348623157e308
HEADERS = [
    m.Header(),
    m.Header(m.Time(0, 0), ""),
    m.Header(m.Time(-(2**31), 999_999_999), "odom"),
    m.Header(m.Time(2**31 - 1, 1), "robot0/base_link"),
    m.Header(m.Time(1_700_000_000, 123_456_789), "caméra_ロボット_🤖"),
    m.Header(m.Time(5, 0), "x" * 257),
]
POINTS = [(0.0, 0.0, 0.0), (-1.5, -0.0, 2.25), (HUGE, -HUGE, 5e-324), (math.inf, -math.inf, 1e-9)]
QUATS = [
    m.Quaternion(),
    m.Quaternion(0.0, 0.0, 0.0, 0.0),
    m.Quaternion(-0.5, 0.5, -0.5, 0.5),
    m.yaw_to_quaternion(2.5),
    m.Quaternion(HUGE, -1e-300, 3.0, -7.0),
]
VECTORS = [m.Vector3(*p) for p in POINTS]
POSES = [m.Pose(m.Point(*p), q) for p, q in zip(POINTS, QUATS, strict=False)] + [m.Pose()]
TWISTS = [m.Twist(a, b) for a, b in zip(VECTORS, reversed(VECTORS), strict=True)] + [m.Twist()]

SAMPLES: list[Any] = [
    *[h.stamp for h in HEADERS],
    *HEADERS,
    *[m.String(h.frame_id) for h in HEADERS],
    *VECTORS,
    *[m.Point(*p) for p in POINTS],
    *QUATS,
    *POSES,
    *[m.PoseStamped(h, p) for h, p in zip(HEADERS, POSES, strict=False)],
    *TWISTS,
    *[m.TwistStamped(h, t) for h, t in zip(HEADERS, TWISTS, strict=False)],
    m.PoseWithCovariance(),
    *[m.PoseWithCovariance(p, cov(i * -3.0)) for i, p in enumerate(POSES)],
    m.TwistWithCovariance(),
    *[m.TwistWithCovariance(t, cov(i * 1e6)) for i, t in enumerate(TWISTS)],
    m.Odometry(),
    *[
        m.Odometry(
            h,
            child,
            m.PoseWithCovariance(p, cov(-i)),
            m.TwistWithCovariance(t, cov(i + 0.5)),
        )
        for i, (h, child, p, t) in enumerate(
            zip(HEADERS, ["", "base_link", "ü", "a", "bb", "ccc"], POSES, TWISTS, strict=False)
        )
    ],
]


def sample_id(msg: Any) -> str:
    return type(msg).__name__


@pytest.mark.parametrize("msg", SAMPLES, ids=sample_id)
def test_bytes_equal_rosbags(msg: Any) -> None:
    ours = m.to_cdr(msg)
    assert ours[:4] == XCDR1_LE_HEADER
    assert ours == rosbags_cdr(msg)
    # cyclonedds' default for final structs is already XCDR1 (only the byte order is native).
    assert msg.serialize(endianness=Endianness.Little) == ours


@pytest.mark.parametrize("msg", SAMPLES, ids=sample_id)
def test_deserialize_rosbags_bytes(msg: Any) -> None:
    back = m.from_cdr(type(msg), rosbags_cdr(msg))
    assert back == msg
    assert m.to_cdr(back) == m.to_cdr(msg)


@pytest.mark.parametrize("msg", SAMPLES, ids=sample_id)
def test_bytes_equal_mcap_ros2(msg: Any) -> None:
    """A third serializer (mcap-ros2-support's, fed rosbags' message definitions) agrees."""
    dynamic = pytest.importorskip("mcap_ros2._dynamic")
    name = ros_name(type(msg))
    schema, _ = TYPESTORE.generate_msgdef(name, ros_version=2)
    encode = dynamic.serialize_dynamic(name.replace("/msg/", "/"), schema)
    assert bytes(encode[name.replace("/msg/", "/")](dataclasses.asdict(msg))) == m.to_cdr(msg)


@pytest.mark.parametrize("msg", SAMPLES[-3:], ids=sample_id)
def test_rosbags_reads_our_bytes(msg: Any) -> None:
    theirs = TYPESTORE.deserialize_cdr(m.to_cdr(msg), ros_name(type(msg)))
    assert theirs.header.frame_id == msg.header.frame_id
    assert theirs.child_frame_id == msg.child_frame_id
    assert list(theirs.pose.covariance) == msg.pose.covariance
    assert theirs.twist.twist.angular.z == msg.twist.twist.angular.z


def test_known_layout() -> None:
    """A hand-checked XCDR1 layout: header, int32/uint32, string length incl. NUL, padding."""
    raw = m.to_cdr(m.Header(m.Time(-1, 2), "é"))
    assert raw == bytes.fromhex("00010000ffffffff0200000003000000c3a900")
    # Offsets into the Odometry bytes: 0 header, 4 stamp, 12 frame_id length, 16 "é\0",
    # 19 pad, 20 child_frame_id length 1, 24 its NUL, 25 pad to 8 *after the header*, 28 x.
    odom = m.to_cdr(
        m.Odometry(m.Header(m.Time(1, 2), "é"), pose=m.PoseWithCovariance(m.Pose(m.Point(x=1.0))))
    )
    assert odom[:28] == bytes.fromhex("00010000010000000200000003000000c3a900000100000000000000")
    assert odom[28:36] == struct.pack("<d", 1.0)
    # 7 float64 of the pose, then 36 covariance float64, then the twist's 6 + 36.
    assert len(odom) == 28 + 8 * (7 + 36 + 6 + 36)


def test_type_names_and_defaults() -> None:
    assert m.Twist.__idl_typename__ == "geometry_msgs::msg::dds_::Twist_"
    assert m.Odometry.__idl_typename__ == "nav_msgs::msg::dds_::Odometry_"
    assert m.Time.__idl_typename__ == "builtin_interfaces::msg::dds_::Time_"
    assert m.Quaternion() == m.Quaternion(0.0, 0.0, 0.0, 1.0)
    odom = m.Odometry()
    assert odom.pose.covariance == [0.0] * 36
    assert odom.pose.covariance is not m.Odometry().pose.covariance  # no shared defaults
    assert odom.header is not m.Odometry().header


@settings(max_examples=60, deadline=None)
@given(st.floats(-math.pi, math.pi))
def test_yaw_round_trip(yaw: float) -> None:
    q = m.yaw_to_quaternion(yaw)
    assert math.isclose(q.x**2 + q.y**2 + q.z**2 + q.w**2, 1.0, rel_tol=1e-12)
    back = m.quaternion_to_yaw(q)
    diff = math.remainder(back - yaw, math.tau)
    assert abs(diff) < 1e-12


@settings(max_examples=60, deadline=None)
@given(st.floats(-1e4, 1e4), st.floats(0.1, 10.0))
def test_yaw_wraps_and_ignores_scale(yaw: float, scale: float) -> None:
    q = m.yaw_to_quaternion(yaw)
    scaled = m.Quaternion(q.x * scale, q.y * scale, q.z * scale, q.w * scale)
    back = m.quaternion_to_yaw(scaled)
    assert -math.pi <= back <= math.pi
    assert abs(math.remainder(back - yaw, math.tau)) < 1e-9


def test_yaw_known_values() -> None:
    assert m.yaw_to_quaternion(0.0) == m.Quaternion()
    q = m.yaw_to_quaternion(math.pi / 2)
    assert math.isclose(q.z, math.sqrt(0.5)) and math.isclose(q.w, math.sqrt(0.5))
    assert math.isclose(m.quaternion_to_yaw(m.Quaternion(0.0, 0.0, 1.0, 0.0)), math.pi)
    # A pure roll has no yaw.
    assert m.quaternion_to_yaw(m.Quaternion(math.sin(0.3), 0.0, 0.0, math.cos(0.3))) == 0.0


@settings(max_examples=100, deadline=None)
@given(st.floats(-(2.0**31), 2.0**31 - 1.0, allow_nan=False))
def test_stamp_round_trip(seconds: float) -> None:
    t = m.stamp(seconds)
    assert 0 <= t.nanosec < m.NANOS_PER_SECOND
    assert -(2**31) <= t.sec <= 2**31 - 1
    assert abs(m.stamp_to_seconds(t) - seconds) <= 5e-10 + abs(seconds) * 1e-15
    assert m.to_cdr(t) == rosbags_cdr(t)


def test_stamp_known_values() -> None:
    assert m.stamp(0.0) == m.Time(0, 0)
    assert m.stamp(1.5) == m.Time(1, 500_000_000)
    assert m.stamp(-0.25) == m.Time(-1, 750_000_000)
    assert m.stamp(2.9999999999) == m.Time(3, 0)  # rounds up into the next second
    assert m.stamp_to_seconds(m.Time(-1, 750_000_000)) == -0.25
    for bad in (math.nan, math.inf, 2.0**31, -(2.0**31) - 1.0):
        with pytest.raises(ValueError):
            m.stamp(bad)


def test_missing_extra_message(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without cyclonedds, importing the messages module names the extra to install."""
    import importlib

    import lan2cb.ros2

    monkeypatch.setitem(sys.modules, "cyclonedds", None)
    monkeypatch.delitem(sys.modules, "lan2cb.ros2.messages")
    monkeypatch.delattr(lan2cb.ros2, "messages", raising=False)
    with pytest.raises(MissingExtraError) as info:
        importlib.import_module("lan2cb.ros2.messages")
    assert str(info.value) == "ROS 2 support needs the ros2 extra: pip install 'lan2cb[ros2]'"
    assert str(info.value) == INSTALL_HINT
    assert isinstance(info.value, Lan2cbError) and isinstance(info.value, ImportError)


def test_package_imports_without_cyclonedds() -> None:
    """``import lan2cb.ros2`` must not import cyclonedds (checked in a clean interpreter)."""
    code = (
        "import sys; sys.modules['cyclonedds'] = None\n"
        "import lan2cb.ros2\n"
        "try:\n    import lan2cb.ros2.messages\n"
        "except lan2cb.ros2.MissingExtraError as e:\n    print(e)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True
    )
    assert out.stdout.strip() == INSTALL_HINT


# -- Two processes over DDS on the loopback interface ----------------------------------------

DDS_SCRIPT = textwrap.dedent(
    """
    import sys, time
    from cyclonedds.core import Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration
    from lan2cb.ros2.messages import Twist, Vector3, to_cdr

    role, domain, limit = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    try:
        participant = DomainParticipant(domain)
    except Exception as exc:
        print("NO-DDS", exc, flush=True)
        sys.exit(77)
    topic = Topic(participant, "rt/robot0/cmd_vel", Twist)
    qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)))
    start = time.monotonic()
    if role == "read":
        reader = DataReader(participant, topic, qos=qos)
        print("READY", flush=True)
        while time.monotonic() - start < limit:
            for sample in reader.take(10):
                print("GOT", topic.typename, to_cdr(sample).hex(), flush=True)
                sys.exit(0)
            time.sleep(0.01)
        print("TIMEOUT", flush=True)
        sys.exit(1)
    writer = DataWriter(participant, topic, qos=qos)
    while time.monotonic() - start < limit:
        writer.write(Twist(Vector3(0.5, 0.0, 0.0), Vector3(0.0, 0.0, -1.25)))
        time.sleep(0.02)
    """
)


def test_twist_between_two_processes() -> None:
    """A Twist written on ``rt/robot0/cmd_vel`` in one process is read in another."""
    need_loopback_dds()
    domain = fresh_domain()
    env = {**os.environ, "CYCLONEDDS_URI": LOOPBACK_CONFIG}
    limit = "8"

    def spawn(role: str) -> subprocess.Popen[str]:
        return subprocess.Popen(
            [sys.executable, "-c", DDS_SCRIPT, role, str(domain), limit],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )

    reader = spawn("read")
    writer = spawn("write")
    try:
        out, err = reader.communicate(timeout=20)
    finally:
        writer.kill()
        writer.communicate()
        reader.kill()
    if reader.returncode == 77:
        pytest.skip(f"cannot create a Cyclone DDS participant here: {out.strip()} {err.strip()}")
    assert reader.returncode == 0, (out, err)
    expected = m.to_cdr(m.Twist(m.Vector3(0.5, 0.0, 0.0), m.Vector3(0.0, 0.0, -1.25)))
    assert f"GOT geometry_msgs::msg::dds_::Twist_ {expected.hex()}" in out
