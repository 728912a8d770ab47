"""The DDS side of lan2cb's ROS 2 support: a participant, topics, QoS, latest-sample reads.

ROS 2 nodes and lan2cb meet on DDS topics (``rt/<namespace>/<topic>``, see
:func:`lan2cb.ros2.fleet.dds_topic`). :class:`DdsLink` opens one Cyclone DDS participant on a
domain and creates the readers and writers of the ROS 2 message types in
:mod:`lan2cb.ros2.messages`, with the QoS the fleet file asks for.

Discovery: by default Cyclone DDS uses its own configuration (multicast on the default network
interface, or the file named by ``CYCLONEDDS_URI``), which is what ROS 2 robots on a lab network
use. ``loopback=True`` talks over ``127.0.0.1`` only (unicast discovery, no multicast, nothing
leaves the machine): for both ends on one machine, as in the tests.
"""

from __future__ import annotations

import os
import threading
from typing import Any, Literal

from lan2cb.errors import FleetError
from lan2cb.ros2 import require_cyclonedds

require_cyclonedds()

from cyclonedds.core import DDSException, Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.internal import InvalidSample  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

__all__ = ["LOOPBACK_CONFIG", "DdsLink", "qos"]

LOOPBACK_CONFIG = (
    '<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface name="lo"/>'
    "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"
    "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>"
    '<Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
)
"""Cyclone DDS configuration for unicast discovery on 127.0.0.1 only (no multicast)."""

Reliability = Literal["reliable", "best_effort"]


def qos(reliability: Reliability, depth: int) -> Qos:
    """A DDS QoS: ``reliable`` or ``best_effort``, keep-last ``depth``, volatile (the ROS 2
    defaults: commands reliable depth 10, sensor data best-effort depth 5)."""
    rel = (
        Policy.Reliability.Reliable(duration(milliseconds=100))
        if reliability == "reliable"
        else Policy.Reliability.BestEffort
    )
    return Qos(rel, Policy.History.KeepLast(int(depth)), Policy.Durability.Volatile)


_CONFIG_LOCK = threading.Lock()
"""Serialises participant creation while ``CYCLONEDDS_URI`` is set for it."""


def _participant(domain: int, config: str | None) -> DomainParticipant:
    """A participant on ``domain``; with ``config``, the domain is configured by it when this is
    the process's first participant on the domain (Cyclone reads ``CYCLONEDDS_URI`` when it
    creates a domain; later participants join the domain as configured). The domain is implicit:
    it goes away with its last participant, so it can be opened again with another config."""
    if config is None:
        return DomainParticipant(domain)
    with _CONFIG_LOCK:
        before = os.environ.get("CYCLONEDDS_URI")
        os.environ["CYCLONEDDS_URI"] = config
        try:
            return DomainParticipant(domain)
        finally:
            if before is None:
                del os.environ["CYCLONEDDS_URI"]
            else:
                os.environ["CYCLONEDDS_URI"] = before


class DdsLink:
    """One DDS participant on ``domain`` with the readers and writers created through it.

    Args:
        domain: the DDS domain id (0-232; ROS 2's ``ROS_DOMAIN_ID``).
        loopback: talk over 127.0.0.1 only (:data:`LOOPBACK_CONFIG`).

    Raises:
        FleetError: Cyclone DDS could not create the participant (the message says why).

    Example:
        link = DdsLink(7, loopback=True)
        cmd = link.writer("rt/robot0/cmd_vel", Twist, "reliable", 10)
    """

    def __init__(self, domain: int, *, loopback: bool = False) -> None:
        self.domain_id = int(domain)
        self.loopback = bool(loopback)
        self._lock = threading.Lock()
        try:
            self.participant = _participant(self.domain_id, LOOPBACK_CONFIG if loopback else None)
        except DDSException as exc:
            where = " (loopback)" if loopback else ""
            raise FleetError(f"cannot start DDS on domain {self.domain_id}{where}: {exc}") from None
        self._topics: dict[str, Topic] = {}

    def _topic(self, name: str, msg_type: type) -> Topic:
        topic = self._topics.get(name)
        if topic is None:
            topic = self._topics[name] = Topic(self.participant, name, msg_type)
        return topic

    def writer(self, name: str, msg_type: type, reliability: Reliability, depth: int) -> DataWriter:
        """A writer of ``msg_type`` samples on the DDS topic ``name``."""
        return DataWriter(
            self.participant, self._topic(name, msg_type), qos=qos(reliability, depth)
        )

    def reader(self, name: str, msg_type: type, reliability: Reliability, depth: int) -> DataReader:
        """A reader of ``msg_type`` samples on the DDS topic ``name``."""
        return DataReader(
            self.participant, self._topic(name, msg_type), qos=qos(reliability, depth)
        )

    def write(self, writer: DataWriter, sample: Any) -> None:
        """Write one sample (serialised with other writes of this link: safe from two threads).

        Raises:
            FleetError: DDS refused the write (a reliable writer blocked past its limit).
        """
        try:
            with self._lock:
                writer.write(sample)
        except DDSException as exc:
            raise FleetError(f"DDS write on {writer.topic.name} failed: {exc}") from None

    @staticmethod
    def wait_for_acks(writer: DataWriter, timeout_ns: int) -> bool:
        """Wait until the writer's samples are acknowledged; False on timeout or a DDS error."""
        try:
            return bool(writer.wait_for_acks(timeout_ns))
        except DDSException:
            return False

    @staticmethod
    def latest(reader: DataReader) -> Any | None:
        """The newest data sample waiting in ``reader`` (all waiting samples are taken), or None.
        Samples that only say an instance went away (a writer left) carry no data and are skipped."""
        newest = None
        while True:
            samples = reader.take(64)
            if not samples:
                return newest
            for sample in samples:
                if not isinstance(sample, InvalidSample):
                    newest = sample

    def close(self) -> None:
        """Delete the participant and everything created through it."""
        participant = getattr(self, "participant", None)
        if participant is not None:
            self._topics.clear()
            del self.participant
            participant.__del__()  # cyclonedds entities are deleted with their Python object
