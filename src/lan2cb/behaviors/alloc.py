"""Goal allocation: which robot takes which goal.

Every function takes positions as sequences of (x, y) pairs in metres (lists of tuples or lists of
lists) and returns plain Python values. An assignment is a list with one entry per robot (in the
order the robots were given): the index of its goal in ``goals``, or -1 when the robot gets no goal
(more robots than goals). Bad input (NaN, wrong shapes, empty goals) raises ``AllocationError``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial.distance import cdist

from ..errors import AllocationError

Point = tuple[float, float]

_TIE_BREAK = 1e-7
"""Weight of the sum of squared distances in ``min_conflict``'s cost (relative to d_max): large
enough to beat rounding when robots are at least ~1/10,000 of the spread apart, small enough to
keep the sum of distances minimal up to a relative 1e-7."""

_ROWS = 512
"""Rows of the cost matrix transformed at a time (bounds the temporary memory)."""

__all__ = ["Assignment", "by_id", "capt", "crossings", "min_conflict"]


@dataclass(frozen=True)
class Assignment:
    """A CAPT assignment with synchronised arrival.

    Attributes:
        goal_index: one entry per robot: index of its goal, or -1 for no goal.
        speeds: one constant speed per robot, m/s (0.0 for robots without a goal).
        arrival_time: time T at which every robot reaches its goal when all start together, s.

    Example:
        plan = capt(starts, goals, 1.0)  # robot i: goal plan.goal_index[i], plan.speeds[i] m/s
    """

    goal_index: list[int]
    speeds: list[float]
    arrival_time: float


def _points(name: str, points: Sequence[Sequence[float]]) -> np.ndarray:
    """``points`` as a float (n, 2) array; AllocationError naming ``name`` if it is not one."""
    if isinstance(points, str | bytes):
        raise AllocationError(f"{name} must be a sequence of (x, y) pairs, got a string")
    try:
        arr = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise AllocationError(
            f"{name} must be a sequence of (x, y) pairs of numbers, got {points!r:.80}"
        ) from None
    if arr.size == 0:
        return np.zeros((0, 2))
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise AllocationError(
            f"{name} must be a sequence of (x, y) pairs; got an array of shape {arr.shape}"
        )
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise AllocationError(
            f"{name}[{i}] = ({arr[i, 0]}, {arr[i, 1]}) is not a finite point (NaN or infinite)"
        )
    return arr


def _starts_goals(
    starts: Sequence[Sequence[float]], goals: Sequence[Sequence[float]]
) -> tuple[np.ndarray, np.ndarray]:
    s = _points("starts", starts)
    g = _points("goals", goals)
    if len(s) and not len(g):
        raise AllocationError(f"goals is empty: nothing to assign to {len(s)} robots")
    return s, g


def _solve(cost: np.ndarray) -> list[int]:
    """Row-wise goal index of the min-sum assignment of a (robots, goals) cost matrix."""
    out = [-1] * cost.shape[0]
    if cost.size == 0:
        return out
    rows, cols = linear_sum_assignment(cost)
    for r, c in zip(rows.tolist(), cols.tolist(), strict=True):
        out[r] = c
    return out


def by_id(robot_ids: Sequence[int], goals: Sequence[Sequence[float]]) -> list[int]:
    """Default mapping: the k-th robot in ascending id order gets goal k.

    Ignores positions, so paths may cross; prefer ``min_conflict`` when robots start apart.

    Args:
        robot_ids: robot ids (distinct integers), in any order.
        goals: goal positions (x, y), metres.

    Returns:
        One goal index per robot, in the order of ``robot_ids``; -1 for the robots beyond the
        number of goals (the ones with the largest ids).

    Example:
        goals_idx = by_id([3, 1, 2], [(0, 0), (1, 0)])  # -> [-1, 0, 1]
    """
    g = _points("goals", goals)
    ids: list[int] = []
    for i, rid in enumerate(robot_ids):
        if isinstance(rid, bool) or not isinstance(rid, int | np.integer):
            raise AllocationError(f"robot_ids[{i}] = {rid!r} is not an integer robot id")
        ids.append(int(rid))
    if len(set(ids)) != len(ids):
        dup = next(r for r in ids if ids.count(r) > 1)
        raise AllocationError(f"robot_ids contains robot {dup} more than once")
    if ids and not len(g):
        raise AllocationError(f"goals is empty: nothing to assign to {len(ids)} robots")
    rank = {rid: k for k, rid in enumerate(sorted(ids))}
    return [rank[rid] if rank[rid] < len(g) else -1 for rid in ids]


def min_conflict(starts: Sequence[Sequence[float]], goals: Sequence[Sequence[float]]) -> list[int]:
    """Assign goals so that the sum of straight-line distances is minimal (no crossing paths).

    Solves the linear assignment problem (Hungarian method, scipy ``linear_sum_assignment``) on
    Euclidean start-goal distances d. Ties (robots and goals on one line, where many orders give
    the same sum) go to the smallest sum of squared distances: the cost is
    d + 1e-7 * d^2 / d_max, so the distance sum is minimal up to a relative 1e-7. Properties: no
    two straight-line paths cross. If paths a->g1 and b->g2 crossed at a point p, swapping goals
    would give |a-g2| + |b-g1| < |a-p| + |p-g2| + |b-p| + |p-g1| = |a-g1| + |b-g2| (strict
    triangle inequality), contradicting minimality. Robots on one line never have to pass each
    other: they keep their order along it (no head-on paths, no path inside another, no robot
    parked in another's path), though two robots driving the same way may share part of the line,
    one behind the other. Paths may still touch at an end point, and robots still need the shield
    when they pass close to each other. With more goals than robots some goals stay unassigned;
    with more robots than goals some robots get -1.

    Args:
        starts: robot positions (x, y), metres, one per robot.
        goals: goal positions (x, y), metres.

    Returns:
        One goal index per start (into ``goals``), or -1 for a robot left without a goal.

    Example:
        goals_idx = min_conflict([(0, 0), (1, 0)], [(1, 1), (0, 1)])  # -> [1, 0]
        goals_idx = min_conflict([(0, 0), (1, 0)], [(2, 0), (3, 0)])  # -> [0, 1], never [1, 0]
    """
    s, g = _starts_goals(starts, goals)
    cost = cdist(s, g)
    longest = float(cost.max()) if cost.size else 0.0
    if longest > 0.0:
        # Lexicographic objective: sum of distances first, then sum of squared distances.
        # Computed in place, a block of rows at a time (one matrix in memory, not two: 800 MB
        # for 10,000 robots): cost = d + (TIE_BREAK / d_max) * d^2.
        weight = _TIE_BREAK / longest
        for start in range(0, len(cost), _ROWS):
            rows = cost[start : start + _ROWS]
            rows += weight * np.square(rows)
    return _solve(cost)


def _speed_limits(max_speed: float | Sequence[float], n: int) -> np.ndarray:
    if isinstance(max_speed, int | float | np.integer | np.floating):
        limits = np.full(n, float(max_speed))
    else:
        try:
            limits = np.asarray(max_speed, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise AllocationError(
                f"max_speed must be a number or one number per robot, got {max_speed!r:.80}"
            ) from None
        if limits.shape != (n,):
            raise AllocationError(f"max_speed has {limits.size} values but there are {n} robots")
    if not (np.isfinite(limits).all() and (limits > 0).all()):
        raise AllocationError(f"max_speed must be positive and finite, got {max_speed!r:.80}")
    return limits


def capt(
    starts: Sequence[Sequence[float]],
    goals: Sequence[Sequence[float]],
    max_speed: float | Sequence[float],
) -> Assignment:
    """CAPT: assign goals by minimal sum of squared distances, then arrive all at the same time.

    Concurrent Assignment and Planning of Trajectories (Turpin, Michael, Kumar 2014) for
    holonomic robots. Every robot drives its straight line at constant speed d_i / T, where
    T = max_i d_i / max_speed_i, so all robots start and stop together. For robots whose starts
    are at least D apart and whose goals are at least D apart, robots stay at least D / sqrt(2)
    apart at every instant (D > 2 * sqrt(2) * radius means no collision). Paths may cross in
    space, but robots pass the crossing point at different times; use ``min_conflict`` when
    paths must not cross at all.

    Args:
        starts: robot positions (x, y), metres, one per robot.
        goals: goal positions (x, y), metres.
        max_speed: speed limit, m/s: one number for all robots or one per robot.

    Returns:
        An Assignment: ``goal_index`` (one per robot, -1 = none), ``speeds`` (m/s, one per
        robot, each <= its max_speed), ``arrival_time`` (s; 0.0 if every robot is at its goal).

    Example:
        plan = capt(positions, goals, max_speed=0.5)  # drive robot i at plan.speeds[i]
    """
    s, g = _starts_goals(starts, goals)
    limits = _speed_limits(max_speed, len(s))
    index = _solve(cdist(s, g, "sqeuclidean"))
    dist = np.zeros(len(s))
    for i, j in enumerate(index):
        if j >= 0:
            dist[i] = math.hypot(*(g[j] - s[i]))
    arrival = float(np.max(dist / limits)) if len(s) else 0.0
    if arrival <= 0.0:
        return Assignment(index, [0.0] * len(s), 0.0)
    speeds = np.minimum(dist / arrival, limits)
    return Assignment(index, [float(v) for v in speeds], arrival)


def crossings(
    starts: Sequence[Sequence[float]],
    goals: Sequence[Sequence[float]],
    assignment: Sequence[int],
) -> int:
    """Count the pairs of assigned straight-line paths that cross or make robots pass each other.

    Counted: a proper crossing (an intersection at a single point interior to both segments), and
    a collinear overlap in which the two robots must pass each other on their common line: the
    paths overlap head-on, one path lies inside the other, or a robot that stays where it is (start
    = goal) sits inside another's path. Not counted: paths that only touch (a shared goal, an end
    point on the other path) and paths on one line driven the same way one behind the other (the
    robots keep their order, as in a convoy).

    Args:
        starts: robot positions (x, y), metres, one per robot.
        goals: goal positions (x, y), metres.
        assignment: one goal index per robot, -1 = no goal (as returned by the other functions).

    Returns:
        The number of unordered pairs of robots whose start->goal segments cross or overlap.

    Example:
        n = crossings(starts, goals, min_conflict(starts, goals))  # -> 0
        n = crossings([(0, 0), (1, 0)], [(3, 0), (2, 0)], [0, 1])  # -> 1 (path inside a path)
    """
    s, g = _starts_goals(starts, goals)
    if isinstance(assignment, str | bytes) or len(assignment) != len(s):
        raise AllocationError(
            f"assignment must have one entry per start ({len(s)}), got {assignment!r:.80}"
        )
    idx: list[int] = []
    for i, j in enumerate(assignment):
        if isinstance(j, bool) or not isinstance(j, int | np.integer) or not -1 <= j < len(g):
            raise AllocationError(
                f"assignment[{i}] = {j!r} is not a goal index in [-1, {len(g) - 1}]"
            )
        idx.append(int(j))
    keep = np.array([j >= 0 for j in idx], dtype=bool)
    if keep.sum() < 2:
        return 0
    p = s[keep]
    q = g[np.array(idx)[keep]]
    scale = max(1.0, float(np.abs(np.concatenate([p, q])).max()))
    tol = 1e-12 * scale  # lengths below this are zero
    eps = tol * scale  # cross products below this are zero (collinear)
    e = q - p  # path vectors
    length = np.hypot(e[:, 0], e[:, 1])

    def cross(c: np.ndarray) -> np.ndarray:
        # (q_i - p_i) x (c_j - p_i): rows = reference segment i, columns = point c_j.
        return e[:, None, 0] * (c[None, :, 1] - p[:, None, 1]) - e[:, None, 1] * (
            c[None, :, 0] - p[:, None, 0]
        )

    def dot(c: np.ndarray) -> np.ndarray:
        # (q_i - p_i) . (c_j - c_i): how far point c_j is ahead of c_i along segment i.
        return e[:, None, 0] * (c[None, :, 0] - c[:, None, 0]) + e[:, None, 1] * (
            c[None, :, 1] - c[:, None, 1]
        )

    # c1[i, j], c2[i, j]: side of p_j and of q_j relative to segment i (0 = on its line).
    c1, c2 = cross(p), cross(q)
    o1 = np.where(np.abs(c1) <= eps, 0, np.sign(c1))
    o2 = np.where(np.abs(c2) <= eps, 0, np.sign(c2))
    straddle = o1 * o2 < 0  # segment j's ends on strictly opposite sides of segment i's line
    proper = straddle & straddle.T
    # Collinear pairs: both ends of segment j on the line of segment i (judged from the longer of
    # the two). The robots pass each other iff their order along the line differs at start and
    # goal; a pair driving the same way one behind the other keeps its order.
    on_line = (o1 == 0) & (o2 == 0) & (length[:, None] > tol)
    ahead_start, ahead_goal = dot(p), dot(q)
    lim = tol * length[:, None]
    swap = on_line & (
        ((ahead_start > lim) & (ahead_goal < -lim)) | ((ahead_start < -lim) & (ahead_goal > lim))
    )
    passing = np.where(length[:, None] >= length[None, :], swap, swap.T)
    return int(np.triu(proper | passing, k=1).sum())
