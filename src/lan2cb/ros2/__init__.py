"""ROS 2 over DDS, without a ROS installation (issue 11).

ROS 2 robots talk DDS: a ROS 2 topic ``/<namespace>/<topic>`` is the DDS topic
``rt/<namespace>/<topic>``, its type is named ``<pkg>::msg::dds_::<Type>_`` (for example
``geometry_msgs::msg::dds_::Twist_``), and samples are serialized as XCDR1 ("plain CDR").
This package speaks that directly with Eclipse Cyclone DDS's Python binding (``cyclonedds``),
which is the optional ``ros2`` extra: ``pip install 'lan2cb[ros2]'``.

* :mod:`lan2cb.ros2.messages`: the ROS 2 message types lan2cb needs (``Twist``, ``Odometry``,
  ``PoseStamped``, ...) as Cyclone IDL structs carrying the ROS 2 DDS type names, plus
  yaw/quaternion and time-stamp helpers.

Importing this package never imports ``cyclonedds``; importing :mod:`lan2cb.ros2.messages`
without it raises :class:`MissingExtraError` with the install command.
"""

from __future__ import annotations

import importlib

from lan2cb.errors import Lan2cbError

__all__ = ["INSTALL_HINT", "MissingExtraError", "require_cyclonedds"]

INSTALL_HINT = "ROS 2 support needs the ros2 extra: pip install 'lan2cb[ros2]'"
"""The message of :class:`MissingExtraError` when ``cyclonedds`` is not installed."""


class MissingExtraError(Lan2cbError, ImportError):
    """An optional extra that a feature needs is not installed (also an ``ImportError``)."""


def require_cyclonedds() -> None:
    """Check that ``cyclonedds`` can be imported.

    Raises:
        MissingExtraError: ``cyclonedds`` is missing (or broken); the message says
            ``ROS 2 support needs the ros2 extra: pip install 'lan2cb[ros2]'``.
    """
    try:
        importlib.import_module("cyclonedds")
        importlib.import_module("cyclonedds.idl")
    except ImportError as exc:
        raise MissingExtraError(INSTALL_HINT) from exc
