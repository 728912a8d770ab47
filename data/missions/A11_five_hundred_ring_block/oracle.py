"""Oracle of A11: at some moment the five hundred robots stood on the 500 evenly spaced points of
the circle of radius 40 m around the centre mark (region 0), one point due east, one robot on each;
at the end they stand on the 500 points of a block of 20 rows of 25 (rows east-west, 1.5 m apart
both ways) centred on the mark, one robot on each, and the circle came first. Reads only the
recorded trajectory."""

import math

import numpy as np

from lan2cb.bench.oracle import Run, Verdict, missing_parts

N = 500
RADIUS = 40.0
COLS, ROWS, STEP = 25, 20, 1.5
TOL = 0.15
"""Allowed position error of a formation point (metres)."""

ROBOTS = range(N)
REGIONS = (0,)


def _foreign(run: Run) -> str:
    """What this mission's world has that the run's world lacks ("" when nothing)."""
    missing = missing_parts(run, ROBOTS, REGIONS)
    if len(run.world.robots) != N:
        missing.insert(0, f"exactly {N} robots")
    return ", ".join(missing[:3])


def _on_slots(frame: np.ndarray, c: np.ndarray) -> bool:
    """Every robot within TOL of its own one of the N circle points (first due east)."""
    d = frame - c
    if np.abs(np.hypot(d[:, 0], d[:, 1]) - RADIUS).max() > TOL:
        return False
    step = 2 * math.pi / N
    k = np.rint(np.mod(np.arctan2(d[:, 1], d[:, 0]), 2 * math.pi) / step).astype(int) % N
    slots = c + RADIUS * np.stack([np.cos(k * step), np.sin(k * step)], axis=1)
    return bool(np.linalg.norm(frame - slots, axis=1).max() <= TOL and len(set(k.tolist())) == N)


def judge(run: Run) -> Verdict:
    missing = _foreign(run)
    if missing:
        return Verdict(False, f"not a run of this mission's world (it has no {missing})")
    traj = run.trajectory
    c = np.array(run.world.region(0).centroid)
    rel = traj.robots - c
    near = np.abs(np.hypot(rel[..., 0], rel[..., 1]) - RADIUS).max(axis=1) <= TOL
    circle = next((k for k in np.flatnonzero(near) if _on_slots(traj.robots[k], c)), None)
    if circle is None:
        worst = np.abs(np.hypot(rel[..., 0], rel[..., 1]) - RADIUS).max(axis=1).min()
        return Verdict(
            False,
            f"the 500 robots never stood evenly on the 40 m circle (best frame: a robot "
            f"{worst:.2f} m off the circle)",
        )
    final = traj.robots[-1]
    origin = c - np.array([(COLS - 1) * STEP / 2, (ROWS - 1) * STEP / 2])
    ij = np.rint((final - origin) / STEP).astype(int)
    inside = (ij[:, 0] >= 0) & (ij[:, 0] < COLS) & (ij[:, 1] >= 0) & (ij[:, 1] < ROWS)
    err = np.linalg.norm(final - (origin + ij * STEP), axis=1)
    if not inside.all() or err.max() > TOL:
        bad = int((~inside | (err > TOL)).sum())
        return Verdict(False, f"at the end {bad} robots are not on a point of the 25 x 20 block")
    if len({(int(i), int(j)) for i, j in ij}) != N:
        return Verdict(False, "at the end some points of the block have two robots, others none")
    return Verdict(
        True,
        f"circle of 500 at t={traj.times[circle]:.1f} s, then the 25 x 20 block (1.5 m) on the mark",
    )
