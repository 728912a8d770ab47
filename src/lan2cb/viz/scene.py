"""The mission as Foxglove messages (Foxglove's own schemas, from ``foxglove-sdk``), for the live
view (:mod:`.live`) and the MCAP export (:mod:`lan2cb.ros2.recording`).

Everything is in the fixed frame ``world`` (the world's x, y in metres, z up); robot ``i`` has the
frame ``robot<i>`` and object ``j`` the frame ``object<j>``, placed by :func:`transforms`. Topics:

* ``/world`` (``foxglove.SceneUpdate``): the arena outline, every region (filled: green, forbidden
  ones red; its name written at its centroid) and obstacle (grey).
* ``/bodies`` (``foxglove.SceneUpdate``): one entity per robot (a disc of its radius, an arrow
  along its heading, its id) and per object (a disc of its colour), each locked to its own frame,
  so they move with :func:`transforms`.
* ``/tf`` (``foxglove.FrameTransforms``): ``world`` -> every robot's and object's frame.
* ``/robots/poses`` and ``/objects/poses`` (``foxglove.PosesInFrame``): all positions in one
  message each, in world order.
* ``/goals`` (``foxglove.SceneUpdate``): a line from each robot to the point it drives to (a
  go-to's goal, a path's next waypoint and the rest of the path).
* ``/tree`` (JSON): the behavior tree's nodes with their statuses, and its text.
* ``/log`` (``foxglove.Log``): the run's events, one line each.

The module needs the ``live`` extra (``foxglove-sdk``); :func:`require_sdk` says so in one line.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import Lan2cbError
from ..world.model import Shaped, World

if TYPE_CHECKING:
    from foxglove.messages import Color, SceneEntity

FIXED_FRAME = "world"
WORLD_TOPIC, BODIES_TOPIC, TF_TOPIC = "/world", "/bodies", "/tf"
ROBOT_POSES_TOPIC, OBJECT_POSES_TOPIC = "/robots/poses", "/objects/poses"
GOALS_TOPIC, TREE_TOPIC, LOG_TOPIC = "/goals", "/tree", "/log"
INSTALL_HINT = "the live view needs foxglove-sdk: pip install 'lan2cb[live]'"

TREE_SCHEMA: dict[str, Any] = {
    "title": "lan2cb.Tree",
    "type": "object",
    "properties": {
        "time": {"type": "number", "description": "simulated seconds"},
        "nodes": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {
                    "idx": {"type": "integer"},
                    "node_type": {"type": "string"},
                    "task_name": {"type": "string"},
                    "status": {"type": "string"},
                    "robot_ids": {"type": "array", "items": {"type": "integer"}},
                },
            },
        },
        "text": {"type": "string", "description": "the tree as indented text"},
    },
}
"""JSON Schema of the ``/tree`` messages."""

_ROBOT_RGBA = (0.12, 0.47, 0.71, 1.0)
_REGION_RGBA = (0.17, 0.63, 0.17, 0.25)
_FORBIDDEN_RGBA = (0.84, 0.15, 0.16, 0.35)
_OBSTACLE_RGBA = (0.45, 0.45, 0.45, 0.9)
_ARENA_RGBA = (0.1, 0.1, 0.1, 1.0)
_GOAL_RGBA = (0.95, 0.5, 0.05, 0.8)
_TEXT_RGBA = (0.05, 0.05, 0.05, 1.0)


EVENT_LEVELS = {"fault": "error", "node_failed": "error", "error": "error", "llm_error": "error",
                "stuck": "warning", "rejected": "warning", "skipped": "warning",
                "gate_failure": "warning", "fleet_fault": "warning"}  # fmt: skip
"""The ``/log`` level of a run event (``info`` for the others)."""


def event_level(kind: str) -> str:
    """``info``, ``warning`` or ``error``: the ``/log`` level of a run event of this kind."""
    return EVENT_LEVELS.get(kind, "info")


class MissingLiveExtra(Lan2cbError):
    """``foxglove-sdk`` is not installed."""


def require_sdk() -> None:
    """Raise :class:`MissingLiveExtra` (one line with the install command) without the SDK."""
    try:
        import foxglove  # noqa: F401
    except ImportError:
        raise MissingLiveExtra(INSTALL_HINT) from None


def stamp(seconds: float) -> Any:
    """A ``foxglove.Timestamp`` of ``seconds`` (simulated seconds since the run started)."""
    from foxglove.messages import Timestamp

    whole = math.floor(seconds)
    return Timestamp(sec=int(whole), nsec=min(999_999_999, round((seconds - whole) * 1e9)))


def _color(rgba: Sequence[float]) -> Color:
    from foxglove.messages import Color

    r, g, b, a = rgba
    return Color(r=r, g=g, b=b, a=a)


def _named_color(name: str) -> Color:
    from matplotlib.colors import to_rgba

    try:
        return _color(to_rgba(name))
    except ValueError:
        return _color((0.5, 0.0, 0.5, 1.0))


def _pose(x: float = 0.0, y: float = 0.0, yaw: float = 0.0, z: float = 0.0) -> Any:
    from foxglove.messages import Pose, Quaternion, Vector3

    half = yaw / 2.0
    return Pose(position=Vector3(x=x, y=y, z=z),
                orientation=Quaternion(x=0.0, y=0.0, z=math.sin(half), w=math.cos(half)))  # fmt: skip


def _point(x: float, y: float, z: float = 0.0) -> Any:
    from foxglove.messages import Point3

    return Point3(x=float(x), y=float(y), z=z)


def _outline(shape: Shaped) -> list[tuple[float, float]]:
    geometry = shape.geometry
    return [(float(x), float(y)) for x, y in geometry.exterior.coords]


def _fill(shape: Shaped, rgba: Sequence[float], z: float) -> Any:
    """A triangle list filling ``shape`` (a constrained Delaunay triangulation: concave too)."""
    import shapely
    from foxglove.messages import TriangleListPrimitive

    points = []
    for tri in shapely.constrained_delaunay_triangles(shape.geometry).geoms:
        points += [_point(x, y, z) for x, y in list(tri.exterior.coords)[:3]]
    return TriangleListPrimitive(pose=_pose(), points=points, color=_color(rgba))


def _loop(coords: Sequence[tuple[float, float]], rgba: Sequence[float], z: float = 0.0) -> Any:
    from foxglove.messages import LinePrimitive, LinePrimitiveLineType

    return LinePrimitive(type=LinePrimitiveLineType.LineStrip, pose=_pose(), thickness=2.0,
                         scale_invariant=True, points=[_point(x, y, z) for x, y in coords],
                         color=_color(rgba))  # fmt: skip


def _label(text: str, x: float, y: float, z: float = 0.3) -> Any:
    from foxglove.messages import TextPrimitive

    return TextPrimitive(pose=_pose(x, y, z=z), billboard=True, font_size=14.0,
                         scale_invariant=True, color=_color(_TEXT_RGBA), text=text)  # fmt: skip


def _entity(eid: str, frame: str, t: float, **parts: Any) -> SceneEntity:
    from foxglove.messages import SceneEntity

    return SceneEntity(timestamp=stamp(t), frame_id=frame, id=eid, frame_locked=frame != FIXED_FRAME,
                       **parts)  # fmt: skip


def world_scene(world: World, t: float = 0.0) -> Any:
    """The ``/world`` message: arena, regions (named) and obstacles."""
    from foxglove.messages import SceneUpdate

    a = world.arena
    corners = [
        (a.xmin, a.ymin),
        (a.xmax, a.ymin),
        (a.xmax, a.ymax),
        (a.xmin, a.ymax),
        (a.xmin, a.ymin),
    ]
    entities = [_entity("arena", FIXED_FRAME, t, lines=[_loop(corners, _ARENA_RGBA)])]
    for r in world.regions:
        rgba = _FORBIDDEN_RGBA if r.forbidden else _REGION_RGBA
        name = r.name or f"region {r.id}"
        cx, cy = r.centroid
        entities.append(_entity(
            f"region{r.id}", FIXED_FRAME, t, triangles=[_fill(r, rgba, 0.001)],
            lines=[_loop(_outline(r), (*rgba[:3], 1.0), 0.002)],
            texts=[_label(f"{name} (forbidden)" if r.forbidden else name, cx, cy)],
        ))  # fmt: skip
    for o in world.obstacles:
        entities.append(_entity(f"obstacle{o.id}", FIXED_FRAME, t,
                                triangles=[_fill(o, _OBSTACLE_RGBA, 0.003)]))  # fmt: skip
    return SceneUpdate(entities=entities)


def bodies_scene(world: World, t: float = 0.0) -> Any:
    """The ``/bodies`` message: robots (disc, heading arrow, id) and objects (disc)."""
    from foxglove.messages import ArrowPrimitive, CylinderPrimitive, SceneUpdate, Vector3

    entities = []
    blue = _color(_ROBOT_RGBA)
    for r in world.robots:
        d = 2.0 * r.radius
        disc = CylinderPrimitive(pose=_pose(z=0.05), size=Vector3(x=d, y=d, z=0.1),
                                 bottom_scale=1.0, top_scale=1.0, color=blue)  # fmt: skip
        arrow = ArrowPrimitive(pose=_pose(z=0.11), shaft_length=r.radius, shaft_diameter=0.03,
                               head_length=0.06, head_diameter=0.08, color=_color(_TEXT_RGBA))  # fmt: skip
        entities.append(_entity(f"robot{r.id}", f"robot{r.id}", t, cylinders=[disc],
                                arrows=[arrow], texts=[_label(str(r.id), 0.0, 0.0)]))  # fmt: skip
    for o in world.objects:
        d = 2.0 * o.radius
        disc = CylinderPrimitive(pose=_pose(z=0.04), size=Vector3(x=d, y=d, z=0.08),
                                 bottom_scale=1.0, top_scale=1.0, color=_named_color(o.color))  # fmt: skip
        entities.append(_entity(f"object{o.id}", f"object{o.id}", t, cylinders=[disc]))
    return SceneUpdate(entities=entities)


def transforms(
    robot_ids: Sequence[int],
    robots: np.ndarray,
    headings: np.ndarray,
    object_ids: Sequence[int],
    objects: np.ndarray,
    t: float,
) -> Any:
    """The ``/tf`` message: ``world`` -> ``robot<id>`` (position, heading) and ``object<id>``."""
    from foxglove.messages import FrameTransform, FrameTransforms, Quaternion, Vector3

    ts = stamp(t)
    half = np.asarray(headings, dtype=np.float64) / 2.0
    sz, cw = np.sin(half).tolist(), np.cos(half).tolist()
    out = [
        FrameTransform(timestamp=ts, parent_frame_id=FIXED_FRAME, child_frame_id=f"robot{rid}",
                       translation=Vector3(x=x, y=y, z=0.0),
                       rotation=Quaternion(x=0.0, y=0.0, z=sz[k], w=cw[k]))
        for k, (rid, (x, y)) in enumerate(zip(robot_ids, np.asarray(robots).tolist(), strict=True))
    ]  # fmt: skip
    identity = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)
    out += [
        FrameTransform(timestamp=ts, parent_frame_id=FIXED_FRAME, child_frame_id=f"object{oid}",
                       translation=Vector3(x=x, y=y, z=0.0), rotation=identity)
        for oid, (x, y) in zip(object_ids, np.asarray(objects).reshape(-1, 2).tolist(), strict=True)
    ]  # fmt: skip
    return FrameTransforms(transforms=out)


def poses(points: np.ndarray, headings: np.ndarray | None, t: float) -> Any:
    """A ``PosesInFrame`` of ``points`` (N, 2) with ``headings`` (N,) or none, in ``world``."""
    from foxglove.messages import Pose, PosesInFrame, Quaternion, Vector3

    xy = np.asarray(points, dtype=np.float64).reshape(-1, 2).tolist()
    if headings is None:
        sz, cw = [0.0] * len(xy), [1.0] * len(xy)
    else:
        half = np.asarray(headings, dtype=np.float64) / 2.0
        sz, cw = np.sin(half).tolist(), np.cos(half).tolist()
    return PosesInFrame(timestamp=stamp(t), frame_id=FIXED_FRAME, poses=[
        Pose(position=Vector3(x=x, y=y, z=0.0), orientation=Quaternion(x=0.0, y=0.0, z=z, w=w))
        for (x, y), z, w in zip(xy, sz, cw, strict=True)
    ])  # fmt: skip


def goals_scene(
    positions: np.ndarray, routes: Sequence[Sequence[tuple[float, float]]], t: float
) -> Any:
    """The ``/goals`` message: per robot with a route, a line from it through its route."""
    from foxglove.messages import LinePrimitive, LinePrimitiveLineType, SceneUpdate

    points = []
    for (x, y), route in zip(np.asarray(positions).tolist(), routes, strict=True):
        if not route:
            continue
        prev = (x, y)
        for p in route:
            points += [_point(*prev, 0.02), _point(p[0], p[1], 0.02)]
            prev = p
    line = LinePrimitive(type=LinePrimitiveLineType.LineList, pose=_pose(), thickness=1.5,
                         scale_invariant=True, points=points, color=_color(_GOAL_RGBA))  # fmt: skip
    return SceneUpdate(entities=[_entity("goals", FIXED_FRAME, t, lines=[line] if points else [])])


def tree_message(tree_data: dict[str, Any], text: str, t: float) -> dict[str, Any]:
    """The ``/tree`` message (JSON): every node with its status, root first, and the text."""
    nodes = []
    stack = [tree_data]
    while stack:
        node = stack.pop()
        nodes.append({k: node.get(k) for k in ("idx", "node_type", "task_name", "status")}
                     | {"robot_ids": list(node.get("robot_ids") or [])})  # fmt: skip
        stack.extend(reversed(node.get("children") or []))
    return {"time": round(t, 6), "nodes": nodes, "text": text}


def log_message(level: str, line: str, t: float) -> Any:
    """A ``foxglove.Log`` (``level``: info, warning or error) from ``lan2cb``."""
    from foxglove.messages import Log, LogLevel

    kind = {"warning": LogLevel.Warning, "error": LogLevel.Error}.get(level, LogLevel.Info)
    return Log(timestamp=stamp(t), level=kind, message=line, name="lan2cb", file="", line=0)
