"""The scene messages of :mod:`lan2cb.viz.scene` as ROS 2 messages, for the MCAP export.

:mod:`lan2cb.viz.scene` builds Foxglove messages (``foxglove-sdk``'s ``foxglove.messages``, which
encode as protobuf). A recording that also carries protobuf (or JSON) channels is refused by the
ROS 2 readers: rosbags stops at the first non-ROS schema, and rosbag2's reader (``ros2 bag play``)
requires one serialization format for every topic. So the export writes the same messages in
Foxglove's ROS 2 flavour, the ``foxglove_msgs`` package (``foxglove_msgs/msg/SceneUpdate``, ...),
which Foxglove's panels take like the protobuf ones and which are CDR like every other channel:

* :func:`foxglove_msg_fields` makes the ``foxglove_msgs`` definitions at run time from the SDK's
  own protobuf schemas (each message's ``FileDescriptorSet``), mapped the way Foxglove makes its
  ROS 2 package from the same schemas (:func:`ros_fields`), so the SDK is their one source.
* :func:`ros_message` turns a ``foxglove.messages`` object into ``(datatype, dict)``: its protobuf
  bytes are decoded with the message's own schema and walked into the plain dict that
  ``mcap-ros2-support`` encodes; the fields have the same names in both flavours (lower case in
  ROS 2), the times become ``builtin_interfaces`` ``{sec, nanosec}`` and the enums their numbers
  (which are the ``foxglove_msgs`` constants).
* :func:`tree_ros` turns a ``/tree`` message (:func:`lan2cb.viz.scene.tree_message`, JSON in the
  live view) into a ``lan2cb_msgs/msg/Tree``: the same fields as
  :data:`~lan2cb.viz.scene.TREE_SCHEMA`, typed (:data:`TREE_MSG_FIELDS`), so Foxglove can plot a
  node's status.
* :func:`tree_of` and :func:`log_line` make the ``/tree`` message and the ``/log`` line of a
  session event; the line is the report's (:func:`lan2cb.viz.report.event_text`, as the live
  view's ``/log`` says it) at the live view's level (:func:`lan2cb.viz.scene.event_level`).

Needs ``foxglove-sdk`` (the builders and the schemas) and ``protobuf`` (the decoding).
"""

from __future__ import annotations

import functools
from collections import defaultdict
from collections.abc import Iterable
from typing import Any

from ..viz.report import event_text
from ..viz.scene import event_level, tree_message
from ..wording import plural
from . import INSTALL_HINT, MissingExtraError

__all__ = [
    "SCENE_MESSAGES",
    "TREE_MSG_FIELDS",
    "TREE_TYPE",
    "foxglove_msg_fields",
    "log_line",
    "require_scene",
    "ros_fields",
    "ros_message",
    "tree_of",
    "tree_ros",
]

SCENE_MESSAGES = ("SceneUpdate", "FrameTransforms", "PosesInFrame", "Log")
"""The ``foxglove.messages`` classes the export writes (their parts come with them)."""

TREE_MSG_FIELDS: dict[str, str] = {
    "lan2cb_msgs/TreeNode": "int32 idx\nstring node_type\nstring task_name\nstring status\n"
    "int32[] robot_ids",
    "lan2cb_msgs/Tree": "float64 time\nlan2cb_msgs/TreeNode[] nodes\nstring text",
}
"""``<pkg>/<Type>`` -> ``.msg`` fields of the ``/tree`` messages (lan2cb's own types)."""

TREE_TYPE = "lan2cb_msgs/msg/Tree"

_FALLBACK_TEXT = {
    "run_start": "run started: mission {mission}, seed {seed}",
    "shield": "safety shield stepped in: {interventions}",
}
"""The ``/log`` line of the run events the report leaves out (:func:`log_line`)."""

_SCALARS = {"DOUBLE": "float64", "FLOAT": "float32", "BOOL": "bool", "STRING": "string",
            "UINT32": "uint32", "FIXED32": "uint32", "INT32": "int32", "BYTES": "uint8"}  # fmt: skip
