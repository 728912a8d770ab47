"""A run folder as a ROS 2 recording: an MCAP file that Foxglove, ``ros2 bag`` and rosbags read,
and that shows the mission in Foxglove's 3D panel (the arena, the regions, the robots moving).

:func:`export_mcap` turns a run folder's ``mission.yaml``, ``trajectory.npz`` and ``session.jsonl``
into MCAP (profile ``ros2``, every channel CDR, schemas in ROS 2 ``.msg`` text as ``ros2 bag``
writes them). Every message is logged at the simulated time it describes (nanoseconds since the
run started), and its stamp is that same time.

The ROS 2 channels:

* ``/<robot namespace>/odom`` (``nav_msgs/msg/Odometry``): each robot at each recorded frame;
  ``header.frame_id`` ``odom``, ``child_frame_id`` ``<namespace>/base_link``, the planar pose
  (``z = 0``, the heading as a yaw quaternion) and the velocity in the robot's body frame (the
  finite difference to the previous frame, rotated by minus the heading; zero at frame 0).
* ``/object<id>/pose`` (``geometry_msgs/msg/PoseStamped``): each object at each frame.
* ``/lan2cb/status`` (``std_msgs/msg/String``): one compact JSON text per ``tree`` event of the
  session log: ``{"t", "why", "statuses": {idx: status}, "text"}``.
* ``/lan2cb/events`` (``std_msgs/msg/String``): the session log's line of each run event
  (:data:`RUN_EVENTS`; LLM exchanges, the configuration and the analysis are left out).

The scene channels, the topics and messages of the live view (:mod:`lan2cb.viz.scene`, frame
``world``), so that a recording looks like the live run:

* ``/world`` and ``/bodies`` (``foxglove_msgs/msg/SceneUpdate``): the arena, the regions (with
  their names) and the obstacles; the robots and objects, each locked to its frame. Written at
  t = 0 and again every :data:`SCENE_EVERY_S` simulated seconds, so that a viewer seeking into the
  middle of a long run has them.
* ``/tf`` (``foxglove_msgs/msg/FrameTransforms``): ``world`` -> ``robot<id>`` and
  ``object<id>`` at each frame; ``/robots/poses`` and ``/objects/poses``
  (``foxglove_msgs/msg/PosesInFrame``) at each frame (the latter when the world has objects).
* ``/tree`` (``lan2cb_msgs/msg/Tree``): the behavior tree's nodes and statuses and its text at
  each ``tree`` event (the live view's JSON ``/tree``, typed: :mod:`.scene_msgs`).
* ``/log`` (``foxglove_msgs/msg/Log``): one readable line per run event at its level, as the live
  view logs it (the report's line of the event, faults and errors ``ERROR``, code-gate rejections
  ``WARNING``; ``run_start`` and ``shield``, which the live view leaves out, have a line of their
  own: :func:`.scene_msgs.log_line`), for Foxglove's Log panel.

Why ROS 2 messages for the scene, not the protobuf the live view sends: rosbags refuses a whole
MCAP file that has one protobuf or JSON-schema schema (it reads every schema as ROS text), and
rosbag2 (``ros2 bag play``) refuses a bag whose topics have different serialization formats. So
the scene goes in Foxglove's ROS 2 flavour of the same schemas (``foxglove_msgs``, which
Foxglove's panels read like the protobuf ones; its definitions made from the SDK's protobuf
schemas): the builders' messages are converted field by field (:func:`.scene_msgs.ros_message`)
and everything is written by one ``mcap_ros2.writer.Writer``, with no second writer and no
private API. ``ros2 bag play`` publishes the scene topics where the ``foxglove_msgs`` package is
installed (``lan2cb_msgs`` is not a ROS package: ``/tree`` is for viewers and readers with the
definition, which the file holds).

The session log is redacted as it is written, and every text is redacted again as it is exported
(the secrets of the exporting environment, in clear or escaped): the status and event texts, the
tree, the log lines and the scene's names, so no secret reaches the recording.

The export needs the ``ros2`` extra's ``mcap``, ``mcap-ros2-support`` and ``foxglove-sdk``, and
``protobuf``; not ``cyclonedds``.
"""

