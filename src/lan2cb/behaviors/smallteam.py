"""Shortcuts of the safety shield (:mod:`.shield`) for small teams, in plain Python floats.

For a handful of robots numpy's per-call overhead dominates a shield tick, so :class:`SmallTeam`
finds what is near, builds the wall and pair constraints and checks the straight steps row by
row, with the same IEEE operations in the same order as the vectorised code of :mod:`.barrier`
and :mod:`.shield` (the results are bit-identical); the shield then calls numpy only where a
velocity must change. Teams of more than :data:`MAX_ROBOTS` always take the vectorised path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .barrier import KIND_ARENA, KIND_SEPARATION, Barrier, Neighbourhood

MAX_ROBOTS = 16
"""Largest team the shortcuts handle (its nearby pairs come out in the k-d tree's order)."""

_SLACK = 1e-9
"""Metres added to every bound of :meth:`SmallTeam.scan`, so round-off keeps it conservative."""

_TINY = 1e-300  # as in .barrier
_WALLS = ((1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0))


@dataclass(frozen=True, slots=True)
class Scan:
    """What :meth:`SmallTeam.scan` found: which kinds of constraint can bind this tick.

    Attributes:
        walls: some robot is within reach of a wall (or its position is not finite).
        static: some robot is inside the bounding box, grown by the largest reach, of an
            obstacle or forbidden region.
        pi: first robot row of each pair closer than ``Barrier.pair_max`` (row order, pi < pj).
        pj: second robot row of each such pair.

    Example:
        if small.scan(positions).quiet: velocities = desired
    """

    walls: bool
    static: bool
    pi: list[int]
    pj: list[int]

    @property
    def quiet(self) -> bool:
        """True when nothing is within reach: no barrier or step constraint can bind."""
        return not (self.walls or self.static or self.pi)


class SmallTeam:
    """The barrier data of a team of at most :data:`MAX_ROBOTS` robots as Python floats.

    Args:
        barrier: the shield's barrier of the world.

    Example:
        small = SmallTeam(barrier)
    """

    def __init__(self, barrier: Barrier) -> None:
        b, g = barrier, barrier.geo
        self._gamma = b.gamma
        self._lo, self._hi = b.lo.tolist(), b.hi.tolist()
        self._reach, self._ds, self._ids = b.reach.tolist(), b.ds.tolist(), b.ids.tolist()
        self._far2 = b.pair_max * b.pair_max  # as the pair search of Barrier.near
        slack = np.array([_SLACK, _SLACK, -_SLACK, -_SLACK])
        walls = np.column_stack((b.lo + b.reach[:, None], b.hi - b.reach[:, None])) + slack
        self._walls = [tuple(w) for w in walls.tolist()]
        grow = float((b.req + b.reach).max(initial=0.0)) + _SLACK
        circles = np.column_stack((g.cx - g.cr, g.cy - g.cr, g.cx + g.cr, g.cy + g.cr))
        boxes = np.concatenate((circles, g.pbox)) + np.array([-grow, -grow, grow, grow])
        self._boxes = [tuple(box) for box in boxes.tolist()]
        self._last: tuple[list[list[float]] | None, Scan] = (None, Scan(True, True, [], []))

    def scan(self, p: np.ndarray) -> Scan:
        """Which kinds of constraint can bind this tick (cached while the robots stand still).

        ``static`` False guarantees that ``Barrier.near`` finds no circle, edge or inside-polygon
        robot, ``walls`` False that no wall is within reach of any robot, and ``pi, pj`` are the
        pairs that the barrier's pair search finds.

        Args:
            p: (N, 2) robot centres, metres.

        Returns:
            The :class:`Scan`.

        Example:
            scan = small.scan(positions)
        """
        pts = p.tolist()
        if pts == self._last[0]:
            return self._last[1]
        walls = static = False
        for (x, y), (x0, y0, x1, y1) in zip(pts, self._walls, strict=True):
            if not (x0 < x < x1 and y0 < y < y1):  # also for NaN
                walls = True
                break
        for x0, y0, x1, y1 in self._boxes:
            for x, y in pts:
                if x0 < x < x1 and y0 < y < y1:
                    static = True
                    break
        pi: list[int] = []
        pj: list[int] = []
        far2 = self._far2
        for i, (x, y) in enumerate(pts):
            for j in range(i + 1, len(pts)):
                dx, dy = x - pts[j][0], y - pts[j][1]
                if dx * dx + dy * dy <= far2:
                    pi.append(i)
                    pj.append(j)
        scan = Scan(walls, static, pi, pj)
        self._last = (pts, scan)
        return scan

    def half_spaces(
        self, pts: list[list[float]], near: Neighbourhood, walls: bool
    ) -> list[tuple[int, float, float, float, int, int]]:
        """``Barrier.half_spaces`` of the walls and robot pairs, in the same order and with the
        same values (for a tick with no obstacle or forbidden region near: ``Scan.static`` False).

        Args:
            pts: (N, 2) robot centres as lists, metres.
            near: ``barrier.near(p, scan)``.
            walls: ``Scan.walls``: whether any robot may be within reach of a wall.

        Returns:
            One (robot row, a_x, a_y, b in m/s, kind, other id or -1) per constraint.

        Example:
            cons = small.half_spaces(positions.tolist(), near, scan.walls)
        """
        cons = []
        g = -self._gamma
        if walls:
            lo, hi, reach = self._lo, self._hi, self._reach
            for k, (nx, ny) in enumerate(_WALLS):
                for r, (x, y) in enumerate(pts):
                    h = (x - lo[r][0], hi[r][0] - x, y - lo[r][1], hi[r][1] - y)[k]
                    if h < reach[r]:
                        cons.append((r, nx, ny, g * h, KIND_ARENA, -1))
        ds, ids = self._ds, self._ids
        second = []
        for i, j, d in _pairs(near):
            z = 1.0 if d <= 0.0 else 0.0  # coincident robots: split along x
            nx, ny = (pts[i][0] - pts[j][0] + z) / (d + z), (pts[i][1] - pts[j][1]) / (d + z)
            h = g * (0.5 * (d - ds[i][j]))
            cons.append((i, nx, ny, h, KIND_SEPARATION, ids[j]))
            second.append((j, -nx, -ny, h, KIND_SEPARATION, ids[i]))
        return cons + second

    def steps_clear(
        self, pts: list[list[float]], vel: list[list[float]], near: Neighbourhood, walls: bool,
        dt: float,
    ) -> bool:  # fmt: skip
        """Whether the shield's step check leaves these velocities unchanged (computed as there,
        for a tick with no obstacle or forbidden region near).

        Args:
            pts: (N, 2) robot centres as lists, metres.
            vel: (N, 2) velocities as lists, m/s.
            near: ``barrier.near(p, scan)``.
            walls: ``Scan.walls``: whether any robot may be within reach of a wall.
            dt: control period, seconds.

        Returns:
            True when no step needs clipping at a wall or brings a pair too close.

        Example:
            clear = small.steps_clear(pts, v.tolist(), near, scan.walls, shield.dt)
        """
        if walls:  # unclipped: v == min(max(v, (min(p, lo) - p) / dt), (max(p, hi) - p) / dt)
            rows = zip(pts, vel, self._lo, self._hi, strict=True)
            for (x, y), (vx, vy), (lx, ly), (hx, hy) in rows:
                if not ((x if x <= lx else lx) - x) / dt <= vx <= ((x if x >= hx else hx) - x) / dt:
                    return False
                if not ((y if y <= ly else ly) - y) / dt <= vy <= ((y if y >= hy else hy) - y) / dt:
                    return False
        if not len(near.pair_i):
            return True
        move = [math.sqrt(vx * vx + vy * vy) * dt * (1.0 + 1e-9) + 1e-12 for vx, vy in vel]
        ds = self._ds
        for i, j, d in _pairs(near):
            dij = ds[i][j]
            if not d - move[i] - move[j] < dij:
                continue
            rx, ry = pts[i][0] - pts[j][0], pts[i][1] - pts[j][1]
            need = dij * dij
            if d < dij + 1e-9:  # as the shield's _need: standing still always passes
                c0 = _swept2(rx, ry, 0.0, 0.0)
                need = c0 if c0 <= need else need
            if _swept2(rx, ry, (vel[i][0] - vel[j][0]) * dt, (vel[i][1] - vel[j][1]) * dt) < need:
                return False
        return True


def limit_rows(
    u: np.ndarray, prev: np.ndarray, jump: np.ndarray, over: list[int], vmax: np.ndarray,
    dv: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """The shield's acceleration limit of the rows ``over``, in Python floats.

    Each such row becomes the closest velocity to it in {|v| <= vmax} ∩ {|v - prev| <= dv}.

    Args:
        u: (N, 2) velocities within the speed limits, m/s.
        prev: (N, 2) previous velocities, finite and within the speed limits, m/s.
        jump: (N,) ``np.hypot`` of ``u - prev``, m/s.
        over: the rows whose jump exceeds ``dv``.
        vmax: (N,) speed limits, m/s.
        dv: (N,) largest velocity changes ``max_accel * dt``, m/s.

    Returns:
        (N, 2) limited velocities, m/s (a new array).

    Example:
        u = limit_rows(u, prev, jump, [2, 5], barrier.vmax, shield_dv)
    """
    ul, pl, jl = u.tolist(), prev.tolist(), jump.tolist()
    dcl = np.hypot(prev[over, 0], prev[over, 1]).tolist()
    for r, dc in zip(over, dcl, strict=True):
        (cx, cy), (ux, uy), r1, r2 = pl[r], ul[r], float(vmax[r]), float(dv[r])
        f = r2 / jl[r]
        yx, yy = cx + (ux - cx) * f, cy + (uy - cy) * f
        if yx * yx + yy * yy <= r1 * r1:  # onto the accel disc, inside the speed disc
            ul[r] = [yx, yy]
            continue
        # Else both circles are active: their intersection point nearer to u.
        dc = dc if dc >= 1e-100 else 1e-100
        ex, ey = cx / dc, cy / dc
        a = (r1 * r1 - r2 * r2 + dc * dc) / (2.0 * dc)
        a = a if a <= r1 else r1
        h = r1 * r1 - a * a
        h = math.sqrt(h if h >= 0.0 else 0.0)
        if not (uy - a * ey) * ex - (ux - a * ex) * ey >= 0.0:
            h = -h
        ul[r] = [a * ex - h * ey, a * ey + h * ex]
    return np.array(ul)


def _pairs(near: Neighbourhood) -> zip[tuple[int, int, float]]:
    return zip(near.pair_i.tolist(), near.pair_j.tolist(), near.pair_d.tolist(), strict=True)


def _swept2(rx: float, ry: float, dx: float, dy: float) -> float:
    """``swept_pair_distance2`` of one pair (the same operations, in Python floats)."""
    den = dx * dx + dy * dy
    t = -(rx * dx + ry * dy) / (den if den >= _TINY else _TINY)
    t = t if t >= 0.0 else 0.0
    t = t if t <= 1.0 else 1.0
    cx, cy = rx + t * dx, ry + t * dy
    return cx * cx + cy * cy
