"""Barrier-certificate machinery of the safety shield (:mod:`.shield`): geometry and the per-robot QP.

The static scene (obstacles and forbidden regions, circles or polygons) becomes numpy arrays once;
every per-tick query (point and swept distances, inside tests, nearby pairs) is vectorised over
robots, with no shapely call. Circles are exact discs here (shapely's 64-gon lies inside them).
Single-integrator barrier certificates (Wang, Ames, Egerstedt 2017): for each clearance h >= 0
(metres) a robot's velocity must satisfy dh/dt >= -gamma h, a pair constraint split half-half.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial import cKDTree

from lan2cb.world.model import World

if TYPE_CHECKING:
    from .smallteam import Scan

KIND_ARENA, KIND_OBSTACLE, KIND_FORBIDDEN, KIND_SEPARATION = 0, 1, 2, 3
"""Constraint kinds; the shield's intervention reason of kind ``k`` is ``REASONS[k + 2]``."""

_TINY = 1e-300
_NONE = np.zeros(0, dtype=int)
_EMPTY = np.zeros(0)
_NONE.flags.writeable = _EMPTY.flags.writeable = False
_LINE_PAIRS = tuple(np.triu_indices(k, 1) for k in range(17))
_WALL_NORMALS = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])


def point_segment(
    px: np.ndarray, py: np.ndarray, ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distance from points ``p`` to segments ``a -> b``, elementwise with broadcasting.

    Args:
        px: x of the points, metres (``py``, and the segment ends ``ax, ay, bx, by``, likewise).

    Returns:
        (distance in metres, x and y of the nearest segment point).

    Example:
        d, qx, qy = point_segment(x, y, ex0, ey0, ex1, ey1)
    """
    ux = bx - ax
    uy = by - ay
    t = ((px - ax) * ux + (py - ay) * uy) / np.maximum(ux * ux + uy * uy, _TINY)
    t = np.minimum(np.maximum(t, 0.0), 1.0)
    qx = ax + t * ux
    qy = ay + t * uy
    dx = px - qx
    dy = py - qy
    return np.sqrt(dx * dx + dy * dy), qx, qy


def swept_edge_distance(
    px: np.ndarray, py: np.ndarray, dx: np.ndarray, dy: np.ndarray,
    ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """Smallest distance between straight moves ``p -> p + d`` and segments ``a -> b`` (1-D arrays).

    Args:
        px: x of the start points, metres (``py`` likewise); ``dx, dy``: displacements, metres;
            ``ax, ay, bx, by``: segment ends, metres.

    Returns:
        (K,) distances in metres; 0 where a move crosses its segment.

    Example:
        d = swept_edge_distance(x, y, vx * dt, vy * dt, ex0, ey0, ex1, ey1)
    """
    qx = px + dx
    qy = py + dy
    dist, _, _ = point_segment(
        np.concatenate((px, qx, ax, bx)), np.concatenate((py, qy, ay, by)),
        np.concatenate((ax, ax, px, px)), np.concatenate((ay, ay, py, py)),
        np.concatenate((bx, bx, qx, qx)), np.concatenate((by, by, qy, qy)),
    )  # fmt: skip
    ex = bx - ax
    ey = by - ay
    o1 = ex * (py - ay) - ey * (px - ax)
    o2 = ex * (qy - ay) - ey * (qx - ax)
    o3 = dx * (ay - py) - dy * (ax - px)
    o4 = dx * (by - py) - dy * (bx - px)
    crossing = (o1 * o2 < 0.0) & (o3 * o4 < 0.0)
    return np.where(crossing, 0.0, dist.reshape(4, -1).min(axis=0))


def swept_pair_distance2(
    rx: np.ndarray, ry: np.ndarray, dx: np.ndarray, dy: np.ndarray
) -> np.ndarray:
    """Smallest squared norm of ``r + t d`` over t in [0, 1], elementwise.

    Args:
        rx: x of the relative positions ``p_i - p_j``, metres (``ry`` likewise); ``dx, dy``: relative
            displacements ``(v_i - v_j) dt``, metres.

    Returns:
        Squared distances in m^2 (exactly ``rx * rx + ry * ry`` when ``d`` is 0).

    Example:
        d2 = swept_pair_distance2(xi - xj, yi - yj, (vxi - vxj) * dt, (vyi - vyj) * dt)
    """
    t = -(rx * dx + ry * dy) / np.maximum(dx * dx + dy * dy, _TINY)
    t = np.minimum(np.maximum(t, 0.0), 1.0)
    cx = rx + t * dx
    cy = ry + t * dy
    return cx * cx + cy * cy


def _crossings(
    x: np.ndarray, y: np.ndarray, x0: np.ndarray, y0: np.ndarray, x1: np.ndarray, y1: np.ndarray
) -> np.ndarray:
    """Even-odd ray casting along +x: (K, 1) points against (K, M) edges; (K,) True = inside."""
    straddle = (y0 > y) != (y1 > y)
    xint = x0 + (y - y0) * (x1 - x0) / np.where(straddle, y1 - y0, 1.0)
    return (np.count_nonzero(straddle & (x < xint), axis=1) % 2) == 1


@dataclass(frozen=True)
class StaticGeometry:
    """Obstacles and forbidden regions as arrays (metres).

    Circles: centres ``cx, cy``, radii ``cr``, kind (``KIND_OBSTACLE``/``KIND_FORBIDDEN``), id.
    Polygon edges, flat: ends ``ex0, ey0, ex1, ey1`` and owner ``epoly``. Polygons padded to the
    largest vertex count with zero-length edges at their first vertex: ``qx0, qy0, qx1, qy1``
    (P, M), bounding boxes ``pbox`` (P, 4), kind ``pkind`` and id ``pid``.
    """

    cx: np.ndarray
    cy: np.ndarray
    cr: np.ndarray
    ckind: np.ndarray
    cid: np.ndarray
    ex0: np.ndarray
    ey0: np.ndarray
    ex1: np.ndarray
    ey1: np.ndarray
    epoly: np.ndarray
    qx0: np.ndarray
    qy0: np.ndarray
    qx1: np.ndarray
    qy1: np.ndarray
    pbox: np.ndarray
    pkind: np.ndarray
    pid: np.ndarray

    @classmethod
    def from_world(cls, world: World) -> StaticGeometry:
        """The obstacles and forbidden regions of ``world`` as arrays.

        Args:
            world: the scene.

        Returns:
            The geometry, ready for per-tick queries.

        Example:
            geo = StaticGeometry.from_world(world)
        """
        shapes = [(o, KIND_OBSTACLE) for o in world.obstacles]
        shapes += [(r, KIND_FORBIDDEN) for r in world.forbidden_regions]
        circles = [(s.circle, k, s.id) for s, k in shapes if s.circle is not None]
        polys = [(np.asarray(s.polygon, dtype=np.float64), k, s.id) for s, k in shapes if s.polygon]
        counts = [len(v) for v, _, _ in polys]
        m = max(counts, default=1)
        pad = np.zeros((4, len(polys), m))  # x0, y0, x1, y1
        for k, (v, _, _) in enumerate(polys):
            nxt = np.roll(v, -1, axis=0)
            pad[:, k, :] = [[v[0, 0]], [v[0, 1]], [v[0, 0]], [v[0, 1]]]
            pad[:, k, : len(v)] = [v[:, 0], v[:, 1], nxt[:, 0], nxt[:, 1]]
        flat = np.concatenate([np.arange(n) + k * m for k, n in enumerate(counts)] + [[]]).astype(
            int
        )
        edges = pad.reshape(4, -1)[:, flat]
        c = np.array([ci.center for ci, _, _ in circles], dtype=np.float64).reshape(-1, 2)
        boxes = [(v[:, 0].min(), v[:, 1].min(), v[:, 0].max(), v[:, 1].max()) for v, _, _ in polys]
        return cls(
            cx=c[:, 0].copy(), cy=c[:, 1].copy(),
            cr=np.array([ci.radius for ci, _, _ in circles], dtype=np.float64),
            ckind=np.array([k for _, k, _ in circles], dtype=int),
            cid=np.array([i for _, _, i in circles], dtype=int),
            ex0=edges[0], ey0=edges[1], ex1=edges[2], ey1=edges[3],
            epoly=np.repeat(np.arange(len(polys)), counts).astype(int),
            qx0=pad[0], qy0=pad[1], qx1=pad[2], qy1=pad[3],
            pbox=np.array(boxes, dtype=np.float64).reshape(-1, 4),
            pkind=np.array([k for _, k, _ in polys], dtype=int),
            pid=np.array([i for _, _, i in polys], dtype=int),
        )  # fmt: skip

    def polygon_signed_distance(
        self, px: np.ndarray, py: np.ndarray, poly: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signed distance from each point to its polygon (negative inside).

        Args:
            px: (K,) x of the points, metres (``py`` likewise); ``poly``: (K,) polygon indices.

        Returns:
            (signed distance in metres, x and y of the nearest boundary point), each (K,).

        Example:
            sd, qx, qy = geo.polygon_signed_distance(x[rows], y[rows], polys)
        """
        x0, y0, x1, y1 = self.qx0[poly], self.qy0[poly], self.qx1[poly], self.qy1[poly]
        x, y = px[:, None], py[:, None]
        d, qx, qy = point_segment(x, y, x0, y0, x1, y1)
        k = np.argmin(d, axis=1)
        rows = np.arange(len(px))
        dist = d[rows, k]
        return np.where(_crossings(x, y, x0, y0, x1, y1), -dist, dist), qx[rows, k], qy[rows, k]

    def inside_pairs(self, px: np.ndarray, py: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every (point, polygon) pair with the point inside the polygon.

        Args:
            px: (N,) x of the points, metres (``py`` likewise).

        Returns:
            (point indices, polygon indices), equal-length int arrays.

        Example:
            rows, polys = geo.inside_pairs(positions[:, 0], positions[:, 1])
        """
        b = self.pbox
        x, y = px[:, None], py[:, None]
        ri, pk = np.nonzero((x >= b[:, 0]) & (x <= b[:, 2]) & (y >= b[:, 1]) & (y <= b[:, 3]))
        if not len(ri):
            return ri, pk
        keep = _crossings(x[ri], y[ri], self.qx0[pk], self.qy0[pk], self.qx1[pk], self.qy1[pk])
        return ri[keep], pk[keep]


@dataclass(frozen=True)
class Neighbourhood:
    """The constraints near enough to matter in one tick (row indices into the robot arrays).

    ``pair_i < pair_j``: robot pairs, centre distance ``pair_d``; ``circ_r, circ_k``: robot and
    circle, centre distance ``circ_d``; ``edge_r, edge_e``: robot and polygon edge, distance
    ``edge_d`` and nearest point ``edge_qx, edge_qy``; ``in_r, in_p``: robot whose centre is inside
    polygon ``in_p`` (whose edges are then left out). Distances in metres.
    """

    pair_i: np.ndarray
    pair_j: np.ndarray
    pair_d: np.ndarray
    circ_r: np.ndarray
    circ_k: np.ndarray
    circ_d: np.ndarray
    edge_r: np.ndarray
    edge_e: np.ndarray
    edge_d: np.ndarray
    edge_qx: np.ndarray
    edge_qy: np.ndarray
    in_r: np.ndarray
    in_p: np.ndarray


class PairTable:
    """A symmetric per-pair quantity of robots that depends only on their classes (the minimum
    separation: on their radii), indexed like the (N, N) matrix it stands for.

    Args:
        table: (K, K) value per pair of classes.
        classes: (N,) class of each robot, world order.

    Example:
        ds = PairTable(np.array([[0.35]]), np.zeros(3, dtype=int)); ds[i, j]
    """

    def __init__(self, table: np.ndarray, classes: np.ndarray) -> None:
        self.table = np.asarray(table, dtype=np.float64)
        self.classes = np.asarray(classes, dtype=np.intp)

    def __getitem__(self, key: tuple[np.ndarray | int, np.ndarray | int]) -> np.ndarray:
        i, j = key
        return self.table[self.classes[i], self.classes[j]]  # type: ignore[no-any-return]

    def max(self) -> float:
        """The largest value of any pair (every class occurs)."""
        return float(self.table.max())

    def uniform(self) -> bool:
        """True when every pair has the same value."""
        return bool(np.all(self.table == self.table.flat[0]))

    def tolist(self) -> list[list[float]]:
        """The full (N, N) matrix as nested lists (small teams only)."""
        c = self.classes
        return self.table[c[:, None], c[None, :]].tolist()  # type: ignore[no-any-return]


def _pair_table(separation: np.ndarray | PairTable) -> PairTable:
    """A :class:`PairTable` (an (N, N) matrix becomes one class per robot)."""
    if isinstance(separation, PairTable):
        return separation
    m = np.asarray(separation, dtype=np.float64)
    return PairTable(m, np.arange(len(m)))


class Barrier:
    """Per-robot limits, the static geometry and the barrier constraints of one world.

    Args:
        world: the scene; ``separation``: ``world.min_separation`` of every pair, metres (a
            :class:`PairTable`, or the (N, N) matrix).
        margin: clearance added to each radius against walls, obstacles, forbidden regions (metres).
        gamma: barrier gain, 1/s; ``dt``: control period, seconds.

    Example:
        barrier = Barrier(world, separation, margin=0.02, gamma=4.0, dt=0.05)
    """

    def __init__(
        self,
        world: World,
        separation: np.ndarray | PairTable,
        *,
        margin: float,
        gamma: float,
        dt: float,
    ) -> None:
        robots = world.robots
        self.gamma = gamma
        self.ids = np.array([r.id for r in robots], dtype=int)
        self.vmax = np.array([r.max_speed for r in robots], dtype=np.float64)
        self.req = np.array([r.radius for r in robots], dtype=np.float64) + margin
        self.ds = separation = _pair_table(separation)
        a = world.arena
        mid = np.array([a.xmin + a.xmax, a.ymin + a.ymax]) / 2.0
        self.lo = np.minimum(np.array([a.xmin, a.ymin]) + self.req[:, None], mid)
        self.hi = np.maximum(np.array([a.xmax, a.ymax]) - self.req[:, None], mid)
        self.geo = g = StaticGeometry.from_world(world)
        self._ebox = (
            np.minimum(g.ex0, g.ex1), np.minimum(g.ey0, g.ey1),
            np.maximum(g.ex0, g.ex1), np.maximum(g.ey0, g.ey1),
        )  # fmt: skip
        # Beyond these clearances neither the barrier (h < vmax / gamma) nor one step can bind.
        horizon = max(1.0 / gamma, dt) * 1.001
        self.reach = self.vmax * horizon + 1e-9
        self._big = (self.req + self.reach)[:, None]
        self._reach4 = np.tile(self.reach, 4)
        self._pair_reach = 2.0 * float(self.vmax.max()) * horizon + 1e-9
        self._pair_max = separation.max() + self._pair_reach
        self._uniform = separation.uniform()
        self.pair_max = self._pair_max
        """Robot pairs farther apart than this (metres) can bind no constraint this tick."""

    def neighbourhood(self, p: np.ndarray) -> Neighbourhood:
        """The constraints that can bind this tick.

        Args:
            p: (N, 2) robot centres, metres.

        Returns:
            The nearby pairs, circles, polygon edges and inside-polygon robots.

        Example:
            near = barrier.neighbourhood(positions)
        """
        return self.near(p, None)

    def near(self, p: np.ndarray, scan: Scan | None) -> Neighbourhood:
        """:meth:`neighbourhood`, using what a small team's scan already found.

        Args:
            p: (N, 2) robot centres, metres; ``scan``: ``SmallTeam.scan(p)`` (its pairs, and
                nothing static when ``scan.static`` is False), or None.

        Returns:
            The nearby pairs, circles, polygon edges and inside-polygon robots.

        Example:
            near = barrier.near(positions, small.scan(positions))
        """
        g = self.geo
        x, y = p[:, 0], p[:, 1]
        if scan is not None:  # the pairs within pair_max, in query_pairs' order for one leaf
            pi, pj = np.array(scan.pi, dtype=np.intp), np.array(scan.pj, dtype=np.intp)
        else:
            pairs = cKDTree(p).query_pairs(self._pair_max, output_type="ndarray")
            pi, pj = pairs[:, 0], pairs[:, 1]
        pd = np.hypot(x[pi] - x[pj], y[pi] - y[pj])
        if not self._uniform:
            k = np.flatnonzero(pd < self.ds[pi, pj] + self._pair_reach)
            pi, pj, pd = pi[k], pj[k], pd[k]
        if scan is not None and not scan.static:
            e = _EMPTY
            return Neighbourhood(pi, pj, pd, _NONE, _NONE, e, _NONE, _NONE, e, e, e, _NONE, _NONE)
        ins_r, ins_p = g.inside_pairs(x, y) if len(g.pkind) else (_NONE, _NONE)
        xc, yc = x[:, None], y[:, None]
        big = self._big
        cr_ = ck_ = _NONE
        cd = np.zeros(0)
        if len(g.cr):
            dist = np.hypot(xc - g.cx, yc - g.cy)
            cr_, ck_ = np.nonzero(dist - g.cr < big)
            cd = dist[cr_, ck_]
        er = ee = _NONE
        if len(g.epoly):
            x0, y0, x1, y1 = self._ebox
            er, ee = np.nonzero(
                (xc > x0 - big) & (xc < x1 + big) & (yc > y0 - big) & (yc < y1 + big)
            )
            if len(ins_r) and len(er):
                inside = np.zeros((len(x), len(g.pkind)), dtype=bool)
                inside[ins_r, ins_p] = True
                keep = ~inside[er, g.epoly[ee]]
                er, ee = er[keep], ee[keep]
        ed, eqx, eqy = point_segment(x[er], y[er], g.ex0[ee], g.ey0[ee], g.ex1[ee], g.ey1[ee])
        k = np.flatnonzero(ed - self.req[er] < self.reach[er])
        return Neighbourhood(
            pi, pj, pd, cr_, ck_, cd, er[k], ee[k], ed[k], eqx[k], eqy[k], ins_r, ins_p
        )

    def constraints(self, p: np.ndarray, near: Neighbourhood) -> tuple[np.ndarray, ...]:
        """Barrier half-spaces ``a . v_i >= b = -gamma h`` of the robots (clearances h in metres).

        Args:
            p: (N, 2) robot centres, metres; ``near``: ``self.neighbourhood(p)``.

        Returns:
            (robot row, a_x, a_y, b in m/s, kind, other id or -1), each (C,).

        Example:
            ci, ax, ay, b, kind, other = barrier.constraints(positions, near)
        """
        return self.half_spaces(p, near, walls=True)

    def half_spaces(
        self, p: np.ndarray, near: Neighbourhood, *, walls: bool
    ) -> tuple[np.ndarray, ...]:
        """:meth:`constraints`; ``walls=False`` (no wall within reach: ``Scan.walls`` False)
        skips the wall tests.

        Args:
            p: (N, 2) robot centres, metres; ``near``: ``self.neighbourhood(p)``; ``walls``:
                whether any robot may be within reach of a wall.

        Returns:
            (robot row, a_x, a_y, b in m/s, kind, other id or -1), each (C,).

        Example:
            ci, ax, ay, b, kind, other = barrier.half_spaces(positions, near, walls=scan.walls)
        """
        g = self.geo
        x, y = p[:, 0], p[:, 1]
        req = self.req
        parts = []
        if walls:
            hw = np.concatenate(
                (x - self.lo[:, 0], self.hi[:, 0] - x, y - self.lo[:, 1], self.hi[:, 1] - y)
            )
            w = np.flatnonzero(hw < self._reach4)
            wk, wr = np.divmod(w, len(x))
            parts.append((wr, _WALL_NORMALS[wk, 0], _WALL_NORMALS[wk, 1], hw[w],
                          wk * 0 + KIND_ARENA, wk * 0 - 1))  # fmt: skip
        if len(near.circ_r):
            r, k = near.circ_r, near.circ_k
            d = np.maximum(near.circ_d, _TINY)
            nx, ny = (x[r] - g.cx[k]) / d, (y[r] - g.cy[k]) / d
            parts.append((r, nx, ny, d - g.cr[k] - req[r], g.ckind[k], g.cid[k]))
        if len(near.edge_r):
            r, pk = near.edge_r, g.epoly[near.edge_e]
            d = np.maximum(near.edge_d, _TINY)
            nx, ny = (x[r] - near.edge_qx) / d, (y[r] - near.edge_qy) / d
            parts.append((r, nx, ny, d - req[r], g.pkind[pk], g.pid[pk]))
        if len(near.in_r):  # centre inside a polygon: head for its nearest boundary point
            r, pk = near.in_r, near.in_p
            sd, qx, qy = g.polygon_signed_distance(x[r], y[r], pk)
            d = np.maximum(-sd, _TINY)
            parts.append((r, (qx - x[r]) / d, (qy - y[r]) / d, sd - req[r], g.pkind[pk], g.pid[pk]))
        if len(near.pair_i):
            i, j, d = near.pair_i, near.pair_j, near.pair_d
            zero = d <= 0.0
            nx = (x[i] - x[j] + zero) / (d + zero)  # coincident robots: split along x
            ny = (y[i] - y[j]) / (d + zero)
            h = 0.5 * (d - self.ds[i, j])
            ij = np.concatenate((i, j))
            parts.append((ij, np.concatenate((nx, -nx)), np.concatenate((ny, -ny)),
                          np.concatenate((h, h)), ij * 0 + KIND_SEPARATION, self.ids[np.concatenate((j, i))]))  # fmt: skip
        if not parts:
            return _NONE, _EMPTY, _EMPTY, _EMPTY, _NONE, _NONE
        ci, ax, ay, h, kind, other = (np.concatenate(c) for c in zip(*parts, strict=True))
        return ci, ax, ay, -self.gamma * h, kind, other


def solve_qp(
    u: np.ndarray, ci: np.ndarray, ax: np.ndarray, ay: np.ndarray, b: np.ndarray,
    vmax: np.ndarray, kmax: int = 8,
) -> np.ndarray:  # fmt: skip
    """Per robot, the closest velocity to ``u_i`` with ``a_k . x >= b_k`` and ``|x| <= vmax_i``.

    Exact 2-D active-set enumeration, vectorised over the robots whose ``u_i`` violates one of its
    constraints: the optimum is ``u_i``, its projection onto the speed disc, onto one constraint
    line, a line-circle intersection or the intersection of two lines, so the feasible candidate
    nearest ``u_i`` is it. A robot whose set is empty gets the candidate of least violation; a
    robot with more than ``kmax`` constraints keeps its ``kmax`` most violated ones.

    Args:
        u: (N, 2) nominal velocities, m/s (within the speed limits); ``ci``: (C,) robot row of each
            constraint; ``ax, ay``: (C,) unit normals; ``b``: (C,) offsets, m/s; ``vmax``: (N,)
            speed limits, m/s.

    Returns:
        (N, 2) velocities, m/s; rows of robots satisfying all their constraints are ``u`` itself.

    Example:
        v = solve_qp(u, ci, ax, ay, b, vmax)
    """
    viol = b - (ax * u[ci, 0] + ay * u[ci, 1])
    hit = np.zeros(len(u), dtype=bool)
    hit[ci[viol > 0.0]] = True
    keep = hit[ci]
    if not keep.any():
        return u.copy()
    ci, ax, ay, b, viol = ci[keep], ax[keep], ay[keep], b[keep], viol[keep]
    order = np.lexsort((-viol, ci))
    ci, ax, ay, b = ci[order], ax[order], ay[order], b[order]
    starts = np.flatnonzero(np.concatenate(([True], ci[1:] != ci[:-1])))
    counts = np.concatenate((starts[1:], [len(ci)])) - starts
    slot = np.arange(len(ci)) - np.repeat(starts, counts)
    rows = ci[starts]
    m, k = len(rows), min(int(counts.max()), kmax)
    use = np.flatnonzero(slot < k)
    flat = np.repeat(np.arange(m) * k, counts)[use] + slot[use]
    Ax = np.zeros(m * k)
    Ay = np.zeros(m * k)
    B = np.full(m * k, -1.0)  # padding: 0 . x >= -1, always true
    Ax[flat], Ay[flat], B[flat] = ax[use], ay[use], b[use]
    Ax, Ay, B = Ax.reshape(m, k), Ay.reshape(m, k), B.reshape(m, k)
    ux, uy = u[rows, 0][:, None], u[rows, 1][:, None]
    r = vmax[rows][:, None]
    shrink = np.minimum(1.0, r / np.maximum(np.sqrt(ux * ux + uy * uy), _TINY))
    lam = B - (Ax * ux + Ay * uy)
    half = np.sqrt(np.maximum(r * r - B * B, 0.0))
    ka, kb = _LINE_PAIRS[k]
    a1x, a1y, a2x, a2y, b1, b2 = Ax[:, ka], Ay[:, ka], Ax[:, kb], Ay[:, kb], B[:, ka], B[:, kb]
    det = a1x * a2y - a1y * a2x
    flat_det = np.abs(det) <= 1e-12
    det[flat_det] = 1.0
    vx = (b1 * a2y - b2 * a1y) / det
    vy = (a1x * b2 - a2x * b1) / det
    vx[flat_det] = 1e6  # parallel lines: a far, infeasible point
    # Candidates: u, u on the speed disc, u on each line, both line-circle points, line pairs.
    cx = np.concatenate(
        (ux, ux * shrink, ux + Ax * lam, B * Ax - half * Ay, B * Ax + half * Ay, vx), 1
    )
    cy = np.concatenate(
        (uy, uy * shrink, uy + Ay * lam, B * Ay + half * Ax, B * Ay - half * Ax, vy), 1
    )
    worst = (B[:, None, :] - cx[:, :, None] * Ax[:, None, :] - cy[:, :, None] * Ay[:, None, :]).max(
        2
    )
    worst = np.maximum(worst, np.sqrt(cx * cx + cy * cy) - r)
    feasible = worst <= 1e-9
    dist = (cx - ux) ** 2 + (cy - uy) ** 2
    dist[~feasible] = np.inf
    best = np.argmin(dist, axis=1)
    none = ~feasible.any(axis=1)
    best[none] = np.argmin(worst[none], axis=1)
    out = u.copy()
    idx = np.arange(m)
    out[rows, 0] = cx[idx, best]
    out[rows, 1] = cy[idx, best]
    return out