from __future__ import annotations

import contextlib
import heapq
import json
import math
import os
import zipfile
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import Lan2cbError
from ..llm.redact import known_secrets, redact, redact_data, secret_values
from ..mission import load_mission
from ..runtime.folder import RunFiles
from ..sim import Trajectory
from ..viz import scene
from ..world.model import World
from . import INSTALL_HINT, MissingExtraError
from .scene_msgs import (
    TREE_MSG_FIELDS,
    TREE_TYPE,
    foxglove_msg_fields,
    log_line,
    require_scene,
    ros_message,
    tree_of,
    tree_ros,
)

__all__ = [
    "MSG_FIELDS",
    "RUN_EVENTS",
    "SCENE_EVERY_S",
    "ExportSummary",
    "export_mcap",
    "message_definition",
]

NANOS = 1_000_000_000
_INT32_MAX = 2**31 - 1

MSG_FIELDS: dict[str, str] = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec",
    "builtin_interfaces/Duration": "int32 sec\nuint32 nanosec",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id",
    "std_msgs/String": "string data",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Pose": "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation",
    "geometry_msgs/PoseStamped": "std_msgs/Header header\ngeometry_msgs/Pose pose",
    "geometry_msgs/PoseWithCovariance": "geometry_msgs/Pose pose\nfloat64[36] covariance",
    "geometry_msgs/Twist": "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular",
    "geometry_msgs/TwistWithCovariance": "geometry_msgs/Twist twist\nfloat64[36] covariance",
    "nav_msgs/Odometry": "std_msgs/Header header\nstring child_frame_id\n"
    "geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist",
    **TREE_MSG_FIELDS,
}
"""The fields of the ROS 2 message types the export writes (``<pkg>/<Type>`` -> its ``.msg`` text
without comments), but for ``foxglove_msgs``: those are made from the ``foxglove-sdk`` schemas
when needed (:func:`.scene_msgs.foxglove_msg_fields`); see :func:`message_definition`."""

SCENE_EVERY_S = 10.0
"""Simulated seconds between two writings of ``/world`` and ``/bodies`` (the first at 0)."""

RUN_EVENTS = frozenset(
    {"run_start", "start", "finish", "trigger", "replan", "fault", "shield", "mission_finished",
     "run_end", "error", "gate_failure", "deploy"}
)  # fmt: skip
"""The session events written to ``/lan2cb/events`` and ``/log`` (``tree`` events go to
``/lan2cb/status`` and ``/tree``)."""

_SEPARATOR = "=" * 80
_ODOM, _POSE, _STRING = (
    "nav_msgs/msg/Odometry",
    "geometry_msgs/msg/PoseStamped",
    "std_msgs/msg/String",
)
_SCENE_UPDATE, _TRANSFORMS, _POSES, _LOG = (
    "foxglove_msgs/msg/SceneUpdate",
    "foxglove_msgs/msg/FrameTransforms",
    "foxglove_msgs/msg/PosesInFrame",
    "foxglove_msgs/msg/Log",
)
_STATUS_TOPIC, _EVENTS_TOPIC = "/lan2cb/status", "/lan2cb/events"
_ZEROS36 = [0.0] * 36


def message_definition(datatype: str) -> str:
    """The full ROS 2 message definition of ``datatype`` (``nav_msgs/msg/Odometry``), as
    ``ros2 bag`` stores it in MCAP: its fields, then each type it uses once, depth first, each after
    a line of 80 ``=`` and a ``MSG: <pkg>/<Type>`` line.

    Raises:
        KeyError: ``datatype`` (or a type it uses) is neither in :data:`MSG_FIELDS` nor a
            ``foxglove_msgs`` type of :func:`.scene_msgs.foxglove_msg_fields`.
        MissingExtraError: a ``foxglove_msgs`` type without ``foxglove-sdk`` or ``protobuf``.
    """
    pkg, *_, name = datatype.split("/")
    root = f"{pkg}/{name}"
    fields = MSG_FIELDS | foxglove_msg_fields() if pkg == "foxglove_msgs" else MSG_FIELDS
    order: list[str] = []

    def visit(kind: str) -> None:
        for line in fields[kind].splitlines():
            used = line.split()[0].split("[")[0]
            if "/" in used and used not in order:
                order.append(used)
                visit(used)

    visit(root)
    parts = [fields[root]] + [f"{_SEPARATOR}\nMSG: {k}\n{fields[k]}" for k in order]
    return "\n".join(parts) + "\n"


