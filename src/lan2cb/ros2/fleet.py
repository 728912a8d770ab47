"""The fleet file: how a world's robots and objects map to ROS 2 topics (issue 11).

A fleet file is YAML, validated like a world file: every problem is one line naming the file, the
field path and the reason (see :func:`load_fleet`), never a traceback. It is pure pydantic and never
imports ``cyclonedds``. Example (``examples/fleets/herd_pen_fleet.yaml``)::

    domain: 0
    robots:
      0: {namespace: robot0, kind: holonomic}                  # cmd_vel, odom
      1: {namespace: robot1, kind: unicycle, pose: {source: mocap, topic: /vrpn/robot1/pose}}
    objects:
      0: {topic: /vrpn/sheep0/pose, message: pose_stamped}
    transform: {x: 0.0, y: 0.0, yaw: 0.0}

Conventions:

* Commands are ``geometry_msgs/Twist`` in the robot's body frame (m/s, rad/s): holonomic robots use
  ``linear.x``/``linear.y``, unicycles ``linear.x`` and ``angular.z``.
* Poses arrive in the *fleet frame* (the odometry or motion-capture frame); the ``transform`` maps
  them to the world's arena frame: ``world = R(yaw) * fleet + t`` with ``t = (x, y)`` in metres and
  ``yaw`` in radians; headings gain ``yaw``.
* A ROS 2 topic name resolves to a DDS topic name: relative ``<topic>`` of a robot is
  ``rt/<namespace>/<topic>``; absolute ``/<topic>`` is ``rt/<topic>`` (see :func:`dds_topic`).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Annotated, Any, Literal

import pydantic
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator

from ..errors import Problem, ValidationError, with_field_hints
from ..world.io import problems_from_pydantic, read_yaml
from ..world.model import World

__all__ = [
    "CommandQos",
    "Fleet",
    "ObjectMap",
    "PoseQos",
    "PoseSource",
    "Qos",
    "RobotMap",
    "Transform",
    "check_fleet",
    "dds_topic",
    "fleet_json_schema",
    "load_fleet",
]

_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def _name_problem(name: str, what: str) -> str | None:
    """Why ``name`` is not a valid ROS 2 name (None when it is)."""
    if not name or name == "/":
        return f"{what} must not be empty"
    tokens = name.removeprefix("/").split("/")
    for token in tokens:
        if not token:
            return f"{what} must not contain an empty token ('//' or a trailing '/')"
        if token[0].isdigit():
            return f"{what} token {token!r} must not start with a digit"
        if not _TOKEN.fullmatch(token):
            return f"{what} may only contain letters, digits, underscores and '/' (token {token!r})"
        if "__" in token:
            return f"{what} token {token!r} must not contain repeated underscores"
    return None


def _check_namespace(v: str) -> str:
    reason = _name_problem(v, "namespace")
    if reason:
        raise ValueError(reason)
    return v.removeprefix("/")


def _check_topic(v: str) -> str:
    reason = _name_problem(v, "topic name")
    if reason:
        raise ValueError(reason)
    return v


Namespace = Annotated[
    str,
    AfterValidator(_check_namespace),
    Field(
        description="ROS 2 namespace of the robot, e.g. 'robot0' or 'fleet/robot0' (a leading '/' "
        "is dropped): letters, digits, underscores and '/', no token starting with a digit.",
        examples=["robot0"],
    ),
]
TopicName = Annotated[
    str,
    AfterValidator(_check_topic),
    Field(
        description="ROS 2 topic name: relative ('cmd_vel', resolved under the robot's namespace) "
        "or absolute ('/vrpn/robot1/pose')."
    ),
]
Id = Annotated[int, Field(ge=0)]
Reliability = Literal["reliable", "best_effort"]


def dds_topic(topic: str, namespace: str = "") -> str:
    """The DDS topic name of a ROS 2 topic.

    Args:
        topic: ROS 2 topic name; a leading ``/`` makes it absolute (the namespace is ignored).
        namespace: ROS 2 namespace for a relative topic (a leading ``/`` is ignored).

    Returns:
        ``rt/<namespace>/<topic>`` for a relative topic (``rt/<topic>`` without a namespace),
        ``rt/<topic without its leading slash>`` for an absolute one.
    """
    if topic.startswith("/"):
        return "rt/" + topic[1:]
    ns = namespace.strip("/")
    return f"rt/{ns}/{topic}" if ns else f"rt/{topic}"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class PoseSource(_Strict):
    """Where a robot's pose comes from.

    ``odom``: ``nav_msgs/Odometry`` on ``topic`` (default ``odom``, relative to the namespace).
    ``mocap``: ``geometry_msgs/PoseStamped`` on ``topic`` (required, e.g. ``/vrpn/robot1/pose``).
    Positions are metres and headings radians, in the fleet frame.
    """

    source: Literal["odom", "mocap"] = Field(
        default="odom",
        description="'odom' (nav_msgs/Odometry) or 'mocap' (geometry_msgs/PoseStamped).",
    )
    topic: TopicName | None = Field(
        default=None, description="Pose topic; default 'odom' for odom, required for mocap."
    )

    @model_validator(mode="after")
    def _mocap_topic(self) -> PoseSource:
        if self.source == "mocap" and self.topic is None:
            raise ValueError("a mocap pose source needs a 'topic' (e.g. /vrpn/robot1/pose)")
        return self

    @property
    def resolved_topic(self) -> str:
        """The ROS 2 topic name, with the default filled in."""
        return self.topic if self.topic is not None else "odom"

    @property
    def message(self) -> Literal["odometry", "pose_stamped"]:
        """The message type on the topic: ``odometry`` or ``pose_stamped``."""
        return "odometry" if self.source == "odom" else "pose_stamped"


class RobotMap(_Strict):
    """One world robot on ROS 2: its namespace, kind, command topic and pose source."""

    namespace: Namespace
    kind: Literal["holonomic", "unicycle"] = Field(
        description="'holonomic' (Twist linear.x/linear.y, m/s) or 'unicycle' (Twist linear.x m/s "
        "and angular.z rad/s); must match the world robot's kind."
    )
    command_topic: TopicName = Field(
        default="cmd_vel",
        description="geometry_msgs/Twist velocity commands in the robot's body frame.",
    )
    pose: PoseSource = Field(default_factory=PoseSource, description="Where the pose comes from.")


class ObjectMap(_Strict):
    """One world object on ROS 2: the topic carrying its pose (metres, radians, fleet frame)."""

    topic: TopicName
    message: Literal["pose_stamped", "odometry"] = Field(
        description="Message type on the topic: 'pose_stamped' (geometry_msgs/PoseStamped) or "
        "'odometry' (nav_msgs/Odometry)."
    )


class Transform(_Strict):
    """The fleet frame in the world's arena frame: ``world = R(yaw) * fleet + (x, y)``.

    ``x`` and ``y`` in metres, ``yaw`` in radians (counter-clockwise); headings gain ``yaw``. The
    default is the identity.
    """

    x: float = Field(default=0.0, allow_inf_nan=False, description="Translation x (metres).")
    y: float = Field(default=0.0, allow_inf_nan=False, description="Translation y (metres).")
    yaw: float = Field(default=0.0, allow_inf_nan=False, description="Rotation (radians, CCW).")

    def to_world(self, x: float, y: float, heading: float = 0.0) -> tuple[float, float, float]:
        """A fleet-frame pose (metres, radians) in the world frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (c * x - s * y + self.x, s * x + c * y + self.y, heading + self.yaw)

    def to_fleet(self, x: float, y: float, heading: float = 0.0) -> tuple[float, float, float]:
        """A world-frame pose (metres, radians) in the fleet frame (inverse of :meth:`to_world`)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = x - self.x, y - self.y
        return (c * dx + s * dy, -s * dx + c * dy, heading - self.yaw)


class CommandQos(_Strict):
    """QoS of command writers: reliable, keep-last ``depth`` (default 10)."""

    reliability: Reliability = Field(default="reliable", description="'reliable' or 'best_effort'.")
    depth: int = Field(default=10, ge=1, description="Keep-last history depth (samples).")


class PoseQos(_Strict):
    """QoS of pose readers: best-effort keep-last 5 (the ROS 2 sensor-data profile) by default."""

    reliability: Reliability = Field(
        default="best_effort", description="'reliable' or 'best_effort'."
    )
    depth: int = Field(default=5, ge=1, description="Keep-last history depth (samples).")


class Qos(_Strict):
    """Quality of service of command and pose topics."""

    commands: CommandQos = Field(default_factory=CommandQos)
    poses: PoseQos = Field(default_factory=PoseQos)


class Fleet(_Strict):
    """A fleet file: the DDS domain, robot and object topics, frame transform, QoS and timeouts."""

    domain: int = Field(default=0, ge=0, le=232, description="DDS domain id (0-232).")
    robots: dict[Id, RobotMap] = Field(
        min_length=1, description="World robot id -> its namespace, kind, command and pose topics."
    )
    objects: dict[Id, ObjectMap] = Field(
        default_factory=dict, description="World object id -> its pose topic."
    )
    transform: Transform = Field(
        default_factory=Transform, description="Fleet frame -> world arena frame."
    )
    qos: Qos = Field(default_factory=Qos)
    stale_pose_s: float = Field(
        default=0.5,
        gt=0,
        allow_inf_nan=False,
        description="A pose older than this (seconds) is stale.",
    )
    start_timeout_s: float = Field(
        default=10.0,
        gt=0,
        allow_inf_nan=False,
        description="How long to wait for the first pose of every robot and object (seconds).",
    )

    def command_topic(self, robot_id: int) -> str:
        """The DDS topic name of robot ``robot_id``'s Twist commands (KeyError if unmapped)."""
        r = self.robots[robot_id]
        return dds_topic(r.command_topic, r.namespace)

    def pose_topic(self, robot_id: int) -> str:
        """The DDS topic name of robot ``robot_id``'s pose (KeyError if unmapped)."""
        r = self.robots[robot_id]
        return dds_topic(r.pose.resolved_topic, r.namespace)

    def object_topic(self, object_id: int) -> str:
        """The DDS topic name of object ``object_id``'s pose (KeyError if unmapped); a relative
        object topic has no namespace: ``rt/<topic>``."""
        return dds_topic(self.objects[object_id].topic)


