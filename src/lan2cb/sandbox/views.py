"""The read-only views generated code sees inside ``state``: robots, objects, regions, obstacles,
the arena. Named tuples and slot classes whose attributes cannot be set. Positions are (x, y) tuples
in metres, velocities (vx, vy) in m/s, angles in radians.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any, NamedTuple

from ..world.model import Region, Shaped

Point = tuple[float, float]

MAX_BOUNDARY_POINTS = 100_000
"""Most points ``boundary_points(n)`` returns."""


class RobotView(NamedTuple):
    """A robot at this tick (read-only).

    Attributes:
        id: robot id.
        kind: "holonomic" or "unicycle".
        position: (x, y), metres.
        velocity: (vx, vy), m/s.
        heading: radians, world frame, counter-clockwise from +x (north = pi/2): a unicycle's
            orientation; a holonomic robot's direction of its last commanded motion (set at
            once by ``turn_to``; on a fleet, the measured yaw).
        radius: body radius, metres.
        max_speed: speed limit, m/s.
        max_accel: acceleration limit, m/s^2.
        max_turn_rate: turn-rate limit (unicycles), rad/s.
        sensing_radius: what it sees for coverage, metres.
        color: display colour or None.
        speed: current speed, m/s (the length of velocity).
        start: (x, y) where the robot stood when the run started, metres.
        command_done: True when the robot's current command is complete: a go_to reached
            within its tolerance, a follow_path at its last waypoint within its tolerance, a
            hold, a turn_to facing its heading; with ``heading=`` on a go_to or follow_path,
            only once the robot also faces that heading within its tolerance; False while it is
            still driving or turning, for a looping path and for velocity. The
            current command is the one its execute returned at the previous control step. A
            robot of a running node counts only a command of that node: False until the node's
            execute has given it one (a hold left from an earlier node does not count).
        blocked: True once the robot is reported stuck: for 5 simulated seconds it has not come
            0.1 m closer to its go_to goal or next waypoint (jammed in a formation, pressed
            against an obstacle or other robots); False again once it makes progress or gets
            another point. React with other points, another allocation or a path around.

    Example:
        arrived = all(state.robot(i).command_done for i in (0, 1, 2))
        jammed = [r.id for r in state.robots if r.blocked]
    """

    id: int
    kind: str
    position: Point
    velocity: Point
    heading: float
    radius: float
    max_speed: float
    max_accel: float
    max_turn_rate: float
    sensing_radius: float
    color: str | None
    speed: float = 0.0
    start: Point = (0.0, 0.0)
    command_done: bool = False
    blocked: bool = False


class ObjectView(NamedTuple):
    """An object at this tick (read-only).

    Attributes:
        id: object id.
        kind: "herdable", "target" or "static".
        color: colour name.
        position: (x, y), metres.
        velocity: (vx, vy), m/s.
        radius: body radius, metres.

    Example:
        sheep = [o.position for o in state.objects if o.kind == "herdable"]
    """

    id: int
    kind: str
    color: str
    position: Point
    velocity: Point
    radius: float


class CircleView(NamedTuple):
    """A disc: ``center`` (x, y) and ``radius``, metres.

    Example:
        (cx, cy), r = state.region(0).circle
    """

    center: Point
    radius: float


def _xy(point: Sequence[float], what: str = "point") -> Point:
    try:
        x, y = point
        return (float(x), float(y))
    except (TypeError, ValueError):
        pass
    # raised outside the handler: the error a unit catches has no __context__
    raise TypeError(f"{what} must be an (x, y) pair of numbers, got {point!r:.60}")


def read_only(what: str) -> AttributeError:
    """The error for setting or deleting an attribute of a read-only object: its message only
    (``name`` and ``obj`` are None, so the error never carries the object).

    Example:
        raise read_only("StateView")
    """
    return AttributeError(f"{what} is read-only", name=None, obj=None)


class _Frozen:
    """Base of the views: attributes are set once, by the view itself, never afterwards."""

    __slots__ = ()

    def __setattr__(self, name: str, value: object) -> None:
        raise read_only(type(self).__name__)

    def __delattr__(self, name: str) -> None:
        raise read_only(type(self).__name__)


_READ_ONLY_MEMORY = "state.node(idx).memory is read-only; dict(...) makes a copy you can change"


class FrozenDict(_Frozen, Mapping[str, Any]):
    """A read-only dict: a JSON object of a node's memory as code sees it (``state.node(i).memory``).

    Reads like a dict (``m["k"]``, ``m.get("k")``, ``in``, ``len``, ``keys()``, ``items()``,
    ``values()`` as tuples, ``==`` with a dict); nested objects are FrozenDicts and lists are
    :class:`FrozenList` tuples. It
    cannot be changed (``m["k"] = 1`` raises TypeError); ``dict(m)`` is a changeable copy, and
    storing it in ``memory`` stores it as JSON. The contents may be read lazily, on first use.

    Example:
        goals = state.node(1).memory.get("goals", {})
    """

    __slots__ = ("_data", "_load")

    def __init__(self, data: dict[str, Any] | None = None,
                 load: Callable[[], dict[str, Any]] | None = None) -> None:  # fmt: skip
        put = object.__setattr__
        put(self, "_data", data if data is not None or load is not None else {})
        put(self, "_load", load)

    def _items(self) -> dict[str, Any]:
        data = self._data
        if data is None:
            data = self._load()  # type: ignore[misc]
            object.__setattr__(self, "_data", data)
            object.__setattr__(self, "_load", None)
        return data  # type: ignore[no-any-return]

    def __getitem__(self, key: str) -> Any:
        return self._items()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._items())

    def __len__(self) -> int:
        return len(self._items())

    def __contains__(self, key: object) -> bool:
        return key in self._items()

    def __eq__(self, other: object) -> bool:
        if isinstance(other, FrozenDict):
            other = other._items()
        return isinstance(other, dict) and self._items() == other

    def __ne__(self, other: object) -> bool:
        return not self == other

    __hash__ = None  # type: ignore[assignment]

    def get(self, key: str, default: Any = None) -> Any:
        """The value of ``key``, or ``default``."""
        return self._items().get(key, default)

    def keys(self) -> tuple[str, ...]:  # type: ignore[override]
        """The keys, as a tuple."""
        return tuple(self._items())

    def values(self) -> tuple[Any, ...]:  # type: ignore[override]
        """The values, as a tuple."""
        return tuple(self._items().values())

    def items(self) -> tuple[tuple[str, Any], ...]:  # type: ignore[override]
        """The (key, value) pairs, as a tuple."""
        return tuple(self._items().items())

    def __setitem__(self, key: str, value: Any) -> None:
        raise TypeError(_READ_ONLY_MEMORY)

    def __delitem__(self, key: str) -> None:
        raise TypeError(_READ_ONLY_MEMORY)

    def __repr__(self) -> str:
        return repr(self._items())


class FrozenList(tuple):  # type: ignore[type-arg]
    """A JSON list of a node's memory as code reads it: a tuple that also equals the list with
    the same items (``FrozenList((1, 2)) == [1, 2]``).

    Example:
        same = state.node(1).memory["goal"] == memory["goal"]
    """

    __slots__ = ()

    def __eq__(self, other: object) -> bool:
        if isinstance(other, list):
            return len(self) == len(other) and all(a == b for a, b in zip(self, other, strict=True))
        return tuple.__eq__(self, other)

    def __ne__(self, other: object) -> bool:
        return not self == other

    __hash__ = tuple.__hash__


def freeze_json(value: Any) -> Any:
    """A JSON value no one can change: objects become :class:`FrozenDict`, lists
    :class:`FrozenList` (tuples).

    Args:
        value: decoded JSON.

    Returns:
        The same value, deeply read-only (scalars as they are).

    Example:
        frozen = freeze_json({"goals": [[1.0, 2.0]]})  # FrozenDict({"goals": ((1.0, 2.0),)})
    """
    t = type(value)
    if t is dict:
        return FrozenDict({k: freeze_json(v) for k, v in value.items()})
    if t is list:
        return FrozenList([freeze_json(v) for v in value])
    return value


EMPTY_MEMORY = FrozenDict()
"""The memory of a node that has none (not started)."""


class NodeView(NamedTuple):
    """A node of the behavior tree at this tick (read-only).

    Attributes:
        idx: the node's idx in the tree.
        task_name: its task name.
        node_type: "Parallel", "Sequence" or "Action".
        status: "Idle" (not started), "Running", "Success" or "Failure".
        started_at: simulated time it started running, seconds (None: not yet).
        finished_at: simulated time it finished (Success or Failure), seconds (None: not yet).
        robot_ids: the robots of an action node (empty for composites).
        points: the node's points, a tuple of (x, y) in metres (empty if it has none).
        memory: a read-only copy of the node's memory as its units last saved it (also after
            it finished; {} before it starts): JSON values, lists as tuples, dicts read-only
            (dict(...)/list(...) make a changeable copy). Writing to it raises TypeError.

    Example:
        held = state.node(3).finished_at is not None and state.time - state.node(3).finished_at >= 10
        goals = state.node(1).memory.get("goals", {})
    """

    idx: int
    task_name: str
    node_type: str
    status: str
    started_at: float | None
    finished_at: float | None
    robot_ids: tuple[int, ...]
    points: tuple[Point, ...] = ()
    memory: FrozenDict = EMPTY_MEMORY


class ShapeView(_Frozen):
    """The shape of a region or an obstacle (read-only), with geometry helpers.

    Attributes:
        id: the id.
        circle: CircleView(center, radius), or None for a polygon.
        polygon: tuple of (x, y) corners in metres, or None for a circle.
        centroid: centre (x, y), metres.
        area: area, square metres.
        bounds: (xmin, ymin, xmax, ymax), metres.

    Example:
        xmin, ymin, xmax, ymax = state.obstacle(0).bounds
    """

    __slots__ = ("_shape", "area", "bounds", "centroid", "circle", "id", "polygon")

    def __init__(self, shape: Shaped) -> None:
        put = object.__setattr__
        put(self, "_shape", shape)
        put(self, "id", int(getattr(shape, "id", 0)))
        c = shape.circle
        put(self, "circle", None if c is None else CircleView(_xy(c.center), float(c.radius)))
        poly = shape.polygon
        put(self, "polygon", None if poly is None else tuple(_xy(p) for p in poly))
        put(self, "centroid", _xy(shape.centroid))
        put(self, "area", float(shape.area))
        put(self, "bounds", tuple(float(v) for v in shape.bounds))

    def contains(self, point: Sequence[float]) -> bool:
        """True if ``point`` (x, y) in metres is inside the shape or on its boundary.

        Args:
            point: (x, y), metres.

        Returns:
            Whether the point is covered.

        Example:
            inside = state.region(0).contains(state.robot(1).position)
        """
        return bool(self._shape.contains(_xy(point)))

    def distance(self, point: Sequence[float]) -> float:
        """Distance from ``point`` to the shape, metres (0 inside).

        Args:
            point: (x, y), metres.

        Returns:
            The distance, metres.

        Example:
            d = state.region(1).distance(state.robot(0).position)
        """
        return float(self._shape.distance(_xy(point)))

    def boundary_points(self, n: int) -> list[Point]:
        """``n`` points evenly spaced along the boundary, counter-clockwise.

        Args:
            n: number of points (at most 100,000).

        Returns:
            A list of ``n`` (x, y) points, metres.

        Example:
            ring = state.region(0).boundary_points(12)
        """
        if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= MAX_BOUNDARY_POINTS:
            raise ValueError(f"n must be an int between 0 and {MAX_BOUNDARY_POINTS}, got {n!r:.40}")
        return [_xy(p) for p in self._shape.boundary_points(n)]

    def __repr__(self) -> str:
        shape = f"circle={self.circle}" if self.circle else f"polygon of {len(self.polygon or ())}"
        return f"{type(self).__name__}(id={self.id}, {shape})"


class RegionView(ShapeView):
    """A region (read-only): a ShapeView plus ``name`` and ``forbidden`` (robots kept out).

    Example:
        pen = state.region(0); done = pen.contains(state.object(3).position)
    """

    __slots__ = ("forbidden", "name")

    def __init__(self, region: Region) -> None:
        super().__init__(region)
        object.__setattr__(self, "name", str(region.name))
        object.__setattr__(self, "forbidden", bool(region.forbidden))


class ObstacleView(ShapeView):
    """An obstacle (read-only ShapeView): robots and objects never enter it.

    Example:
        clear = all(o.distance(goal) > 0.3 for o in state.obstacles)
    """

    __slots__ = ()


class ArenaView(_Frozen):
    """The rectangular arena (read-only): ``xmin``, ``xmax``, ``ymin``, ``ymax``, ``width``,
    ``height`` in metres.

    Example:
        centre = ((state.arena.xmin + state.arena.xmax) / 2, (state.arena.ymin + state.arena.ymax) / 2)
    """

    __slots__ = ("height", "width", "xmax", "xmin", "ymax", "ymin")

    def __init__(self, xmin: float, xmax: float, ymin: float, ymax: float) -> None:
        for name, v in (("xmin", xmin), ("xmax", xmax), ("ymin", ymin), ("ymax", ymax)):
            object.__setattr__(self, name, float(v))
        object.__setattr__(self, "width", float(xmax - xmin))
        object.__setattr__(self, "height", float(ymax - ymin))

    def contains(self, point: Sequence[float], margin: float = 0.0) -> bool:
        """True if ``point`` is inside the arena, at least ``margin`` metres from every wall.

        Args:
            point: (x, y), metres.
            margin: distance to keep from the walls, metres.

        Returns:
            Whether the point is inside.

        Example:
            ok = state.arena.contains(goal, margin=0.3)
        """
        x, y = _xy(point)
        m = float(margin)
        return self.xmin + m <= x <= self.xmax - m and self.ymin + m <= y <= self.ymax - m

    def __repr__(self) -> str:
        return f"Arena(x={self.xmin}..{self.xmax}, y={self.ymin}..{self.ymax})"
