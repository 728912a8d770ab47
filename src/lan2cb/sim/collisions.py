"""Keeping discs out of obstacles and inside the arena, vectorised over all discs.

Every obstacle becomes segments at construction: a polygon its edges (thickness 0), a circle one
zero-length segment at its centre with thickness = its radius. The signed distance of a disc
centre to an obstacle is then the distance to its nearest segment minus the thickness, negated
inside a polygon (crossing-number test). A disc that overlaps an obstacle is pushed to the nearest
boundary point of that obstacle plus its radius; the arena clamp keeps every disc ``radius``
metres from every wall. A static grid over the arena tells which discs are near any obstacle at
all, so a tick costs a few numpy operations and no shapely call. 2D points are handled as complex
numbers x + iy.

Discs are assumed to move less than their radius per tick (true for the default speeds and time
step): a faster disc could cross a thin obstacle within one tick and be pushed out on the far side.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from ..world.model import Arena, Obstacle

MAX_PASSES = 4
"""Push-out passes per tick before a disc still overlapping is put back where it was."""

_MARGIN = 1e-9
"""Extra clearance (metres) added when pushing a disc out, against round-off."""

_SAFE, _UNSAFE = 1, 2
"""Push results: 0 nothing pushed; _SAFE only pushes that cannot create a new overlap."""

_GRID_CELLS = 250_000
"""Upper bound on the number of cells of the broad-phase grid."""

_FEW_TESTS = 64
"""Up to this many (disc, obstacle) pairs the broad phase tests bounding boxes in plain Python."""

_NO_ROWS = np.zeros(0, dtype=np.intp)
_NO_ROWS.flags.writeable = False


def _complex(points: np.ndarray) -> np.ndarray:
    """(K, 2) float points as (K,) complex x + iy (a copy)."""
    return points[:, 0] + 1j * points[:, 1]


def _isolated_convex(obstacles: Sequence[Obstacle], clearance: float) -> list[bool]:
    """Per obstacle: convex and more than ``clearance`` metres from every other obstacle.

    A disc pushed out of such an obstacle is clear of it and cannot touch any other one.
    """
    # Circles are 64-gons inscribed in the true circle: allow for the sagitta r (1 - cos(pi/64)).
    slack = [o.circle.radius * 0.0013 if o.circle is not None else 0.0 for o in obstacles]
    flags = []
    for i, o in enumerate(obstacles):
        g = o.geometry
        convex = o.circle is not None or g.convex_hull.area <= g.area * (1 + 1e-9)
        far = all(
            g.distance(q.geometry) - slack[i] - slack[j] > clearance
            for j, q in enumerate(obstacles)
            if j != i
        )
        flags.append(bool(convex and far))
    return flags


class Collider:
    """Pushes a fixed set of discs out of obstacles and keeps them inside the arena.

    Args:
        arena: The arena; discs stay ``radius`` metres inside its walls.
        obstacles: Solid obstacles (circles and simple polygons).
        radii: (P,) disc radii in metres, one per row of the position arrays passed later.

    Example:
        collider = Collider(world.arena, world.obstacles, np.full(len(world.robots), 0.15))
    """

    def __init__(self, arena: Arena, obstacles: Sequence[Obstacle], radii: np.ndarray) -> None:
        self.radii = np.asarray(radii, dtype=np.float64).reshape(-1)
        r = self.radii[:, None]
        self._lo = np.array([arena.xmin, arena.ymin]) + r
        self._hi = np.array([arena.xmax, arena.ymax]) - r
        self._bounds = (self._lo.tolist(), self._hi.tolist())
        self._n_obs = len(obstacles)
        self._boxes: list[tuple[float, float, float, float]] = []
        self._few = True
        if not obstacles:
            return
        rmax = float(self.radii.max(initial=0.0))
        self._safe = np.array(_isolated_convex(obstacles, 2.0 * rmax + 0.01))
        starts, vecs, thick, normals, offsets = [], [], [], [], []
        for o in obstacles:
            offsets.append(sum(len(a) for a in starts))
            if o.circle is not None:
                starts.append(np.array([complex(*o.circle.center)]))
                vecs.append(np.zeros(1, dtype=complex))
                thick.append([o.circle.radius])
                normals.append(np.ones(1, dtype=complex))
            else:
                ring = _complex(np.asarray(o.geometry.exterior.coords)[:-1])  # counter-clockwise
                e = np.roll(ring, -1) - ring
                starts.append(ring)
                vecs.append(e)
                thick.append([0.0] * len(ring))
                normals.append(-1j * e / np.abs(e))  # outward normal of a CCW edge
        self._a = np.concatenate(starts)
        self._e = np.concatenate(vecs)
        self._e_conj = np.conj(self._e)
        len2 = np.abs(self._e) ** 2
        self._inv_len2 = np.where(len2 > 0, 1.0 / np.where(len2 > 0, len2, 1.0), 0.0)
        self._thick = np.concatenate(thick)
        self._normal = np.concatenate(normals)
        self._offsets = np.array(offsets)
        self._owner = np.repeat(np.arange(len(obstacles)), np.diff([*offsets, len(self._a)]))
        self._obs_thick = self._thick[self._offsets]
        self._ax, self._ay = self._a.real.copy(), self._a.imag.copy()
        self._by = self._ay + self._e.imag
        with np.errstate(divide="ignore", invalid="ignore"):
            self._slope = np.where(self._e.imag != 0, self._e.real / self._e.imag, 0.0)
        self._init_grid(arena, obstacles, rmax)
        # The same reach as the grid, as boxes: a disc overlapping an obstacle is in its box.
        reach = rmax + 1e-6
        for x0, y0, x1, y1 in (o.bounds for o in obstacles):
            self._boxes.append((x0 - reach, y0 - reach, x1 + reach, y1 + reach))
        self._few = len(self.radii) * len(obstacles) <= _FEW_TESTS

    def _init_grid(self, arena: Arena, obstacles: Sequence[Obstacle], rmax: float) -> None:
        """Flags of the grid cells within reach (rmax) of some obstacle's bounding box."""
        g = max(2.0 * rmax, 0.25, math.sqrt(arena.width * arena.height / _GRID_CELLS))
        nx, ny = math.ceil(arena.width / g) + 1, math.ceil(arena.height / g) + 1
        danger = np.zeros((nx, ny), dtype=bool)
        reach = rmax + 1e-6
        for o in obstacles:
            x0, y0, x1, y1 = o.bounds
            i0 = max(0, math.floor((x0 - reach - arena.xmin) / g))
            j0 = max(0, math.floor((y0 - reach - arena.ymin) / g))
            i1 = min(nx - 1, math.floor((x1 + reach - arena.xmin) / g))
            j1 = min(ny - 1, math.floor((y1 + reach - arena.ymin) / g))
            danger[i0 : i1 + 1, j0 : j1 + 1] = True
        self._grid = danger.ravel()
        self._grid_origin = np.array([arena.xmin, arena.ymin])
        self._grid_inv = 1.0 / g
        self._grid_ny = ny
        self._grid_max = np.array([nx - 1, ny - 1])

    def _near(self, p: np.ndarray) -> np.ndarray:
        """Rows of ``p`` (P, 2) whose grid cell (or, few discs, box) is within reach of an
        obstacle: every disc that may overlap one."""
        if self._few:
            rows = self._near_rows(p.tolist())
            return np.array(rows, dtype=np.intp) if rows else _NO_ROWS
        cell = ((p - self._grid_origin) * self._grid_inv).astype(np.intp)
        np.clip(cell, 0, self._grid_max, out=cell)
        return np.flatnonzero(self._grid[cell[:, 0] * self._grid_ny + cell[:, 1]])

    def _near_rows(self, pts: Iterable[Sequence[float]]) -> list[int]:
        """Rows of the [x, y] points inside some obstacle's box grown by the largest radius."""
        rows = []
        for r, (x, y) in enumerate(pts):
            for x0, y0, x1, y1 in self._boxes:
                if x0 < x < x1 and y0 < y < y1:
                    rows.append(r)
                    break
        return rows

    def obstacle_box(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) in metres of all obstacles, grown by the largest radius.

        Returns:
            A box that holds every disc centre that may overlap an obstacle (an empty box, min
            above max, when there is no obstacle).

        Example:
            x0, y0, x1, y1 = collider.obstacle_box()
        """
        if not self._boxes:
            return (math.inf, math.inf, -math.inf, -math.inf)
        x0, y0, x1, y1 = zip(*self._boxes, strict=True)
        return (min(x0), min(y0), max(x1), max(y1))

    def arena_bounds(self) -> tuple[list[list[float]], list[list[float]]]:
        """Per disc, the lowest and highest allowed centre [x, y] in metres (plain lists).

        Returns:
            (lo, hi), each P lists [x, y]: the arena shrunk by each disc's radius.

        Example:
            lo, hi = collider.arena_bounds()
        """
        return self._bounds

    def maybe_touching(self, pts: Iterable[Sequence[float]]) -> bool:
        """Whether some disc may overlap an obstacle (a cheap, conservative box test).

        Args:
            pts: P disc centres (x, y) in metres, in row order.

        Returns:
            False when :meth:`resolve` would only clamp the discs into the arena.

        Example:
            if collider.maybe_touching(points): collider.resolve(positions)
        """
        if not self._n_obs:
            return False
        if self._few:
            return bool(self._near_rows(pts))
        return bool(len(self._near(np.array(list(pts), dtype=np.float64).reshape(-1, 2))))

    def _signed(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """For points z (Q,): nearest points (Q, S), distances (Q, S), inside (Q, O), sd (Q, O).

        ``sd`` is the signed distance to each obstacle (negative inside), in metres.
        """
        zc = z[:, None]
        t = ((zc - self._a) * self._e_conj).real
        t *= self._inv_len2
        np.clip(t, 0.0, 1.0, out=t)
        q = self._a + t * self._e
        d = np.abs(zc - q)
        y = z.imag[:, None]
        cross = (self._ay > y) != (self._by > y)
        cross &= z.real[:, None] < self._ax + (y - self._ay) * self._slope
        inside = np.logical_xor.reduceat(cross, self._offsets, axis=1)
        sd = np.minimum.reduceat(d, self._offsets, axis=1)
        sd -= self._obs_thick
        np.negative(sd, out=sd, where=inside)
        return q, d, inside, sd

    def resolve(self, positions: np.ndarray, previous: np.ndarray | None = None) -> np.ndarray:
        """Moves every disc out of the obstacles and into the arena, in place.

        Up to :data:`MAX_PASSES` passes of arena clamp then obstacle push-out run until no disc
        overlaps anything (one pass suffices when every push came from a convex obstacle far
        from all others and the pushed discs stayed inside the arena). A disc still overlapping
        after the last pass (wedged in a gap narrower than its diameter) is put back at its
        ``previous`` position.

        Args:
            positions: (P, 2) disc centres in metres; modified in place.
            previous: (P, 2) valid centres of the previous tick (metres), used as the fallback.

        Returns:
            The same ``positions`` array, (P, 2) metres.

        Example:
            collider.resolve(new_positions, previous=old_positions)
        """
        for _ in range(MAX_PASSES):
            np.maximum(positions, self._lo, out=positions)
            np.minimum(positions, self._hi, out=positions)
            hit = self._push(positions)
            if not hit:
                return positions
            if (
                hit == _SAFE
                and not (positions < self._lo).any()
                and not (positions > self._hi).any()
            ):
                return positions
        np.maximum(positions, self._lo, out=positions)
        np.minimum(positions, self._hi, out=positions)
        if previous is not None:
            bad = self.penetration(positions) > 1e-7
            if bad.any():
                positions[bad] = previous[bad]
        return positions

    def _push(self, p: np.ndarray) -> int:
        """Pushes each overlapping disc out of its deepest obstacle; 0, _SAFE or _UNSAFE."""
        if not self._n_obs:
            return 0
        rows = self._near(p)
        if not len(rows):
            return 0
        z = _complex(p[rows])
        r = self.radii[rows]
        q, d, inside, sd = self._signed(z)
        pen = r[:, None] - sd  # (Q, O) overlap depth per obstacle
        viol = pen > 0.0
        hit = np.flatnonzero(viol.any(axis=1))
        if not len(hit):
            return 0
        k = np.argmax(pen[hit], axis=1)  # deepest obstacle of each offending disc
        masked = np.where(self._owner == k[:, None], d[hit], np.inf)
        s = np.argmin(masked, axis=1)  # its nearest segment
        ar = np.arange(len(hit))
        qs, ds, zs = q[hit, s], masked[ar, s], z[hit]
        sign = np.where(inside[hit, k], -1.0, 1.0)
        ok = ds > 1e-12
        u = np.where(ok, sign * (zs - qs) / np.where(ok, ds, 1.0), self._normal[s])
        zn = qs + u * (self._thick[s] + r[hit] + _MARGIN)
        idx = rows[hit]
        p[idx, 0] = zn.real
        p[idx, 1] = zn.imag
        return _SAFE if self._safe[k].all() else _UNSAFE

    def penetration(self, positions: np.ndarray) -> np.ndarray:
        """How deep each disc overlaps an obstacle or a wall (0 when it is clear).

        Args:
            positions: (P, 2) disc centres in metres.

        Returns:
            (P,) largest overlap depth in metres (distance the disc would have to move).

        Example:
            assert (collider.penetration(sim.robot_positions) < 1e-6).all()
        """
        p = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
        depth = np.maximum(self._lo - p, p - self._hi).max(axis=1, initial=0.0)
        if self._n_obs and len(p):
            _, _, _, sd = self._signed(_complex(p))
            depth = np.maximum(depth, (self.radii[:, None] - sd).max(axis=1))
        return np.maximum(depth, 0.0)