@dataclass
class ExportSummary:
    """What :func:`export_mcap` wrote."""

    path: Path
    """The MCAP file."""
    messages: dict[str, int] = field(default_factory=dict)
    """Topic -> number of messages, in the order the topics first appear."""
    duration_s: float = 0.0
    """Simulated seconds from the first message to the last."""

    @property
    def total(self) -> int:
        """All messages."""
        return sum(self.messages.values())


def _default_namespace(robot_id: int) -> str:
    return f"robot{robot_id}"


def export_mcap(
    run_dir: str | Path,
    out: str | Path,
    *,
    namespace_of: Callable[[int], str] | None = None,
    secrets: Iterable[str] | None = None,
) -> ExportSummary:
    """Write a run folder as a ROS 2 MCAP recording (see the module docstring for the topics).

    The file is written next to ``out`` under a temporary name and renamed when complete, so an
    error or Ctrl-C never leaves a partial file under ``out``; an existing ``out`` is replaced.

    Args:
        run_dir: a run folder written by ``lan2cb run`` (with ``trajectory.npz``).
        out: the ``.mcap`` file to write (its folder must exist).
        namespace_of: robot id -> its ROS 2 namespace (default ``robot<id>``).
        secrets: the secret values redacted from every text written (the environment's when
            None), in clear or escaped, on top of the session log's own redaction.

    Returns:
        The file, the number of messages per topic and the simulated duration.

    Raises:
        MissingExtraError: ``mcap``, ``mcap-ros2-support``, ``foxglove-sdk`` or ``protobuf`` is
            not installed.
        Lan2cbError: not a run folder, a missing or unreadable ``trajectory.npz`` or
            ``session.jsonl``, a ``mission.yaml`` that does not load or whose robots and objects
            are not the trajectory's, or ``out`` cannot be written (one line naming the file).

    Example:
        summary = export_mcap("runs/C01", "c01.mcap")
    """
    writer_cls = _mcap_writer()
    files = RunFiles(Path(run_dir))
    target = Path(out)
    events = _read_events(files)
    traj = _read_trajectory(files.trajectory)
    world = _read_world(files, traj)
    _check_target(target)
    ns_of = namespace_of or _default_namespace
    spaces = [ns_of(int(rid)).strip("/") for rid in traj.robot_ids]
    frame_ns = _frame_nanos(traj, files.trajectory)
    values = secret_values(known_secrets() if secrets is None else secrets)
    end = frame_ns[-1] if frame_ns else 0
    # three streams in time order, merged; at equal times: session, scene, then the frame
    messages = heapq.merge(_session_messages(events, values), _scene_messages(world, end, values),
                           _frame_messages(traj, frame_ns, spaces), key=lambda m: m[0])  # fmt: skip
    counts: dict[str, int] = {}
    span: list[int] = []  # the earliest and latest log times written
    tmp = target.with_name(f".{target.name}.{os.getpid()}.partial")
    try:
        with tmp.open("xb") as stream:
            writer = writer_cls(stream)
            schemas: dict[str, Any] = {}
            for ns, topic, schema, msg in messages:
                if schema not in schemas:
                    schemas[schema] = writer.register_msgdef(schema, message_definition(schema))
                sequence = counts.get(topic, 0)
                writer.write_message(topic, schemas[schema], msg, log_time=ns, publish_time=ns,
                                     sequence=sequence)  # fmt: skip
                counts[topic] = sequence + 1
                span[:] = [min(span[0], ns), max(span[1], ns)] if span else [ns, ns]
            writer.add_metadata("lan2cb", redact_data(_metadata(files, traj, events), values))
            writer.finish()
        os.replace(tmp, target)
    except OSError as exc:
        raise Lan2cbError(f"{target}: cannot write the recording: {exc.strerror or exc}") from None
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()
    duration = (span[1] - span[0]) / NANOS if span else 0.0
    return ExportSummary(target, counts, duration)


