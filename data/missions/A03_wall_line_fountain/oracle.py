"""Oracle of A03: at some moment all eight robots stood in one straight east-west line close to the
south wall, neighbours 1 m apart; afterwards they ended evenly spaced on a circle of radius 3 m around
the fountain (region 0). Reads only the recorded trajectory."""

import math

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

WALL_BAND = 1.2
"""A robot 'along the south wall' has its centre at most this far from the wall (metres)."""


def _lined_up(frame: np.ndarray, ymin: float) -> bool:
    y = frame[:, 1]
    if (y - ymin).max() > WALL_BAND or np.ptp(y) > 0.2:
        return False
    gaps = np.diff(np.sort(frame[:, 0]))
    return bool(np.abs(gaps - 1.0).max() <= 0.15)


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    if not {0} <= {r.id for r in world.regions}:
        return Verdict(False, "the world lacks regions 0")
    if traj.robots.shape[1] != 8:
        return Verdict(False, "the world does not have eight robots")
    lined = [k for k, frame in enumerate(traj.robots) if _lined_up(frame, world.arena.ymin)]
    if not lined:
        return Verdict(
            False, "the eight robots never stood in a line along the south wall 1 m apart"
        )
    c = np.array(world.region(0).centroid)
    final = traj.robots[-1]
    rel = final - c
    radii = np.linalg.norm(rel, axis=1)
    if np.abs(radii - 3.0).max() > 0.15:
        return Verdict(
            False, f"final distances to the fountain {np.round(radii, 2).tolist()}, expected 3 m"
        )
    angles = np.sort(np.arctan2(rel[:, 1], rel[:, 0]))
    gaps = np.diff(np.append(angles, angles[0] + 2 * math.pi))
    if np.abs(gaps - 2 * math.pi / 8).max() > math.radians(12):
        return Verdict(
            False, f"the circle is uneven: gaps {np.round(np.degrees(gaps)).tolist()} deg"
        )
    if traj.times[-1] <= traj.times[lined[0]]:
        return Verdict(False, "the circle did not come after the line")
    return Verdict(
        True,
        f"line along the south wall at t={traj.times[lined[0]]:.1f} s, then an even 3 m circle",
    )
