"""Target objects that move on their own: along a path or with a constant, bouncing velocity.

Path targets advance ``motion.speed * dt`` metres of arc length per tick along ``motion.path``;
with ``loop`` the path is closed (last point back to the first), otherwise the target ping-pongs
between the two ends (``at_end: reverse``) or halts for good at the last point (``at_end: stop``).
A target starts at the point of its path nearest to its world ``position``.
Velocity targets move with ``motion.velocity`` and reflect the velocity component normal to an
arena wall or obstacle they hit (:meth:`Targets.bounce`).
Reactive targets (``flee``, ``capture_radius`` or ``goal_region``) also see the robots: they flee,
get caught or head for a region as :mod:`.reactive` describes. Targets without these options
ignore robots and move exactly as above.

All targets are updated together with vectorised numpy: the arc-length parameters of every path
live in one global axis, so locating the current segment is a single ``searchsorted``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..world.model import Arena, Region, WorldObject
from .reactive import FLEE, GO_ON, Reactive


def _segments(points: np.ndarray, loop: bool) -> tuple[np.ndarray, np.ndarray]:
    """Start points (S, 2) and vectors (S, 2) of the non-degenerate segments of a path."""
    pts = np.vstack([points, points[:1]]) if loop else points
    a, e = pts[:-1], np.diff(pts, axis=0)
    keep = np.hypot(e[:, 0], e[:, 1]) > 1e-12
    return a[keep], e[keep]


def _nearest_arc(a: np.ndarray, e: np.ndarray, point: np.ndarray) -> float:
    """Arc length (metres) along segments (a, e) of the path point nearest to ``point``."""
    lengths = np.hypot(e[:, 0], e[:, 1])
    t = np.clip(np.einsum("ij,ij->i", point - a, e) / lengths**2, 0.0, 1.0)
    d = np.hypot(*(a + t[:, None] * e - point).T)
    k = int(np.argmin(d))
    return float(lengths[:k].sum() + t[k] * lengths[k])


class Targets:
    """Motion of all ``target`` objects of a world.

    Args:
        objects: The target objects (each with ``motion``), in the order of their rows.
        arena: The arena whose walls velocity targets bounce off (and fleeing targets stay in).
        regions: The world's regions, where goal-region targets find their goal.

    Raises:
        ValueError: A target's ``goal_region`` is not among ``regions``.

    Example:
        targets = Targets([o for o in world.objects if o.kind == "target"], world.arena)
    """

    def __init__(
        self, objects: Sequence[WorldObject], arena: Arena, regions: Sequence[Region] = ()
    ) -> None:
        self.count = len(objects)
        radii = np.array([o.radius for o in objects], dtype=np.float64).reshape(-1, 1)
        self._lo = np.array([arena.xmin, arena.ymin]) + radii
        self._hi = np.array([arena.xmax, arena.ymax]) - radii
        motions = [o.motion for o in objects]
        self.path_rows = np.array(
            [i for i, m in enumerate(motions) if m is not None and m.path is not None], dtype=int
        )
        """Rows (into ``objects``) of the path-following targets."""
        self.velocity_rows = np.array(
            [i for i, m in enumerate(motions) if m is not None and m.velocity is not None],
            dtype=int,
        )
        """Rows (into ``objects``) of the constant-velocity targets."""
        self.velocities = np.array(
            [motions[i].velocity for i in self.velocity_rows],
            dtype=np.float64,  # type: ignore[union-attr]
        ).reshape(-1, 2)
        """(V, 2) current velocities (m/s) of the velocity targets, updated by bounces."""
        self._init_paths([objects[i] for i in self.path_rows])
        reactive = Reactive(objects, regions)
        self.reactive: Reactive | None = reactive if len(reactive.rows) else None
        """The robot-aware part of the motion (None when no target reacts to robots)."""
        if self.reactive is not None:
            where = {int(row): k for k, row in enumerate(self.reactive.rows)}
            self._path_react = np.array([where.get(int(i), -1) for i in self.path_rows], dtype=int)

    def _init_paths(self, objects: Sequence[WorldObject]) -> None:
        starts, vecs, seg_start, base, lengths, speeds, loops, arc0 = [], [], [], [], [], [], [], []
        stops: list[bool] = []
        offset = 0.0
        self._first_seg = np.zeros(len(objects), dtype=int)
        self._last_seg = np.zeros(len(objects), dtype=int)
        self._fixed = np.zeros((len(objects), 2))
        n_seg = 0
        for k, o in enumerate(objects):
            m = o.motion
            assert m is not None and m.path is not None
            pts = np.asarray(m.path, dtype=np.float64)
            a, e = _segments(pts, m.loop)
            seg_len = np.hypot(e[:, 0], e[:, 1])
            total = float(seg_len.sum())
            self._fixed[k] = pts[0]
            if total <= 0.0:  # every point identical: the target stays there
                a, e, seg_len = pts[:1], np.zeros((1, 2)), np.array([0.0])
            starts.append(a)
            vecs.append(e)
            seg_start.append(offset + np.concatenate([[0.0], np.cumsum(seg_len)[:-1]]))
            self._first_seg[k] = n_seg
            n_seg += len(a)
            self._last_seg[k] = n_seg - 1
            base.append(offset)
            lengths.append(total)
            speeds.append(m.speed)
            loops.append(m.loop)
            stops.append(not m.loop and m.at_end == "stop")
            arc0.append(_nearest_arc(a, e, np.asarray(o.position)) if total > 0 else 0.0)
            offset += total + 1.0
        self._a = np.concatenate(starts) if starts else np.zeros((0, 2))
        self._e = np.concatenate(vecs) if vecs else np.zeros((0, 2))
        self._seg_start = np.concatenate(seg_start) if seg_start else np.zeros(0)
        seg_len = np.hypot(self._e[:, 0], self._e[:, 1])
        self._inv_seg_len = np.where(seg_len > 0, 1.0 / np.where(seg_len > 0, seg_len, 1.0), 0.0)
        self._base = np.array(base)
        self._length = np.array(lengths)
        self._speed = np.array(speeds)
        self._loop = np.array(loops, dtype=bool)
        self._stop = np.array(stops, dtype=bool)
        self._period = np.where(self._loop, self._length, 2.0 * self._length)
        self.arc = np.array(arc0)
        """(P,) arc parameter of each path target in metres (0..L, or 0..2L when ping-ponging;
        a stopping target stays at L once it gets there)."""

    def path_positions(self) -> np.ndarray:
        """Current positions of the path targets.

        Returns:
            (P, 2) positions in metres, in the order of ``path_rows``.

        Example:
            start = targets.path_positions()
        """
        s = np.where(
            self._loop | (self.arc <= self._length), self.arc, 2.0 * self._length - self.arc
        )
        g = np.searchsorted(self._seg_start, self._base + s, side="right") - 1
        g = np.clip(g, self._first_seg, self._last_seg)
        frac = np.clip((self._base + s - self._seg_start[g]) * self._inv_seg_len[g], 0.0, 1.0)
        return self._a[g] + frac[:, None] * self._e[g]

    def initial_positions(self, positions: np.ndarray) -> np.ndarray:
        """Start positions: path targets snapped onto their path, velocity targets unchanged.

        Args:
            positions: (T, 2) world positions of the targets in metres.

        Returns:
            (T, 2) start positions in metres (a new array).

        Example:
            start = targets.initial_positions(np.array([o.position for o in target_objects]))
        """
        out = np.array(positions, dtype=np.float64).reshape(-1, 2)
        if len(self.path_rows):
            out[self.path_rows] = self.path_positions()
        return out

    def step(
        self, positions: np.ndarray, dt: float, robots: np.ndarray | None = None
    ) -> np.ndarray:
        """Positions after one tick (before obstacle collisions).

        Args:
            positions: (T, 2) current target positions in metres.
            dt: Time step in seconds.
            robots: (N, 2) robot positions at the start of the tick, which reactive targets
                react to (None: no robots).

        Returns:
            (T, 2) new positions in metres (a new array); velocity targets already bounced off
            the arena walls.

        Example:
            new_positions = targets.step(target_positions, world.dt)
        """
        out = np.array(positions, dtype=np.float64)
        if self.reactive is not None:
            return self._step_reactive(self.reactive, out, dt, robots)
        if len(self.path_rows):
            arc = self.arc + self._speed * dt
            self.arc = np.where(
                self._stop,
                np.minimum(arc, self._length),
                np.mod(arc, np.where(self._period > 0, self._period, 1.0)),
            )
            out[self.path_rows] = self.path_positions()
        self._step_velocities(out, dt)
        return out

    def _advance_arc(self, ds: np.ndarray) -> None:
        arc = self.arc + ds
        self.arc = np.where(
            self._stop,
            np.minimum(arc, self._length),
            np.mod(arc, np.where(self._period > 0, self._period, 1.0)),
        )

    def _step_reactive(
        self, react: Reactive, out: np.ndarray, dt: float, robots: np.ndarray | None
    ) -> np.ndarray:
        """:meth:`step` when some targets react to robots (``out``: positions, updated)."""
        rows = react.rows
        action, away = react.decide(out[rows], robots)
        if len(self.path_rows):
            before = self.path_positions()
            k = self._path_react
            mine = k >= 0
            act = np.where(mine, action[np.maximum(k, 0)], GO_ON)
            gap = out[self.path_rows] - before
            on = np.hypot(gap[:, 0], gap[:, 1]) <= 1e-6
            advance = ~mine | ((act == GO_ON) & on)
            self._advance_arc(np.where(advance, self._speed * dt, 0.0))
            now = self.path_positions()
            out[self.path_rows[advance]] = now[advance]
            back = mine & (act == GO_ON) & ~on  # walking back to where it broke off
            if back.any():
                goals = out[rows].copy()
                goals[k[back]] = before[back]
                out[self.path_rows[back]] = react.towards(out[rows], goals, dt)[k[back]]
        self._step_velocities(out, dt)
        go = (action == GO_ON) & react.is_goal
        if go.any():
            out[rows[go]] = react.towards(out[rows], react.goals, dt)[go]
        flee = action == FLEE
        if flee.any():
            r = rows[flee]
            p = out[r] + away[flee] * (react.flee_speed()[flee] * dt)[:, None]
            out[r] = np.minimum(np.maximum(p, self._lo[r]), self._hi[r])
        return out  # caught targets (CAUGHT) keep their position

    def _step_velocities(self, out: np.ndarray, dt: float) -> None:
        if len(self.velocity_rows):
            rows = self.velocity_rows
            p = out[rows] + self.velocities * dt
            lo, hi = self._lo[rows], self._hi[rows]
            below, above = p < lo, p > hi
            p = np.where(below, 2.0 * lo - p, p)
            p = np.where(above, 2.0 * hi - p, p)
            v = self.velocities
            self.velocities = np.where(below, np.abs(v), np.where(above, -np.abs(v), v))
            out[rows] = np.minimum(np.maximum(p, lo), hi)

    def bounce(self, pushed: np.ndarray) -> None:
        """Reflects velocity targets that an obstacle pushed back.

        Args:
            pushed: (V, 2) displacement in metres that collision resolution applied to each
                velocity target this tick (zero rows when it hit nothing).

        Example:
            targets.bounce(after[velocity_rows] - before[velocity_rows])
        """
        n = np.hypot(pushed[:, 0], pushed[:, 1])
        hit = n > 1e-12
        if not hit.any():
            return
        normal = pushed[hit] / n[hit, None]
        v = self.velocities[hit]
        vn = np.einsum("ij,ij->i", v, normal)
        v -= np.minimum(vn, 0.0)[:, None] * 2.0 * normal
        self.velocities[hit] = v