def _mcap_writer() -> Any:
    """``mcap_ros2.writer.Writer``, or :class:`MissingExtraError` with the install hint."""
    try:
        from mcap_ros2.writer import Writer
    except ImportError as exc:
        raise MissingExtraError(INSTALL_HINT) from exc
    require_scene()
    return Writer


def _read_events(files: RunFiles) -> list[tuple[str, dict[str, Any]]]:
    """The session log's events with their lines; a torn last line (a killed run) is skipped."""
    root = files.root
    if not root.is_dir():
        raise Lan2cbError(f"{root}: not a run folder (no such folder)")
    missing = [p.name for p in (files.session, files.result, files.mission) if not p.is_file()]
    if missing:
        raise Lan2cbError(f"{root}: not a run folder ({', '.join(missing)} missing)")
    if not files.trajectory.is_file():
        raise Lan2cbError(
            f"{files.trajectory}: missing (the run never started simulating), nothing to export"
        )
    try:
        lines = files.session.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        raise Lan2cbError(f"{files.session}: cannot read the session log: {reason}") from None
    numbered = [(n, line.strip()) for n, line in enumerate(lines, 1) if line.strip()]
    events = []
    for k, (n, line) in enumerate(numbered):
        try:
            event = json.loads(line)
        except json.JSONDecodeError:
            if k == len(numbered) - 1:
                break
            raise Lan2cbError(f"{files.session}: line {n} is not JSON") from None
        if not isinstance(event, dict) or not isinstance(event.get("event"), str):
            raise Lan2cbError(f"{files.session}: line {n} is not a session event")
        events.append((line, event))
    return events


def _read_world(files: RunFiles, traj: Trajectory) -> World:
    """The run's world, from its ``mission.yaml`` (as ``lan2cb replay`` loads it), checked to
    have the trajectory's robots and objects."""
    world = load_mission(files.mission).world  # ValidationError: one line naming the file
    robots, objects = [r.id for r in world.robots], [o.id for o in world.objects]
    if sorted(robots) != sorted(traj.robot_ids) or sorted(objects) != sorted(traj.object_ids):
        raise Lan2cbError(
            f"{files.mission}: its robots and objects are not those of {files.trajectory.name} "
            f"({len(robots)} and {len(objects)} against {len(traj.robot_ids)} and "
            f"{len(traj.object_ids)}, or other ids)"
        )
    return world


def _read_trajectory(path: Path) -> Trajectory:
    """The run's trajectory (a file that is no ``.npz`` archive is refused up front)."""
    try:
        with path.open("rb") as f:
            magic = f.read(4)
    except OSError as exc:
        raise Lan2cbError(f"{path}: cannot read trajectory: {exc.strerror or exc}") from None
    if magic != b"PK\x03\x04":
        raise Lan2cbError(f"{path}: not a trajectory file (not an .npz archive)")
    try:
        return Trajectory.load(path)  # OSError and ValueError become Lan2cbError there
    except (zipfile.BadZipFile, EOFError, KeyError, TypeError) as exc:
        raise Lan2cbError(f"{path}: cannot read trajectory: {exc}") from None


def _frame_nanos(traj: Trajectory, path: Path) -> list[int]:
    """Each frame's time in integer nanoseconds (checked finite, non-negative, int32 seconds)."""
    times = traj.times
    if times.size and not (np.all(np.isfinite(times)) and times.min() >= 0.0):
        raise Lan2cbError(f"{path}: frame times must be finite and not negative")
    if times.size and times.max() > _INT32_MAX:
        raise Lan2cbError(f"{path}: frame times beyond {_INT32_MAX} s")
    return [round(float(t) * NANOS) for t in times]