"""Protobuf scalar type (``FieldDescriptor.TYPE_<name>``) -> ROS 2 type (``bytes``: ``uint8[]``)."""
_ROS_EQUIVALENTS = {
    "google.protobuf.Timestamp": "builtin_interfaces/Time",
    "google.protobuf.Duration": "builtin_interfaces/Duration",
    "foxglove.Vector3": "geometry_msgs/Vector3",
    "foxglove.Quaternion": "geometry_msgs/Quaternion",
    "foxglove.Pose": "geometry_msgs/Pose",
    "foxglove.Point3": "geometry_msgs/Point",
}
"""Protobuf messages that are standard ROS 2 messages in ``foxglove_msgs`` (not its own)."""
_TIMES = frozenset({"google.protobuf.Timestamp", "google.protobuf.Duration"})
_CLASSES: dict[type, tuple[str, type]] = {}
"""SDK message class -> (ROS 2 datatype, protobuf message class)."""


def require_scene() -> None:
    """Check that the scene can be built and converted.

    Raises:
        MissingExtraError: ``foxglove-sdk`` or ``protobuf`` is missing (the ros2 extra's hint).
    """
    try:
        import foxglove.messages  # noqa: F401
        from google.protobuf import descriptor_pool  # noqa: F401
    except ImportError as exc:
        raise MissingExtraError(INSTALL_HINT) from exc


def _descriptor(sdk_class: type) -> Any:
    """The protobuf descriptor of an SDK message class, from its own schema."""
    from google.protobuf import descriptor_pb2, descriptor_pool

    schema = sdk_class.get_schema()
    pool = descriptor_pool.DescriptorPool()
    for proto in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.Add(proto)
    return pool.FindMessageTypeByName(schema.name)


def _repeated(field: Any) -> bool:
    flag = getattr(field, "is_repeated", None)  # protobuf 7 has no label
    return bool(flag) if flag is not None else field.label == field.LABEL_REPEATED


def _ros_type(field: Any) -> str:
    """The ROS 2 type of a protobuf field, ``[]`` for a repeated one (enums: ``uint8``)."""
    kind = field.message_type
    if kind is not None:
        full = kind.full_name
        if full in _ROS_EQUIVALENTS:
            name = _ROS_EQUIVALENTS[full]
        elif full.startswith("foxglove."):
            name = f"foxglove_msgs/{kind.name}"
        else:
            raise ValueError(f"{field.full_name}: no ROS 2 type for {full}")
    elif field.enum_type is not None:
        name = "uint8"
    else:
        from google.protobuf.descriptor import FieldDescriptor

        scalar = {getattr(FieldDescriptor, f"TYPE_{s}"): s for s in _SCALARS}.get(field.type)
        if scalar is None:
            raise ValueError(f"{field.full_name}: no ROS 2 type for protobuf type {field.type}")
        name = _SCALARS[scalar]
        if scalar == "BYTES":
            if _repeated(field):
                raise ValueError(f"{field.full_name}: repeated bytes have no ROS 2 type")
            return "uint8[]"
    return f"{name}[]" if _repeated(field) else name


