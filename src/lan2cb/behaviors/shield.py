"""Safety shield: every velocity command is filtered before it reaches a robot, and may change.

Speeds are clamped to ``max_speed`` and velocity changes to ``max_accel * dt``; a barrier
certificate slows or deflects robots near walls, obstacles, forbidden regions and each other, so
robots never collide, leave the arena or enter forbidden regions (centres stay
``world.min_separation`` apart, discs 0.02 m from walls and obstacles), but may move slower than
asked, slide along a boundary or stop (deadlock is possible: re-plan if a robot makes no progress).
Safety beats the acceleration limit; non-finite commands become 0.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from lan2cb.errors import Lan2cbError
from lan2cb.world.model import World

from .barrier import (
    Barrier,
    Neighbourhood,
    PairTable,
    point_segment,
    solve_qp,
    swept_edge_distance,
    swept_pair_distance2,
)
from .smallteam import MAX_ROBOTS, SmallTeam, limit_rows

REASONS = ("speed", "accel", "arena", "obstacle", "forbidden", "separation")
"""Intervention reasons (a barrier constraint kind ``k`` has reason ``REASONS[k + 2]``)."""

DETAILS = (
    "non-finite command replaced by 0",
    "command above max_speed scaled down",
    "velocity change limited to max_accel * dt",
    "max_accel exceeded to stay safe",
    "slowed or deflected by the barrier certificate",
    "step shortened so the straight move stays clear",
    "stopped: no safe fraction of the step",
)
"""Intervention details, indexed by the ``D_*`` codes."""

D_NONFINITE, D_SPEED, D_ACCEL, D_ACCEL_SAFETY, D_BARRIER, D_STEP, D_STOP = range(7)
_STEP_PASSES = 3
_FEW_ROWS = 8
"""Up to this many robots over the acceleration limit are limited in plain Python floats."""
_BISECTIONS = 10


@dataclass(slots=True)
class Intervention:
    """One change the shield made to one robot's command in one tick (JSON-able via ``as_dict``).

    Attributes:
        robot_id: id of the robot (``Robot.id``).
        reason: ``"speed"``, ``"accel"``, ``"arena"``, ``"obstacle"``, ``"forbidden"`` or
            ``"separation"``.
        other_id: id of the obstacle, forbidden region or other robot involved, else None.
        detail: what was done, one of ``DETAILS``.

    Example:
        records = [i.as_dict() for i in shield.filter(positions, desired).interventions]
    """

    robot_id: int
    reason: str
    other_id: int | None
    detail: str

    def as_dict(self) -> dict[str, int | str | None]:
        """The record as a dict with keys robot_id, reason, other_id, detail."""
        return asdict(self)


@dataclass(frozen=True)
class ShieldResult:
    """What :meth:`Shield.filter` returns.

    Attributes:
        velocities: (N, 2) safe velocities in m/s, rows in ``world.robots`` order.
        modified: (N,) bool, True where a command was changed by more than 1e-9 m/s or not finite.
        interventions: one :class:`Intervention` per (robot, reason, detail) this tick.

    Example:
        sim.step(shield.filter(positions, desired, previous).velocities)
    """

    velocities: np.ndarray
    modified: np.ndarray
    interventions: list[Intervention]


class _Records:
    """Intervention rows (robot rows, reason code(s), other id(s) or -1, detail code), as arrays."""

    def __init__(self) -> None:
        self.parts: list[tuple[np.ndarray, np.ndarray | int, np.ndarray | int, int]] = []

    def add(
        self, rows: np.ndarray, reason: np.ndarray | int, other: np.ndarray | int, detail: int
    ) -> None:
        if len(rows):
            self.parts.append((rows, reason, other, detail))

    def build(self, ids: list[int]) -> list[Intervention]:
        seen: dict[tuple[int, int, int], int] = {}
        for rows, reason, other, detail in self.parts:
            n = len(rows)
            re = [reason] * n if isinstance(reason, int) else reason.tolist()
            ot = [other] * n if isinstance(other, int) else other.tolist()
            for r, k, o in zip(rows.tolist(), re, ot, strict=True):
                seen.setdefault((r, k, detail), o)
        return [
            Intervention(ids[r], REASONS[k], None if o < 0 else o, DETAILS[d])
            for (r, k, d), o in sorted(seen.items())
        ]


def _circle_clearance(
    cx: np.ndarray, cy: np.ndarray, px: np.ndarray, py: np.ndarray, dx: np.ndarray, dy: np.ndarray
) -> np.ndarray:
    return point_segment(cx, cy, px, py, px + dx, py + dy)[0]


def _edge_clearance(*a: np.ndarray) -> np.ndarray:
    px, py, ax, ay, bx, by, dx, dy = a
    return swept_edge_distance(px, py, dx, dy, ax, ay, bx, by)


@dataclass(frozen=True)
class _StepTerm:
    """Step constraints of one kind: clear when ``clearance(*args, dx, dy) >= need`` (moves, m).

    ``need`` is ``min(clearance of a zero move, required)``, the zero move computed by the same
    function, so a robot standing still always passes (and one already too close may not get
    worse). ``rj`` is the second robot of a pair (moves are then relative)."""

    ri: np.ndarray
    rj: np.ndarray | None
    reason: np.ndarray | int
    other_i: np.ndarray | int
    other_j: np.ndarray | int
    clearance: Callable[..., np.ndarray]
    args: tuple[np.ndarray, ...]
    need: np.ndarray

    def bad(self, v: np.ndarray, dt: float) -> np.ndarray:
        w = v[self.ri] if self.rj is None else v[self.ri] - v[self.rj]
        return np.flatnonzero(self.clearance(*self.args, w[:, 0] * dt, w[:, 1] * dt) < self.need)

    def fraction(self, v: np.ndarray, sel: np.ndarray, dt: float) -> np.ndarray:
        """Largest clear fraction of the step for instances ``sel`` (bisection; 0 is clear)."""
        ri = self.ri[sel]
        w = v[ri] if self.rj is None else v[ri] - v[self.rj[sel]]
        dx, dy = w[:, 0] * dt, w[:, 1] * dt
        args = [a[sel] for a in self.args]
        need = self.need[sel]
        lo = np.zeros(len(sel))
        hi = np.ones(len(sel))
        for _ in range(_BISECTIONS):
            mid = 0.5 * (lo + hi)
            good = self.clearance(*args, dx * mid, dy * mid) >= need
            lo = np.where(good, mid, lo)
            hi = np.where(good, hi, mid)
        return lo

    def record(self, rec: _Records, sel: np.ndarray, detail: int) -> None:
        pick = _pick
        rec.add(self.ri[sel], pick(self.reason, sel), pick(self.other_i, sel), detail)
        if self.rj is not None:
            rec.add(self.rj[sel], pick(self.reason, sel), pick(self.other_j, sel), detail)


def _pick(x: np.ndarray | int, sel: np.ndarray) -> np.ndarray | int:
    return x if isinstance(x, int) else x[sel]


def _need(
    clearance: Callable[..., np.ndarray], args: tuple[np.ndarray, ...], cheap: np.ndarray,
    required: np.ndarray, square: bool = False,
) -> np.ndarray:  # fmt: skip
    """``min(clearance of a zero move, required)``, the zero move evaluated (by ``clearance``
    itself, so standing still passes exactly) only where the cheap distance is near ``required``."""
    close = np.flatnonzero(cheap < required + 1e-9)
    need = required * required if square else required.copy()
    if len(close):
        z = np.zeros(len(close))
        c0 = clearance(*(a[close] for a in args), z, z)
        need[close] = np.minimum(c0, need[close])
    return need


def _step_terms(
    b: Barrier, p: np.ndarray, speed: np.ndarray, near: Neighbourhood, dt: float
) -> list[_StepTerm]:
    """The step constraints that moves of ``speed * dt`` metres could violate this tick."""
    g = b.geo
    x, y = p[:, 0], p[:, 1]
    move = speed * dt * (1.0 + 1e-9) + 1e-12
    terms = []
    r, k = near.circ_r, near.circ_k
    m = np.flatnonzero(near.circ_d - move[r] < b.req[r] + g.cr[k]) if len(r) else r
    if len(m):
        r, k = r[m], k[m]
        args = (g.cx[k], g.cy[k], x[r], y[r])
        need = _need(_circle_clearance, args, near.circ_d[m], b.req[r] + g.cr[k])
        terms.append(
            _StepTerm(r, None, g.ckind[k] + 2, g.cid[k], -1, _circle_clearance, args, need)
        )
    r, e = near.edge_r, near.edge_e
    m = np.flatnonzero(near.edge_d - move[r] < b.req[r]) if len(r) else r
    if len(m):
        r, e = r[m], e[m]
        pk = g.epoly[e]
        args = (x[r], y[r], g.ex0[e], g.ey0[e], g.ex1[e], g.ey1[e])
        need = _need(_edge_clearance, args, near.edge_d[m], b.req[r])
        terms.append(
            _StepTerm(r, None, g.pkind[pk] + 2, g.pid[pk], -1, _edge_clearance, args, need)
        )
    if len(near.in_r):  # centre inside a polygon: the end point may not be deeper
        r, pk = near.in_r, near.in_p

        def depth(*a: np.ndarray) -> np.ndarray:
            px, py, k, dx, dy = a
            return g.polygon_signed_distance(px + dx, py + dy, k)[0]

        args = (x[r], y[r], pk)
        need = _need(depth, args, np.full(len(r), -np.inf), np.full(len(r), np.inf))
        terms.append(_StepTerm(r, None, g.pkind[pk] + 2, g.pid[pk], -1, depth, args, need))
    i, j = near.pair_i, near.pair_j
    if not len(i):
        return terms
    ds = b.ds[i, j]
    m = np.flatnonzero(near.pair_d - move[i] - move[j] < ds)
    if len(m):
        i, j = i[m], j[m]
        args = (x[i] - x[j], y[i] - y[j])
        need = _need(swept_pair_distance2, args, near.pair_d[m], ds[m], square=True)
        terms.append(_StepTerm(i, j, 5, b.ids[j], b.ids[i], swept_pair_distance2, args, need))
    return terms


def _step_check(
    b: Barrier, p: np.ndarray, v: np.ndarray, near: Neighbourhood, dt: float, rec: _Records,
    walls: bool = True,
) -> np.ndarray:  # fmt: skip
    """Make every straight step ``p -> p + v dt`` clear (see the module docstring); returns new v.

    Walls (unless ``walls`` is False: none within reach): the velocity is clipped per axis.
    Others: a few passes scale each offending robot by the largest clear fraction of its step
    (both robots of a pair); any robot still offending after that is stopped, repeatedly, which
    ends because a stopped robot passes every static check and two stopped robots keep their
    distance."""
    if walls:
        lo, hi = (np.minimum(p, b.lo) - p) / dt, (np.maximum(p, b.hi) - p) / dt
        w = np.minimum(np.maximum(v, lo), hi)
        rec.add(np.flatnonzero((w[:, 0] != v[:, 0]) | (w[:, 1] != v[:, 1])), 2, -1, D_STEP)
        v = w
    terms = _step_terms(b, p, np.sqrt(v[:, 0] ** 2 + v[:, 1] ** 2), near, dt)
    if not terms:
        return v
    for attempt in range(_STEP_PASSES + len(v) + 1):
        bad = [t.bad(v, dt) for t in terms]
        if not any(len(s) for s in bad):
            break
        stop = attempt >= _STEP_PASSES
        frac = np.ones(len(v))
        for t, s in zip(terms, bad, strict=True):
            if len(s):
                f = np.zeros(len(s)) if stop else t.fraction(v, s, dt)
                t.record(rec, s, D_STOP if stop else D_STEP)
                np.minimum.at(frac, t.ri[s], f)
                if t.rj is not None:
                    np.minimum.at(frac, t.rj[s], f)
        v = v * frac[:, None]
    else:  # unreachable (each stop pass stops a moving robot); stopping all is always safe
        for t in terms:
            v[t.ri] = 0.0
            if t.rj is not None:
                v[t.rj] = 0.0
    return v


def _barrier(
    b: Barrier, p: np.ndarray, u: np.ndarray, near: Neighbourhood, walls: bool, rec: _Records
) -> np.ndarray:
    """The barrier-certificate QP over every constraint of ``near`` (and the walls); returns v
    (``u`` itself when no constraint is violated)."""
    ci, ax, ay, bb, kind, other = b.half_spaces(p, near, walls=walls)
    hit = np.flatnonzero(bb - (ax * u[ci, 0] + ay * u[ci, 1]) > 1e-9)
    if not len(hit):
        return u
    rec.add(ci[hit], kind[hit] + 2, other[hit], D_BARRIER)
    return _clamp_speed(solve_qp(u, ci, ax, ay, bb, b.vmax), b.vmax, None)


def _pairs_and_walls(
    b: Barrier, small: SmallTeam, p: np.ndarray, u: np.ndarray, near: Neighbourhood,
    walls: bool, dt: float, rec: _Records,
) -> np.ndarray:  # fmt: skip
    """:func:`_barrier` then :func:`_step_check` when only walls and robot pairs are near: the
    same arithmetic in plain Python floats, numpy only for the QP and for steps to shorten."""
    pts, ul = p.tolist(), u.tolist()
    cons = small.half_spaces(pts, near, walls)
    hit = [c for c in cons if c[3] - (c[1] * ul[c[0]][0] + c[2] * ul[c[0]][1]) > 1e-9]
    v = u
    if hit:
        rec.add(np.array([c[0] for c in hit]), np.array([c[4] + 2 for c in hit]),
                np.array([c[5] for c in hit]), D_BARRIER)  # fmt: skip
        ci, ax, ay, bb = (np.array(col) for col in list(zip(*cons, strict=True))[:4])
        v = _clamp_speed(solve_qp(u, ci, ax, ay, bb, b.vmax), b.vmax, None)
    if not small.steps_clear(pts, v.tolist(), near, walls, dt):
        v = _step_check(b, p, v, near, dt, rec, walls)
    return v


def _separation(world: World) -> PairTable:
    """``world.min_separation`` of every pair, called once per pair of distinct robot radii and
    kept per pair of radii (metres; no (N, N) matrix: 10,000 robots would need 800 MB)."""
    robots = world.robots
    _, first, inv = np.unique([r.radius for r in robots], return_index=True, return_inverse=True)
    rep = [robots[int(k)] for k in first]
    table = np.array([[world.min_separation(a, c) for c in rep] for a in rep], dtype=np.float64)
    return PairTable(table, inv.reshape(-1))


class Shield:
    """The safety filter of a world: safe velocities from requested ones, vectorised over robots.

    Args:
        world: the scene (arena, robots with radius, max_speed, max_accel; obstacles; regions).
        dt: control period in seconds (default ``world.dt``); positions advance by ``v * dt``.
        margin: clearance in metres added to each robot's radius against walls, obstacles and
            forbidden regions (not to the robot-robot separation).
        gamma: barrier gain in 1/s: a robot approaches a wall, obstacle or region at most at
            ``gamma`` times its remaining clearance (a pair: each robot half of that). With
            ``gamma <= max_accel / max_speed`` (4 with the defaults) braking stays within max_accel.

    Raises:
        Lan2cbError: ``dt`` or ``gamma`` is not a positive number, or ``margin`` is negative.

    Example:
        shield = Shield(world, margin=0.05)
    """

    def __init__(
        self, world: World, *, dt: float | None = None, margin: float = 0.02, gamma: float = 4.0
    ) -> None:
        dt = world.dt if dt is None else dt
        for name, value, ok in (
            ("dt", dt, dt > 0),
            ("gamma", gamma, gamma > 0),
            ("margin", margin, margin >= 0),
        ):
            if not (np.isfinite(value) and ok):
                raise Lan2cbError(f"shield {name} must be a finite {'non-negative' if name == 'margin' else 'positive'} number, got {value!r}")  # fmt: skip
        self.world = world
        self.dt = float(dt)
        self.margin = float(margin)
        self.gamma = float(gamma)
        self._b = Barrier(
            world, _separation(world), margin=self.margin, gamma=self.gamma, dt=self.dt
        )
        self._dv = np.array([r.max_accel for r in world.robots], dtype=np.float64) * self.dt
        self._dv_tol = self._dv + 1e-12  # a jump above it is limited
        self._limits = np.concatenate((self._b.vmax, self._b.vmax, self._dv_tol))
        self._ids = [r.id for r in world.robots]
        self._small = SmallTeam(self._b) if len(self._ids) <= MAX_ROBOTS else None

    def filter(
        self, positions: np.ndarray, desired: np.ndarray, previous: np.ndarray | None = None
    ) -> ShieldResult:
        """Safe velocities, per robot as close as the constraints allow to the desired ones.

        Args:
            positions: (N, 2) current robot centres in metres, rows in ``world.robots`` order.
            desired: (N, 2) requested velocities in m/s (a non-finite row counts as 0).
            previous: (N, 2) velocities applied last tick in m/s, for the acceleration limit; None
                (or a non-finite row) means no acceleration limit this tick.

        Returns:
            A :class:`ShieldResult`. Speeds never exceed ``max_speed``; moving straight by
            ``v * dt`` no robot comes within radius + margin of a wall, obstacle or forbidden region,
            nor closer than ``world.min_separation`` to another robot; a robot already too close
            may move only so that this does not get worse (moving away is preferred).

        Raises:
            Lan2cbError: an array does not have shape (N, 2), or a position is not finite.

        Example:
            v = shield.filter(sim.robot_positions, desired, previous).velocities
        """
        b = self._b
        n = len(self._ids)
        p = _rows(positions, "positions", n)
        scan = None if self._small is None else self._small.scan(p)
        quiet = scan is not None and scan.quiet  # only ever True for finite positions
        if not quiet and not np.isfinite(p).all():
            raise Lan2cbError("shield positions must be finite numbers (metres)")
        raw = _rows(desired, "desired", n)
        prev = None if previous is None else _rows(previous, "previous", n)
        plain = self._within_limits(raw, prev)  # then no speed or acceleration limit applies
        if plain and quiet:
            return ShieldResult(raw.copy(), np.zeros(n, dtype=bool), [])
        rec = _Records()
        u = raw.copy()
        bad = None
        if not plain:
            bad = ~np.isfinite(u).all(axis=1)
            if bad.any():
                u[bad] = 0.0
                rec.add(np.flatnonzero(bad), 0, -1, D_NONFINITE)
            u = _clamp_speed(u, b.vmax, rec)
            if prev is not None:
                u, prev = self._limit_accel(u, prev, rec)
        if quiet:  # nothing within reach: u passes unchanged
            v = u
        else:
            near = b.near(p, scan)
            walls = scan is None or scan.walls
            if self._small is not None and scan is not None and not scan.static:
                v = _pairs_and_walls(b, self._small, p, u, near, walls, self.dt, rec)
            else:
                v = _barrier(b, p, u, near, walls, rec)
                v = _step_check(b, p, v, near, self.dt, rec, walls)  # only shrinks velocities
        if plain and v is u:  # nothing changed
            return ShieldResult(v, np.zeros(n, dtype=bool), rec.build(self._ids))
        if prev is not None:
            jump = np.hypot(v[:, 0] - prev[:, 0], v[:, 1] - prev[:, 1])
            rec.add(np.flatnonzero(jump > self._dv + 1e-9), 1, -1, D_ACCEL_SAFETY)
        diff = np.maximum(np.abs(v[:, 0] - raw[:, 0]), np.abs(v[:, 1] - raw[:, 1]))
        modified = diff > 1e-9 if bad is None else bad | (diff > 1e-9)
        return ShieldResult(v, modified, rec.build(self._ids))

    def _within_limits(self, u: np.ndarray, prev: np.ndarray | None) -> bool:
        """True when every row of ``u`` is finite, within ``max_speed`` and within
        ``max_accel * dt`` of a finite ``prev`` row no faster than ``max_speed``: then neither the
        speed clamp nor the acceleration limit changes it (the same tests, elementwise)."""
        if prev is None:
            a, limit = u, self._b.vmax
        else:
            a, limit = np.concatenate((u, prev, u - prev)), self._limits
        return np.count_nonzero(np.hypot(a[:, 0], a[:, 1]) <= limit) == len(a)  # NaN, inf fail

    def _limit_accel(
        self, u: np.ndarray, prev: np.ndarray, rec: _Records
    ) -> tuple[np.ndarray, np.ndarray]:
        """Closest velocity in {|v| <= vmax} ∩ {|v - prev| <= max_accel dt}; speed wins if empty.

        Returns it and ``prev`` as used: rows not finite become NaN (no limit), faster ones are
        scaled to ``max_speed``."""
        vmax = self._b.vmax
        if np.count_nonzero(np.hypot(prev[:, 0], prev[:, 1]) <= vmax) != len(prev):
            prev = np.where(np.isfinite(prev).all(axis=1)[:, None], prev, np.nan)
            prev = _clamp_speed(prev, vmax, None)
        jump = np.hypot(u[:, 0] - prev[:, 0], u[:, 1] - prev[:, 1])
        over = np.flatnonzero(jump > self._dv_tol)  # NaN rows are never over
        if not len(over):
            return u, prev
        if len(over) <= _FEW_ROWS:
            rec.add(over, 1, -1, D_ACCEL)
            return limit_rows(u, prev, jump, over.tolist(), vmax, self._dv), prev
        cx, cy, r1, r2 = prev[over, 0], prev[over, 1], self._b.vmax[over], self._dv[over]
        f = r2 / jump[over]
        yx, yy = cx + (u[over, 0] - cx) * f, cy + (u[over, 1] - cy) * f  # onto the accel disc
        # Else both circles are active: their intersection point nearer to u (or, disjoint discs,
        # the speed-disc point nearest the accel disc).
        dc = np.maximum(np.hypot(cx, cy), 1e-100)
        ex, ey = cx / dc, cy / dc
        a = np.minimum((r1 * r1 - r2 * r2 + dc * dc) / (2.0 * dc), r1)
        h = np.sqrt(np.maximum(r1 * r1 - a * a, 0.0))
        h = np.where((u[over, 1] - a * ey) * ex - (u[over, 0] - a * ex) * ey >= 0.0, h, -h)
        inside = yx * yx + yy * yy <= r1 * r1
        u = u.copy()
        u[over, 0] = np.where(inside, yx, a * ex - h * ey)
        u[over, 1] = np.where(inside, yy, a * ey + h * ex)
        rec.add(over, 1, -1, D_ACCEL)
        return u, prev


def _rows(a: np.ndarray, name: str, n: int) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.shape != (n, 2):
        raise Lan2cbError(f"shield {name} must have shape ({n}, 2), got {arr.shape}")
    return arr


def _clamp_speed(u: np.ndarray, vmax: np.ndarray, rec: _Records | None) -> np.ndarray:
    """``u`` with rows faster than ``vmax`` scaled to just below it (m/s); ``rec`` records the
    rows that were faster by more than float noise."""
    speed = np.hypot(u[:, 0], u[:, 1])
    over = np.flatnonzero(speed > vmax)
    if not len(over):
        return u
    u = u.copy()
    u[over] *= (vmax[over] / speed[over] * (1.0 - 1e-12))[:, None]  # strictly, despite round-off
    if rec is not None:
        rec.add(over[speed[over] > vmax[over] + 1e-9], 0, -1, D_SPEED)
    return u