def _body_velocity(traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """(T, N, 2) body-frame linear velocities and (T, N) yaw rates, by finite differences to
    the previous frame (zero at frame 0 and wherever two frames share a time)."""
    count, n = len(traj), len(traj.robot_ids)
    linear, angular = np.zeros((count, n, 2)), np.zeros((count, n))
    if count < 2 or n == 0:
        return linear, angular
    step = np.diff(traj.times)[:, None]
    ok = step > 0
    safe = np.where(ok, step, 1.0)
    world = np.diff(traj.robots, axis=0) / safe[..., None]
    heading = traj.headings[1:]
    c, s = np.cos(heading), np.sin(heading)
    linear[1:, :, 0] = np.where(ok, c * world[..., 0] + s * world[..., 1], 0.0)
    linear[1:, :, 1] = np.where(ok, -s * world[..., 0] + c * world[..., 1], 0.0)
    turn = np.angle(np.exp(1j * np.diff(traj.headings, axis=0)))  # wrapped to (-pi, pi]
    angular[1:] = np.where(ok, turn / safe, 0.0)
    return linear, angular


_Message = tuple[int, str, str, dict[str, Any]]
"""(log time in ns, topic, schema name, message as a dict)."""


def _frame_messages(traj: Trajectory, frame_ns: list[int], spaces: list[str]) -> Iterator[_Message]:
    """Each frame's robot odometry and object poses (``spaces`` are the robots' namespaces), then
    its scene transforms and poses."""
    odom = [f"/{ns}/odom" for ns in spaces]
    bases = [f"{ns}/base_link" for ns in spaces]
    objects = [f"/object{int(oid)}/pose" for oid in traj.object_ids]
    robot_ids, object_ids = [int(i) for i in traj.robot_ids], [int(i) for i in traj.object_ids]
    linear, angular = _body_velocity(traj)
    for k, ns in enumerate(frame_ns):
        stamp = {"sec": ns // NANOS, "nanosec": ns % NANOS}
        for i, topic in enumerate(odom):
            x, y = traj.robots[k, i]
            msg = _odometry(stamp, bases[i], float(x), float(y), float(traj.headings[k, i]),
                            linear[k, i], float(angular[k, i]))  # fmt: skip
            yield ns, topic, _ODOM, msg
        for j, topic in enumerate(objects):
            x, y = traj.objects[k, j]
            pose = {"position": {"x": float(x), "y": float(y), "z": 0.0},
                    "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}  # fmt: skip
            yield ns, topic, _POSE, {"header": _header(stamp), "pose": pose}
        t = ns / NANOS
        robots, headings, things = traj.robots[k], traj.headings[k], traj.objects[k]
        tf = scene.transforms(robot_ids, robots, headings, object_ids, things, t)
        yield ns, scene.TF_TOPIC, _TRANSFORMS, ros_message(tf)[1]
        yield ns, scene.ROBOT_POSES_TOPIC, _POSES, ros_message(scene.poses(robots, headings, t))[1]
        if object_ids:
            yield ns, scene.OBJECT_POSES_TOPIC, _POSES, ros_message(scene.poses(things, None, t))[1]


def _scene_messages(world: World, end: int, secrets: tuple[str, ...]) -> Iterator[_Message]:
    """``/world`` and ``/bodies`` at 0 and every :data:`SCENE_EVERY_S` up to ``end`` (ns)."""
    every = round(SCENE_EVERY_S * NANOS)
    for ns in range(0, max(end, 0) + 1, every):
        t = ns / NANOS
        for topic, message in ((scene.WORLD_TOPIC, scene.world_scene(world, t)),
                               (scene.BODIES_TOPIC, scene.bodies_scene(world, t))):  # fmt: skip
            yield ns, topic, _SCENE_UPDATE, redact_data(ros_message(message)[1], secrets)


def _header(stamp: dict[str, int], frame: str = "odom") -> dict[str, Any]:
    return {"stamp": stamp, "frame_id": frame}


def _odometry(
    stamp: dict[str, int], child: str, x: float, y: float, yaw: float, v: np.ndarray, w: float
) -> dict[str, Any]:
    """An ``nav_msgs/msg/Odometry`` as the dict ``mcap-ros2-support`` encodes."""
    half = 0.5 * yaw
    orientation = {"x": 0.0, "y": 0.0, "z": math.sin(half), "w": math.cos(half)}
    pose = {"position": {"x": x, "y": y, "z": 0.0}, "orientation": orientation}
    twist = {"linear": {"x": float(v[0]), "y": float(v[1]), "z": 0.0},
             "angular": {"x": 0.0, "y": 0.0, "z": w}}  # fmt: skip
    return {
        "header": _header(stamp),
        "child_frame_id": child,
        "pose": {"pose": pose, "covariance": _ZEROS36},
        "twist": {"twist": twist, "covariance": _ZEROS36},
    }


def _statuses(tree: Any) -> dict[str, str]:
    """Node index -> status of a tree event's tree data, depth first."""
    out: dict[str, str] = {}
    stack = [tree]
    while stack:
        node = stack.pop()
        if not isinstance(node, dict):
            continue
        if "idx" in node:
            out[str(node["idx"])] = str(node.get("status", ""))
        children = node.get("children")
        if isinstance(children, list):
            stack.extend(reversed(children))
    return out


def _session_messages(
    events: list[tuple[str, dict[str, Any]]], secrets: tuple[str, ...]
) -> Iterator[_Message]:
    """The status, tree, event and log messages of the session, in log order, redacted; an
    event without ``t`` (or with a bad one) takes the last known time."""
    last = 0
    for line, event in events:
        kind = event["event"]
        if kind != "tree" and kind not in RUN_EVENTS:
            continue
        t = event.get("t")
        if isinstance(t, int | float) and not isinstance(t, bool) and 0 <= t <= _INT32_MAX:
            last = max(last, round(float(t) * NANOS))
        if kind == "tree":
            status = {"t": event.get("t", last / NANOS), "why": event.get("why", ""),
                      "statuses": _statuses(event.get("tree")), "text": event.get("text", "")}  # fmt: skip
            text = redact(json.dumps(status, separators=(",", ":")), secrets)
            yield last, _STATUS_TOPIC, _STRING, {"data": text}
            tree = tree_of(event, last / NANOS)
            if tree is not None:
                yield last, scene.TREE_TOPIC, TREE_TYPE, tree_ros(redact_data(tree, secrets))
        else:
            yield last, _EVENTS_TOPIC, _STRING, {"data": redact(line, secrets)}
            logged = log_line(event)  # every run event has one (the report's or a fallback)
            if logged is not None:
                log = scene.log_message(logged[0], redact(logged[1], secrets), last / NANOS)
                yield last, scene.LOG_TOPIC, _LOG, ros_message(log)[1]


def _metadata(
    files: RunFiles, traj: Trajectory, events: list[tuple[str, dict[str, Any]]]
) -> dict[str, str]:
    """The MCAP metadata record ``lan2cb``: mission id, robot and object ids, time step."""
    mission = next((e.get("mission") for _, e in events if e["event"] == "run_start"), None)
    return {
        "run_dir": str(files.root),
        "mission": str(mission or ""),
        "robot_ids": json.dumps([int(i) for i in traj.robot_ids]),
        "object_ids": json.dumps([int(i) for i in traj.object_ids]),
        "dt": repr(traj.dt),
        "frame_id": "odom",
    }


def _check_target(target: Path) -> None:
    """Refuse an output path that is a folder or whose folder does not exist."""
    if target.is_dir():
        raise Lan2cbError(f"{target}: is a folder; give a file name such as run.mcap")
    if not target.parent.is_dir():
        raise Lan2cbError(f"{target.parent}: no such folder for the recording")