def ros_fields(descriptor: Any) -> str:
    """The ROS 2 ``.msg`` fields of a ``foxglove`` protobuf message, as Foxglove's
    ``foxglove_msgs`` has them (without comments).

    The mapping of Foxglove's schema generator (``foxglove/schemas``, ``generateRos.ts``), which
    makes the ``.proto`` and the ROS 2 ``.msg`` files from the same field list: the fields in their
    order in the schema (the descriptor's order, not the field numbers, which some schemas give
    out of order), the names in lower case; ``double`` -> ``float64``, ``float`` -> ``float32``,
    ``uint32`` and ``fixed32`` -> ``uint32``, ``bytes`` -> ``uint8[]``, repeated -> ``[]``; the
    protobuf times, ``Vector3``, ``Quaternion``, ``Pose`` and ``Point3`` their standard ROS 2
    twins (:data:`_ROS_EQUIVALENTS`), any other ``foxglove.X`` ``foxglove_msgs/X``; an enum field
    ``uint8``, after one ``uint8 NAME=number`` constant per value (once per enum).

    The protobuf schemas do not say a fixed array length (``float64[9] k`` of
    ``CameraCalibration`` becomes ``float64[] k``); no message the export writes has one.

    Raises:
        ValueError: a field with no ROS 2 type (another scalar, repeated bytes, a foreign
            message), an enum value out of ``uint8`` or one constant name in two enums.
    """
    lines: list[str] = []
    enums: set[str] = set()
    constants: set[str] = set()
    for field in descriptor.fields:
        enum = field.enum_type
        if enum is not None and enum.full_name not in enums:
            enums.add(enum.full_name)
            for value in enum.values:
                if not 0 <= value.number <= 255 or value.name in constants:
                    raise ValueError(f"{enum.full_name}.{value.name}: not a uint8 constant")
                constants.add(value.name)
                lines.append(f"uint8 {value.name}={value.number}")
        lines.append(f"{_ros_type(field)} {field.name.lower()}")
    return "\n".join(lines)


def _definitions(descriptor: Any, out: dict[str, str]) -> None:
    """``out`` with the ``foxglove_msgs`` definition of ``descriptor`` and of those it uses."""
    name = f"foxglove_msgs/{descriptor.name}"
    if descriptor.full_name in _ROS_EQUIVALENTS or name in out:
        return
    out[name] = ros_fields(descriptor)
    for field in descriptor.fields:
        if field.message_type is not None:
            _definitions(field.message_type, out)


def foxglove_msg_fields(names: Iterable[str] = SCENE_MESSAGES) -> dict[str, str]:
    """``foxglove_msgs/<Type>`` -> ``.msg`` fields of the ``foxglove.messages`` classes
    ``names`` and of every Foxglove message they use, made from the SDK's protobuf schemas
    (:func:`ros_fields`; not the standard ROS 2 types they use). Made once per ``names``.

    Raises:
        MissingExtraError: ``foxglove-sdk`` or ``protobuf`` is missing.

    Example:
        foxglove_msg_fields()["foxglove_msgs/Log"]  # "builtin_interfaces/Time timestamp\n..."
    """
    return dict(_made_fields(tuple(names)))


@functools.cache
def _made_fields(names: tuple[str, ...]) -> dict[str, str]:
    require_scene()
    from foxglove import messages

    out: dict[str, str] = {}
    for name in names:
        _definitions(_descriptor(getattr(messages, name)), out)
    return out


def _protobuf_class(message: Any) -> tuple[str, type]:
    """The ROS 2 datatype and the protobuf class of an SDK message (made once per class)."""
    kind = type(message)
    known = _CLASSES.get(kind)
    if known is None:
        from google.protobuf import message_factory

        descriptor = _descriptor(kind)
        if descriptor.full_name in _ROS_EQUIVALENTS or not descriptor.full_name.startswith(
            "foxglove."
        ):
            raise KeyError(f"{descriptor.full_name}: not a foxglove_msgs message")
        known = (
            f"foxglove_msgs/msg/{descriptor.name}",
            message_factory.GetMessageClass(descriptor),
        )
        _CLASSES[kind] = known
    return known


def _plain(message: Any) -> dict[str, Any]:
    """A decoded protobuf message as the dict of its ROS 2 twin (unset sub-messages left out,
    so that they take the ROS 2 defaults)."""
    out: dict[str, Any] = {}
    for field in message.DESCRIPTOR.fields:
        value, name = getattr(message, field.name), field.name.lower()
        kind = field.message_type
        if kind is None:
            if _repeated(field):
                out[name] = list(value)
            else:
                out[name] = list(value) if isinstance(value, bytes) else value
        elif _repeated(field):
            out[name] = [_sub(kind.full_name, v) for v in value]
        elif message.HasField(field.name):
            out[name] = _sub(kind.full_name, value)
    return out


