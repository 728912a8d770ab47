"""The geometric core of path planning: a reduced visibility graph of the free space of a world.

Free space is the arena shrunk by ``clearance`` minus every obstacle (and forbidden region) grown by
``clearance``. Shortest collision-free paths in such a polygonal domain are polylines that bend
only at convex corners of the grown obstacles, and each bend is tangent to the obstacle there, so
the graph keeps only those corners as nodes and only the segments tangent at both ends as edges
(the reduced visibility graph). ``lan2cb.behaviors.motion.PathPlanner`` wraps this for
generated code.

Grown shapes are polygons: a circle of radius r becomes a 16-gon whose edges are r + clearance from
the centre (its corners reach (r + clearance) / cos(pi / 16), about 2 % further); a polygon is
buffered by clearance / cos(pi / 16) with rounded corners of 4 segments per quarter turn, so every
point of the grown boundary is at least ``clearance`` from the true shape.

A built graph never changes: a query searches the roadmap plus its start and goal without adding
them to the graph (:meth:`VisibilityGraph.shortest`), so planners can be shared, queried from
several places and interrupted at any point (an exception raised asynchronously, such as the
sandbox's time budget) without leaving anything behind.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from numbers import Real

import networkx as nx
import numpy as np
import shapely
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry.base import BaseGeometry
from shapely.ops import nearest_points

from ..errors import Lan2cbError, NoPathError
from ..world.model import Shaped, World

Point = tuple[float, float]

QUAD_SEGS = 4
"""Segments per quarter circle when growing shapes (a circle becomes a 16-gon)."""
_INFLATE = 1.0 / math.cos(math.pi / (4 * QUAD_SEGS))
_EPS = 1e-6  # metres: extra growth so the grown boundary never touches the true buffer
_SNAP = 1e-6  # metres: snapped points land this far inside free space


def as_point(name: str, p: Sequence[float]) -> Point:
    """``p`` as a finite (x, y) float tuple; Lan2cbError naming ``name`` otherwise."""
    try:
        x, y = p
        x, y = float(x), float(y)
    except (TypeError, ValueError):
        raise Lan2cbError(f"{name} must be an (x, y) pair of numbers, got {p!r:.80}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise Lan2cbError(f"{name} = ({x}, {y}) is not a finite point")
    return (x, y)


def _fmt(p: Point) -> str:
    return f"({p[0]:.3f}, {p[1]:.3f})"


def _grow(shape: Shaped, clearance: float) -> BaseGeometry:
    """``shape`` grown by ``clearance``, as a polygon that contains the exact grown shape."""
    if shape.circle is not None:
        radius = (shape.circle.radius + clearance) * _INFLATE + _EPS
        return ShapelyPoint(shape.circle.center).buffer(radius, quad_segs=QUAD_SEGS)
    return shape.geometry.buffer(clearance * _INFLATE + _EPS, quad_segs=QUAD_SEGS)


class VisibilityGraph:
    """Reduced visibility graph of a world's free space, built once, queried many times.

    Nothing in it changes after it is built: the node arrays are read-only, the tables are
    tuples and ``graph`` is a frozen networkx graph.

    Args:
        world: the scene; its arena, obstacles and (if ``avoid_forbidden``) forbidden regions.
        clearance: distance to keep from obstacles, forbidden regions and walls, metres (>= 0).
        avoid_forbidden: also keep out of forbidden regions.
    """

    def __init__(self, world: World, clearance: float = 0.2, avoid_forbidden: bool = True) -> None:
        if isinstance(clearance, bool) or not isinstance(clearance, Real):
            raise Lan2cbError(f"clearance must be a number of metres, got {clearance!r}")
        if not (math.isfinite(clearance) and clearance >= 0):
            raise Lan2cbError(f"clearance must be finite and >= 0 metres, got {clearance}")
        self.clearance = float(clearance)
        self.arena = world.arena
        blockers: list[tuple[str, Shaped]] = [(f"obstacle {o.id}", o) for o in world.obstacles]
        if avoid_forbidden:
            blockers += [
                (f"forbidden region {r.id}" + (f" ({r.name!r})" if r.name else ""), r)
                for r in world.forbidden_regions
            ]
        self.blockers: tuple[tuple[str, Shaped], ...] = tuple(blockers)
        a, c = world.arena, self.clearance
        if a.xmax - a.xmin > 2 * c and a.ymax - a.ymin > 2 * c:
            inner: BaseGeometry = shapely.box(a.xmin + c, a.ymin + c, a.xmax - c, a.ymax - c)
        else:
            inner = shapely.Polygon()
        grown = shapely.union_all([_grow(s, c) for _, s in blockers])
        free = shapely.orient_polygons(shapely.difference(inner, grown))
        shapely.prepare(free)
        self.free = free
        self._free_inner = free.buffer(-_SNAP, quad_segs=1) if not free.is_empty else free
        scale = max(1.0, abs(a.xmin), abs(a.xmax), abs(a.ymin), abs(a.ymax))
        self._tol = 1e-12 * scale * scale
        self._nodes, self._prev, self._next = self._corners(free)
        for array in (self._nodes, self._prev, self._next):
            array.flags.writeable = False
        self._pos: tuple[Point, ...] = tuple((float(x), float(y)) for x, y in self._nodes)
        edges = self._edges()
        neighbours: list[list[tuple[int, float]]] = [[] for _ in self._pos]
        for u, v, w in edges:
            neighbours[u].append((v, w))
            neighbours[v].append((u, w))
        self._adj: tuple[tuple[tuple[int, float], ...], ...] = tuple(map(tuple, neighbours))
        graph = nx.Graph()
        graph.add_nodes_from(range(len(self._pos)))
        graph.add_weighted_edges_from(edges)
        self.graph: nx.Graph = nx.freeze(graph)

    def _corners(self, free: BaseGeometry) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reflex corners of free space (convex corners of grown obstacles) and their neighbours."""
        pts, prev, nxt = [], [], []
        for poly in shapely.get_parts(free):
            for ring in [poly.exterior, *poly.interiors]:
                v = np.asarray(ring.coords)[:-1]
                if len(v) < 3:
                    continue
                a, b = np.roll(v, 1, axis=0), np.roll(v, -1, axis=0)
                turn = (v[:, 0] - a[:, 0]) * (b[:, 1] - v[:, 1]) - (v[:, 1] - a[:, 1]) * (
                    b[:, 0] - v[:, 0]
                )
                keep = turn < -self._tol  # right turn: free space is on the left of every ring
                pts.append(v[keep])
                prev.append(a[keep])
                nxt.append(b[keep])
        if not pts:
            empty = np.zeros((0, 2))
            return empty, empty, empty
        return np.concatenate(pts), np.concatenate(prev), np.concatenate(nxt)

    def _sign(self, v: np.ndarray) -> np.ndarray:
        return np.where(np.abs(v) <= self._tol, 0.0, np.sign(v))

    def _tangent(self, others: np.ndarray) -> np.ndarray:
        """(n, m) mask: the line from node i to point ``others[j]`` is tangent at node i."""
        p, a, b = self._nodes[:, None, :], self._prev[:, None, :], self._next[:, None, :]
        w = others[None, :, :] - p

        def cross(u: np.ndarray) -> np.ndarray:
            return w[..., 0] * (u[..., 1] - p[..., 1]) - w[..., 1] * (u[..., 0] - p[..., 0])

        return self._sign(cross(a)) * self._sign(cross(b)) >= 0

    def _edges(self) -> list[tuple[int, int, float]]:
        """The roadmap's edges (i, j, length): free segments tangent at both corners."""
        if len(self._nodes) < 2:
            return []
        tangent = self._tangent(self._nodes)
        cand = np.triu(tangent & tangent.T, k=1)
        i, j = np.nonzero(cand)
        lines = shapely.linestrings(np.stack([self._nodes[i], self._nodes[j]], axis=1))
        ok = shapely.covers(self.free, lines)
        i, j = i[ok], j[ok]
        length = np.hypot(*(self._nodes[i] - self._nodes[j]).T)
        return list(zip(i.tolist(), j.tolist(), length.tolist(), strict=True))

    def is_free(self, point: Point) -> bool:
        """True if ``point`` keeps the clearance from every blocker and wall."""
        return bool(shapely.covers(self.free, ShapelyPoint(point)))

    def segment_is_free(self, a: Point, b: Point) -> bool:
        """True if the straight segment a-b keeps the clearance everywhere."""
        if a == b:
            return self.is_free(a)
        return bool(shapely.covers(self.free, shapely.LineString([a, b])))

    def _snap(self, p: Point) -> Point:
        if self._free_inner.is_empty:
            raise NoPathError(
                f"no free space at all: a clearance of {self.clearance} m from walls and "
                "obstacles leaves no room"
            )
        q = nearest_points(self._free_inner, ShapelyPoint(p))[0]
        return (float(q.x), float(q.y))

    def blocker_at(self, p: Point) -> str | None:
        """The name of the obstacle or forbidden region containing ``p`` (None if none)."""
        for name, shape in self.blockers:
            if shape.contains(p):
                return name
        return None

    def free_start(self, start: Point) -> Point:
        """``start``, or the nearest free point if it is within the clearance margin."""
        return start if self.is_free(start) else self._snap(start)

    def free_goal(self, start: Point, goal: Point) -> Point:
        """``goal``, or the nearest free point if it is only within the clearance margin.

        Raises NoPathError when the goal is outside the arena or inside a blocker.
        """
        if self.is_free(goal):
            return goal
        if not self.arena.contains(goal):
            a = self.arena
            raise NoPathError(
                f"no collision-free path from {_fmt(start)} to {_fmt(goal)}: the goal is outside "
                f"the arena [{a.xmin}, {a.xmax}] x [{a.ymin}, {a.ymax}]"
            )
        inside = self.blocker_at(goal)
        if inside is not None:
            raise NoPathError(
                f"no collision-free path from {_fmt(start)} to {_fmt(goal)}: the goal is inside "
                f"{inside}"
            )
        return self._snap(goal)

    def _visible(self, p: Point) -> tuple[np.ndarray, np.ndarray]:
        """Indices of the nodes visible from ``p`` along tangent lines, and their distances."""
        if not len(self._nodes):
            return np.zeros(0, dtype=int), np.zeros(0)
        pt = np.array([p])
        cand = np.nonzero(self._tangent(pt)[:, 0])[0]
        if not len(cand):
            return cand, np.zeros(0)
        seg = np.stack([self._nodes[cand], np.broadcast_to(pt, (len(cand), 2))], axis=1)
        ok = shapely.covers(self.free, shapely.linestrings(seg))
        cand = cand[ok]
        return cand, np.hypot(*(self._nodes[cand] - pt).T)

    def shortest(self, start: Point, goal: Point) -> list[Point]:
        """Corners of the shortest free polyline from a free ``start`` to a free ``goal``.

        Both points must be free (see ``free_start``, ``free_goal``). Returns the points
        after ``start``, the last one being ``goal``. Raises NoPathError if none exists.

        The search (A* with the straight-line distance to the goal) runs on the roadmap plus the
        segments from ``start`` and to ``goal``, kept in local tables: the graph is only read.
        """
        if start == goal or self.segment_is_free(start, goal):
            return [goal]
        s_nodes, s_dist = self._visible(start)
        g_nodes, g_dist = self._visible(goal)
        route = None
        if len(s_nodes) and len(g_nodes):
            to_goal = dict(zip(g_nodes.tolist(), g_dist.tolist(), strict=True))
            route = self._search(goal, s_nodes.tolist(), s_dist.tolist(), to_goal)
        if route is None:
            raise NoPathError(
                f"no collision-free path from {_fmt(start)} to {_fmt(goal)}: obstacles, forbidden "
                f"regions and walls (clearance {self.clearance} m) separate them"
            )
        pos = self._pos
        return [pos[u] for u in route] + [goal]

    def _search(
        self, goal: Point, first: list[int], first_cost: list[float], to_goal: dict[int, float]
    ) -> list[int] | None:
        """Corner indices of the shortest route start -> ``first[k]`` -> ... -> goal, or None.

        Args:
            goal: the goal point (for the heuristic).
            first: corners visible from the start; ``first_cost`` their distances.
            to_goal: {corner visible from the goal: its distance to the goal}.
        """
        gx, gy = goal
        h = np.hypot(self._nodes[:, 0] - gx, self._nodes[:, 1] - gy).tolist()
        adj = self._adj
        cost: dict[int, float] = {}
        parent: dict[int, int] = {}
        for u, d in zip(first, first_cost, strict=True):
            if d < cost.get(u, math.inf):
                cost[u] = d
                parent[u] = -1
        heap = [(d + h[u], d, u) for u, d in cost.items()]
        heapq.heapify(heap)
        done: set[int] = set()
        best, last = math.inf, -1  # cost of the best route to the goal found, its last corner
        pop, push = heapq.heappop, heapq.heappush
        while heap:
            f, g, u = pop(heap)
            if f >= best:  # no open route can beat the best one (h never overestimates)
                break
            if u in done:
                continue
            done.add(u)
            d = to_goal.get(u)
            if d is not None and g + d < best:
                best, last = g + d, u
            for v, w in adj[u]:
                c = g + w
                if c < cost.get(v, math.inf) and v not in done:
                    cost[v] = c
                    parent[v] = u
                    push(heap, (c + h[v], c, v))
        if last < 0:
            return None
        route = [last]
        while parent[route[-1]] >= 0:
            route.append(parent[route[-1]])
        route.reverse()
        return route