_FIELDS = sorted(
    {
        name
        for model in (Fleet, RobotMap, PoseSource, ObjectMap, Transform, Qos, CommandQos)
        for name in model.model_fields
    }
)


def _with_hints(problems: list[Problem]) -> list[Problem]:
    """Readable id paths (``robots[b]``, not ``robots.b.[key]``) and "did you mean ..." for
    unknown-field problems whose name is close to a fleet field."""
    out = []
    for p in problems:
        path = re.sub(r"^(robots|objects)\.([^.\[]+)", r"\1[\2]", p.path)
        if path.endswith(".[key]"):
            p = Problem(path.removesuffix(".[key]"), f"id {p.reason}", p.file)
        else:
            p = Problem(path, p.reason, p.file)
        out.append(p)
    return with_field_hints(out, _FIELDS)


def _topic_problems(fleet: Fleet) -> list[Problem]:
    """Problems of the fleet on its own: a DDS topic used by two robots or objects."""
    problems = []
    seen: dict[str, str] = {}
    uses = [(f"robots[{i}].command_topic", fleet.command_topic(i)) for i in fleet.robots]
    uses += [(f"robots[{i}].pose.topic", fleet.pose_topic(i)) for i in fleet.robots]
    uses += [(f"objects[{i}].topic", fleet.object_topic(i)) for i in fleet.objects]
    for path, topic in uses:
        if topic in seen:
            problems.append(Problem(path, f"DDS topic {topic!r} is also used by {seen[topic]}"))
        else:
            seen[topic] = path
    return problems