def _sub(full_name: str, value: Any) -> dict[str, Any]:
    if full_name in _TIMES:
        return {"sec": int(value.seconds), "nanosec": int(value.nanos)}
    return _plain(value)


def ros_message(message: Any) -> tuple[str, dict[str, Any]]:
    """A ``foxglove.messages`` object as ``(ROS 2 datatype, dict)``, e.g.
    ``("foxglove_msgs/msg/SceneUpdate", {"deletions": [], "entities": [...]})``; its definition
    is in :func:`foxglove_msg_fields` when the class is one of :data:`SCENE_MESSAGES` or one of
    their parts.

    Raises:
        KeyError: a message that is no ``foxglove_msgs`` one (a ``Pose``: ``geometry_msgs``).

    Example:
        datatype, msg = ros_message(world_scene(world, 0.0))
    """
    datatype, cls = _protobuf_class(message)
    return datatype, _plain(cls.FromString(message.encode()))


def tree_ros(tree: dict[str, Any]) -> dict[str, Any]:
    """A ``/tree`` message (:func:`lan2cb.viz.scene.tree_message`) as a ``lan2cb_msgs/msg/Tree``
    dict (a node without an index gets -1, missing texts "")."""
    nodes = [
        {
            "idx": int(n["idx"]) if isinstance(n.get("idx"), int) else -1,
            "node_type": str(n.get("node_type") or ""),
            "task_name": str(n.get("task_name") or ""),
            "status": str(n.get("status") or ""),
            "robot_ids": [r for r in n.get("robot_ids") or [] if isinstance(r, int)],
        }
        for n in tree.get("nodes") or []
    ]
    return {
        "time": float(tree.get("time") or 0.0),
        "nodes": nodes,
        "text": str(tree.get("text") or ""),
    }


def tree_of(event: dict[str, Any], t: float) -> dict[str, Any] | None:
    """The ``/tree`` message of a tree event (None for tree data that is no tree of dicts)."""
    data, text = event.get("tree"), event.get("text")
    if not isinstance(data, dict):
        return None
    try:
        return tree_message(data, str(text or ""), t)
    except (AttributeError, TypeError):  # a damaged node (no dict, children no list)
        return None


def log_line(event: dict[str, Any]) -> tuple[str, str] | None:
    """The ``/log`` level (``info``, ``warning``, ``error``) and line of a run event, as the live
    view logs it: the report's line (:func:`lan2cb.viz.report.event_text`, ``node 2 started: herd
    the sheep (robots 0, 1)``) at :func:`lan2cb.viz.scene.event_level`.

    The report leaves out ``run_start`` and ``shield`` (and so does the live view's ``/log``); the
    recording gives them a line of its own (:data:`_FALLBACK_TEXT`: the mission and seed, the
    safety shield's interventions), used only while the report has none, so that every event
    of ``/lan2cb/events`` has its ``/log`` line. None for an event with neither.
    """
    text = event_text(event)
    if text is None:
        text = _fallback_text(event)
    return None if text is None else (event_level(str(event.get("event"))), text)


def _fallback_text(event: dict[str, Any]) -> str | None:
    template = _FALLBACK_TEXT.get(str(event.get("event")))
    if template is None:
        return None
    fields: dict[str, str] = defaultdict(str, {k: str(v) for k, v in event.items()})
    shield = event.get("interventions")
    if isinstance(shield, dict):
        parts = []
        for key, count in shield.items():  # "<robot>:<reason>" -> steps in the last second
            robot, _, why = str(key).partition(":")
            steps = plural(count, "step") if isinstance(count, int) else f"{count} steps"
            parts.append(f"robot {robot} {why} ({steps})")
        fields["interventions"] = ", ".join(parts)
    return template.format_map(fields)
