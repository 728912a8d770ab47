"""Oracle of A04: at some moment the twelve west robots stood evenly on a 3 m circle around region 0
while the twelve east robots stood evenly along the perimeter of the axis-aligned square around
region 1 whose corners are 3 m from its centre; at the end all 24 robots are inside region 2.
Reads only the recorded trajectory."""

import math

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

RING_TOL = 0.15
"""Allowed error on the circle's radius and on the distance to the square's edge (metres)."""


def _square_arc(p: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Distance of each point (relative to the centre) to the square of half-side h, and its arc
    position along the perimeter (metres, counter-clockwise from the south-west corner)."""
    x, y = p[:, 0], p[:, 1]
    dist = np.abs(np.maximum(np.abs(x), np.abs(y)) - h)
    arc = np.empty(len(p))
    for i, (px, py) in enumerate(zip(x, y, strict=True)):
        if abs(py) >= abs(px):
            arc[i] = px + h if py < 0 else 4 * h + (h - px)  # bottom / top side
        else:
            arc[i] = 2 * h + (py + h) if px > 0 else 6 * h + (h - py)  # right / left side
    return dist, arc % (8 * h)


def _even(values: np.ndarray, period: float, tol: float) -> bool:
    """True if the sorted values, read cyclically over period, have gaps within tol of even."""
    v = np.sort(values % period)
    gaps = np.diff(np.append(v, v[0] + period))
    return bool(np.abs(gaps - period / len(v)).max() <= tol)


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    if not {0, 1, 2} <= {r.id for r in world.regions}:
        return Verdict(False, "the world lacks regions 0, 1, 2")
    mid = (world.arena.xmin + world.arena.xmax) / 2
    west = [run.robot_index(r.id) for r in world.robots if r.position[0] < mid]
    east = [run.robot_index(r.id) for r in world.robots if r.position[0] >= mid]
    if len(west) != 12 or len(east) != 12:
        return Verdict(False, "the world does not have twelve robots on each side")
    c0 = np.array(world.region(0).centroid)
    c1 = np.array(world.region(1).centroid)
    h = 3.0 / math.sqrt(2)
    circle_ok = np.zeros(len(traj.times), dtype=bool)
    square_ok = np.zeros(len(traj.times), dtype=bool)
    for k, frame in enumerate(traj.robots):
        rel = frame[west] - c0
        radii = np.linalg.norm(rel, axis=1)
        if np.abs(radii - 3.0).max() <= RING_TOL:
            angles = np.arctan2(rel[:, 1], rel[:, 0])
            circle_ok[k] = _even(angles, 2 * math.pi, math.radians(12))
        dist, arc = _square_arc(frame[east] - c1, h)
        if dist.max() <= RING_TOL:
            square_ok[k] = _even(arc, 8 * h, 0.35)
    if not circle_ok.any():
        return Verdict(False, "the west twelve never stood evenly on a 3 m circle around region 0")
    if not square_ok.any():
        return Verdict(False, "the east twelve never stood evenly around the square of region 1")
    both = np.flatnonzero(circle_ok & square_ok)
    if not len(both):
        return Verdict(False, "the circle and the square never stood at the same time")
    area = world.region(2)
    final = traj.robots[-1]
    outside = [traj.robot_ids[i] for i, p in enumerate(final) if not area.contains(tuple(p))]
    if outside:
        return Verdict(
            False, f"robots {outside} are not inside the assembly area (region 2) at the end"
        )
    if traj.times[-1] <= traj.times[both[0]]:
        return Verdict(False, "the gathering did not come after the two shapes")
    return Verdict(
        True,
        f"circle and square stood at t={traj.times[both[0]]:.1f} s; all 24 gathered in region 2",
    )