def fleet_from_data(data: Any) -> Fleet:
    """Validate plain data (as read from YAML) into a :class:`Fleet`.

    Raises :class:`ValidationError` listing every problem: field problems, then (for a fleet whose
    fields are sound) DDS topics shared by two robots or objects.
    """
    if not isinstance(data, dict):
        raise ValidationError([Problem("", "expected a mapping with 'robots'")])
    try:
        fleet = Fleet.model_validate(data)
    except pydantic.ValidationError as err:
        raise ValidationError(_with_hints(problems_from_pydantic(err))) from None
    problems = _topic_problems(fleet)
    if problems:
        raise ValidationError(problems)
    return fleet


def load_fleet(path: str | Path, world: World | None = None) -> Fleet:
    """Load and validate a fleet file (YAML).

    Args:
        path: the fleet file.
        world: when given, the fleet is also checked against it (:func:`check_fleet`).

    Raises:
        ValidationError: every problem, one line each naming the file, the field path and the
            reason (a YAML syntax error names the line and column).
    """
    p = Path(path)
    data = read_yaml(p)
    try:
        fleet = fleet_from_data(data)
    except ValidationError as err:
        raise err.with_file(str(p)) from None
    if world is not None:
        problems = check_fleet(fleet, world, file=str(p))
        if problems:
            raise ValidationError(problems)
    return fleet


def check_fleet(fleet: Fleet, world: World, file: str = "") -> list[Problem]:
    """The problems of ``fleet`` as the ROS 2 side of ``world`` (empty when it fits).

    Every world robot is mapped; every mapped robot and object id exists in the world; every
    herdable or target object has a pose topic (static objects may be left out: their position is
    the world's); a robot's ``kind`` is the world robot's kind; no DDS topic is used twice.

    Args:
        fleet: the fleet.
        world: the world it drives.
        file: the fleet file's name, for the problems.
    """
    problems: list[Problem] = []
    robot_kinds = {r.id: r.kind for r in world.robots}
    object_kinds = {o.id: o.kind for o in world.objects}
    for rid, robot in fleet.robots.items():
        if rid not in robot_kinds:
            known = ", ".join(map(str, sorted(robot_kinds)))
            problems.append(Problem(f"robots[{rid}]", f"the world has no robot {rid} ({known})"))
        elif robot.kind != robot_kinds[rid]:
            problems.append(
                Problem(
                    f"robots[{rid}].kind",
                    f"is {robot.kind!r} but world robot {rid} is {robot_kinds[rid]!r}",
                )
            )
    for rid in sorted(set(robot_kinds) - set(fleet.robots)):
        problems.append(Problem("robots", f"world robot {rid} has no entry"))
    for oid in fleet.objects:
        if oid not in object_kinds:
            known = ", ".join(map(str, sorted(object_kinds))) or "none"
            problems.append(Problem(f"objects[{oid}]", f"the world has no object {oid} ({known})"))
    for oid, kind in sorted(object_kinds.items()):
        if kind != "static" and oid not in fleet.objects:
            problems.append(Problem("objects", f"world object {oid} ({kind}) has no pose topic"))
    problems += _topic_problems(fleet)
    return [Problem(p.path, p.reason, file) for p in problems]


def fleet_json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of fleet files."""
    schema = Fleet.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "lan2cb fleet"
    return schema
