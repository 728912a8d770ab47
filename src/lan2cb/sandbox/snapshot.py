"""The read-only ``state`` object generated code receives, built inside the sandbox worker.

The static scene (arena, regions, obstacles, robot and object properties) is rebuilt once from the
world the host sends at start; every tick adds the dynamic part (time, robot and object positions,
coverage). The dynamic part comes as one dict per robot and object, or in the compact form of
large teams: ``"robots": {"id": [...], "position": [x0, y0, x1, ...], "velocity": [...],
"heading": [...], "done": [...]}`` and ``"objects": {"id", "position", "velocity"}`` likewise
(flat columns); robot and object views are built only when a unit asks for them. Everything a unit can reach is immutable: named tuples, tuples and views whose
attributes cannot be set. Positions are (x, y) tuples in metres, velocities (vx, vy) in m/s, angles
in radians.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial
from typing import Any

from pydantic import ConfigDict, Field

from ..world.model import (
    Arena,
    Circle,
    HerdingParams,
    Obstacle,
    Point,
    Region,
    Robot,
    TargetMotion,
    World,
    WorldObject,
)
from .views import (
    EMPTY_MEMORY,
    ArenaView,
    FrozenDict,
    NodeView,
    ObjectView,
    ObstacleView,
    RegionView,
    RobotView,
    _Frozen,
    _xy,
)

_FROZEN = ConfigDict(frozen=True)


class FrozenCircle(Circle):
    """A :class:`~lan2cb.world.model.Circle` whose fields cannot be set."""

    model_config = _FROZEN


class FrozenRegion(Region):
    """A region whose fields cannot be set; its polygon is a tuple of points."""

    model_config = _FROZEN
    circle: FrozenCircle | None = None
    polygon: tuple[Point, ...] | None = None


class FrozenObstacle(Obstacle):
    """An obstacle whose fields cannot be set; its polygon is a tuple of points."""

    model_config = _FROZEN
    circle: FrozenCircle | None = None
    polygon: tuple[Point, ...] | None = None


class FrozenArena(Arena):
    """An arena whose fields cannot be set."""

    model_config = _FROZEN


class FrozenRobot(Robot):
    """A robot whose fields cannot be set."""

    model_config = _FROZEN


class FrozenTargetMotion(TargetMotion):
    """A target motion whose fields cannot be set; its path is a tuple of points."""

    model_config = _FROZEN
    path: tuple[Point, ...] | None = None


class FrozenObject(WorldObject):
    """An object whose fields cannot be set."""

    model_config = _FROZEN
    motion: FrozenTargetMotion | None = None


class FrozenHerding(HerdingParams):
    """Herding parameters that cannot be set."""

    model_config = _FROZEN


class FrozenWorld(World):
    """A :class:`~lan2cb.world.model.World` that nothing can change: every model is frozen and
    every list is a tuple. The sandbox worker hands only this copy to the library, so no code
    unit can change the scene another unit's library calls see.

    Example:
        world = freeze_world(world); world.obstacles  # a tuple of frozen obstacles
    """

    model_config = _FROZEN
    arena: FrozenArena
    herding: FrozenHerding = Field(default_factory=FrozenHerding)
    robots: tuple[FrozenRobot, ...] = Field(min_length=1)
    objects: tuple[FrozenObject, ...] = ()
    regions: tuple[FrozenRegion, ...] = ()
    obstacles: tuple[FrozenObstacle, ...] = ()

    @property
    def forbidden_regions(self) -> tuple[Region, ...]:  # type: ignore[override]
        return tuple(r for r in self.regions if r.forbidden)


def freeze_world(world: World) -> FrozenWorld:
    """A frozen copy of ``world`` (the world itself if it is frozen already).

    Args:
        world: a validated scene.

    Returns:
        An equal :class:`FrozenWorld`: frozen models, tuples instead of lists.

    Example:
        scene_world = freeze_world(world_from_data(data))
    """
    if isinstance(world, FrozenWorld):
        return world
    return FrozenWorld.model_validate(world.model_dump())


class Scene:
    """The static part of the state, built once per worker from the trusted world.

    Args:
        world: the validated scene; the scene keeps a frozen copy (:func:`freeze_world`), which
            is what the library receives for ``state.world``, and the views show its shapes.

    Example:
        state = StateView(Scene(world), dynamic_state)
    """

    __slots__ = (
        "arena",
        "dt",
        "objects",
        "obstacle_index",
        "obstacles",
        "region_index",
        "regions",
        "robot_order",
        "robot_rows",
        "robots",
        "world",
    )  # fmt: skip

    def __init__(self, world: World) -> None:
        world = freeze_world(world)
        a = world.arena
        self.world = world
        self.dt = float(world.dt)
        self.arena = ArenaView(a.xmin, a.xmax, a.ymin, a.ymax)
        self.regions = tuple(RegionView(r) for r in world.regions)
        self.obstacles = tuple(ObstacleView(o) for o in world.obstacles)
        self.region_index = {r.id: r for r in self.regions}
        self.obstacle_index = {o.id: o for o in self.obstacles}
        self.robots = {
            r.id: (r.kind, float(r.radius), float(r.max_speed), float(r.max_accel),
                   float(r.max_turn_rate), float(r.sensing_radius), r.color,
                   (float(r.position[0]), float(r.position[1])))
            for r in world.robots
        }  # fmt: skip
        self.objects = {o.id: (o.kind, o.color, float(o.radius)) for o in world.objects}
        self.robot_order = [r.id for r in world.robots]
        self.robot_rows = {rid: i for i, rid in enumerate(self.robot_order)}


def node_group(idx: int) -> str:
    """The memory group of a behavior-tree node's units (its execute, trigger and finished share
    one ``memory``), e.g. ``node3``; ``state.node(3).memory`` reads this group's memory.

    Example:
        sb.load("node3.execute", "execute", code, [0], memory_group=node_group(3))
    """
    return f"node{idx}"


class NodeData:
    """What node views show besides a tick's rows, kept by the worker: each node's points (sent
    when the tree changes) and a reader of node memories.

    Args:
        points: {idx: tuple of (x, y)}.
        memory: ``memory(idx)`` -> the node's memory as a dict of read-only JSON values (the
            contents of its :class:`~.views.FrozenDict`); None: every node's memory is {}.

    Example:
        state = StateView(scene, dynamic_state, NodeData({1: ((2.0, 3.0),)}, worker.node_memory))
    """

    __slots__ = ("memory", "points")

    def __init__(self, points: dict[int, tuple[tuple[float, float], ...]] | None = None,
                 memory: Callable[[int], dict[str, Any]] | None = None) -> None:  # fmt: skip
        self.points = points or {}
        self.memory = memory


def node_points(raw: Any) -> dict[int, tuple[tuple[float, float], ...]]:
    """Node points from their wire form ``{"idx": [[x, y], ...]}`` (tuples, by int idx).

    Example:
        node_points({"1": [[2, 3]]})  # {1: ((2.0, 3.0),)}
    """
    return {int(k): tuple(_xy(p) for p in v) for k, v in (raw or {}).items()}


_NO_NODE_DATA = NodeData()


class StateView(_Frozen):
    """The world at this tick (read-only).

    Attributes:
        time: simulated time, seconds.
        dt: simulation time step, seconds.
        robots: tuple of RobotView, in world order.
        objects: tuple of ObjectView, in world order.
        regions: tuple of RegionView.
        obstacles: tuple of ObstacleView.
        arena: the ArenaView.
        robot_ids: tuple of robot ids, in world order.
        world: the scene itself; pass it wherever the library asks for a ``world``.
        root: the NodeView of the behavior tree's root (the whole mission).
        nodes: tuple of NodeView, every node of the behavior tree, root first.

    Example:
        far = [r.id for r in state.robots if state.region(0).distance(r.position) > 1.0]
    """

    __slots__ = ("_blocked", "_by_id", "_coverage", "_data", "_extra", "_lazy", "_nodes",
                 "_objects", "_objects_by_id", "_robots", "_scene")  # fmt: skip

    def __init__(self, scene: Scene, data: dict[str, Any], nodes: NodeData | None = None) -> None:
        put = object.__setattr__
        put(self, "_scene", scene)
        put(self, "_data", data)
        put(self, "_extra", nodes or _NO_NODE_DATA)
        for name in ("_robots", "_by_id", "_objects", "_objects_by_id", "_coverage", "_nodes",
                     "_lazy", "_blocked"):  # fmt: skip
            put(self, name, None)

    @property
    def time(self) -> float:
        """Simulated time, seconds."""
        return float(self._data.get("time", 0.0))

    @property
    def dt(self) -> float:
        """Simulation time step, seconds."""
        return self._scene.dt

    @property
    def arena(self) -> ArenaView:
        """The arena."""
        return self._scene.arena

    @property
    def regions(self) -> tuple[RegionView, ...]:
        """Every region."""
        return self._scene.regions

    @property
    def obstacles(self) -> tuple[ObstacleView, ...]:
        """Every obstacle."""
        return self._scene.obstacles

    @property
    def world(self) -> StateView:
        """This state, to pass where the library asks for a ``world`` (it uses the static scene)."""
        return self

    @property
    def robots(self) -> tuple[RobotView, ...]:
        """Every robot at this tick, in world order."""
        if self._robots is None:
            raw = self._data.get("robots", ())
            if type(raw) is dict:
                views = self._compact_robots(raw)
            else:
                views = [self._robot_view(r) for r in raw]
            object.__setattr__(self, "_robots", tuple(views))
        return self._robots  # type: ignore[return-value]

    def _blocked_ids(self) -> frozenset[int]:
        """The ids of the robots reported stuck (the state's ``"blocked"`` list)."""
        if self._blocked is None:
            object.__setattr__(self, "_blocked", frozenset(self._data.get("blocked") or ()))
        return self._blocked  # type: ignore[return-value]

    def _robot_view(self, r: dict[str, Any]) -> RobotView:
        """The view of one robot of the per-robot form."""
        rid = int(r["id"])
        kind, radius, vmax, amax, turn, sense, color, start = self._scene.robots[rid]
        px, py = r["position"]
        vx, vy = r.get("velocity") or (0.0, 0.0)
        vx, vy = float(vx), float(vy)
        heading = float(r.get("heading", 0.0))
        done = r.get("done") is True
        return RobotView(rid, kind, (float(px), float(py)), (vx, vy), heading, radius, vmax,
                         amax, turn, sense, color, math.hypot(vx, vy), start, done,
                         rid in self._blocked_ids())  # fmt: skip

    def _compact_robots(self, cols: dict[str, Any]) -> list[RobotView]:
        """Every robot's view from the compact form, in one pass (as :meth:`_robot_at` for each)."""
        static = self._scene.robots
        ids = cols["id"]
        n = len(ids)
        pos = list(map(float, cols["position"]))
        vel = list(map(float, cols.get("velocity") or ())) or [0.0] * (2 * n)
        heads = list(map(float, cols.get("heading") or ())) or [0.0] * n
        dones = cols.get("done") or [False] * n
        make = tuple.__new__
        hypot = math.hypot
        blocked = self._blocked_ids()
        views = []
        for i, rid in enumerate(ids):
            kind, radius, vmax, amax, turn, sense, color, start = static[int(rid)]
            vx, vy = vel[2 * i], vel[2 * i + 1]
            views.append(make(RobotView, (int(rid), kind, (pos[2 * i], pos[2 * i + 1]), (vx, vy),
                                          heads[i], radius, vmax, amax, turn, sense, color,
                                          hypot(vx, vy), start, dones[i] is True,
                                          int(rid) in blocked)))  # fmt: skip
        return views

    def _robot_at(self, i: int) -> RobotView:
        """The view of robot row ``i`` of the compact form (the same as the per-robot form's)."""
        cols = self._data["robots"]
        rid = int(cols["id"][i])
        kind, radius, vmax, amax, turn, sense, color, start = self._scene.robots[rid]
        pos, vel = cols["position"], cols.get("velocity")
        px, py = float(pos[2 * i]), float(pos[2 * i + 1])
        vx, vy = (float(vel[2 * i]), float(vel[2 * i + 1])) if vel else (0.0, 0.0)
        heads, dones = cols.get("heading"), cols.get("done")
        heading = float(heads[i]) if heads else 0.0
        done = bool(dones) and dones[i] is True
        return RobotView(rid, kind, (px, py), (vx, vy), heading, radius, vmax, amax, turn, sense,
                         color, math.hypot(vx, vy), start, done, rid in self._blocked_ids())  # fmt: skip

    @property
    def robot_ids(self) -> tuple[int, ...]:
        """Robot ids, in world order."""
        raw = self._data.get("robots", ())
        if type(raw) is dict and self._robots is None:
            return tuple(int(rid) for rid in raw["id"])
        return tuple(r.id for r in self.robots)

    @property
    def objects(self) -> tuple[ObjectView, ...]:
        """Every object at this tick, in world order."""
        if self._objects is None:
            static = self._scene.objects
            views = []
            raw = self._data.get("objects", ())
            if type(raw) is dict:  # the compact form: flat columns
                pos, vel = raw["position"], raw.get("velocity")
                rows = [(oid, (pos[2 * j], pos[2 * j + 1]),
                         (vel[2 * j], vel[2 * j + 1]) if vel else None)
                        for j, oid in enumerate(raw["id"])]  # fmt: skip
            else:
                rows = [(o["id"], o["position"], o.get("velocity")) for o in raw]
            for oid_raw, (px, py), velocity in rows:
                oid = int(oid_raw)
                kind, color, radius = static[oid]
                vx, vy = velocity or (0.0, 0.0)
                views.append(ObjectView(oid, kind, color, (float(px), float(py)),
                                        (float(vx), float(vy)), radius))  # fmt: skip
            object.__setattr__(self, "_objects", tuple(views))
        return self._objects  # type: ignore[return-value]

    def robot(self, robot_id: int) -> RobotView:
        """The RobotView with this id (KeyError if there is none).

        Its ``heading`` (radians, world frame, 0 = +x, pi/2 = +y/north): a unicycle's body
        orientation; for a holonomic robot the direction of its last commanded motion (turn_to sets
        it; on a fleet, its measured yaw).

        Example:
            p = state.robot(0).position
        """
        raw = self._data.get("robots", ())
        if type(raw) is dict and self._robots is None:  # one view, without building them all
            return self._compact_robot(raw, robot_id)
        if self._by_id is None:
            object.__setattr__(self, "_by_id", {r.id: r for r in self.robots})
        try:
            return self._by_id[robot_id]  # type: ignore[index]
        except (KeyError, TypeError):
            pass
        raise KeyError(f"no robot with id {robot_id!r:.40}")  # no __context__

    def _compact_robot(self, cols: dict[str, Any], robot_id: int) -> RobotView:
        """One robot's view from the compact form (rows by id, the views built so far)."""
        lazy = self._lazy
        if lazy is None:
            ids = cols["id"]
            scene = self._scene
            rows = (
                scene.robot_rows if ids == scene.robot_order else {r: i for i, r in enumerate(ids)}
            )
            lazy = (rows, {})
            object.__setattr__(self, "_lazy", lazy)
        rows, views = lazy
        try:
            i = rows[robot_id]
        except (KeyError, TypeError):
            i = None
        if i is None:
            raise KeyError(f"no robot with id {robot_id!r:.40}")  # no __context__
        view = views.get(i)
        if view is None:
            view = views[i] = self._robot_at(i)
        return view  # type: ignore[no-any-return]

    def object(self, object_id: int) -> ObjectView:
        """The ObjectView with this id (KeyError if there is none).

        Example:
            target = state.object(4).position
        """
        if self._objects_by_id is None:
            object.__setattr__(self, "_objects_by_id", {o.id: o for o in self.objects})
        try:
            return self._objects_by_id[object_id]  # type: ignore[index]
        except (KeyError, TypeError):
            pass
        raise KeyError(f"no object with id {object_id!r:.40}")  # no __context__

    def region(self, region_id: int) -> RegionView:
        """The RegionView with this id (KeyError if there is none).

        Example:
            pen = state.region(0)
        """
        try:
            return self._scene.region_index[region_id]
        except (KeyError, TypeError):
            pass
        raise KeyError(f"no region with id {region_id!r:.40}")  # no __context__

    def obstacle(self, obstacle_id: int) -> ObstacleView:
        """The ObstacleView with this id (KeyError if there is none).

        Example:
            rock = state.obstacle(0).circle
        """
        try:
            return self._scene.obstacle_index[obstacle_id]
        except (KeyError, TypeError):
            pass
        raise KeyError(f"no obstacle with id {obstacle_id!r:.40}")  # no __context__

    @property
    def nodes(self) -> tuple[NodeView, ...]:
        """Every node of the behavior tree at this tick, root first (empty outside a run)."""
        if self._nodes is None:
            views = []
            extra = self._extra
            read = extra.memory
            for n in self._data.get("nodes", ()):
                idx, name, node_type, status, started, finished, robots = n[:7]
                i = int(idx)
                points = (tuple(_xy(p) for p in n[7]) if len(n) > 7 and n[7]
                          else extra.points.get(i, ()))  # fmt: skip
                status = str(status)
                memory = (EMPTY_MEMORY if read is None or status == "Idle"
                          else FrozenDict(load=partial(read, i)))  # fmt: skip
                views.append(NodeView(i, str(name), str(node_type), status,
                                      None if started is None else float(started),
                                      None if finished is None else float(finished),
                                      tuple(int(r) for r in robots), points, memory))  # fmt: skip
            object.__setattr__(self, "_nodes", tuple(views))
        return self._nodes  # type: ignore[return-value]

    @property
    def root(self) -> NodeView:
        """The root of the behavior tree (the whole mission): its status is "Success" once every
        task of the tree has finished."""
        if not self.nodes:
            raise KeyError("there is no behavior tree in this state")
        return self.nodes[0]

    def node(self, idx: int) -> NodeView:
        """The NodeView of the behavior-tree node with this idx, as in the tree shown in the
        prompt (KeyError if there is none).

        Example:
            done = state.node(3).status == "Success"
        """
        for view in self.nodes:
            if view.idx == idx:
                return view
        raise KeyError(f"no node with idx {idx!r:.40} in the behavior tree")

    def coverage(self, region_id: int) -> float:
        """Fraction of a region covered (seen by some robot) so far.

        Args:
            region_id: the region's id.

        Returns:
            Coverage between 0.0 and 1.0 (0.0 when not measured).

        Example:
            done = state.coverage(2) >= 0.95
        """
        self.region(region_id)
        if self._coverage is None:
            raw = self._data.get("coverage") or {}
            object.__setattr__(self, "_coverage", {int(k): float(v) for k, v in raw.items()})
        value = self._coverage.get(region_id, 0.0)  # type: ignore[union-attr]
        return value if math.isfinite(value) else 0.0

    def __repr__(self) -> str:
        return (
            f"State(time={self.time:g}, robots={len(self.robots)}, objects={len(self.objects)}, "
            f"regions={len(self.regions)}, obstacles={len(self.obstacles)})"
        )
