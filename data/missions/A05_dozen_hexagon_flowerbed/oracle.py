"""Oracle of A05: no robot ever touched the flower bed (region 1, forbidden); at some moment the
twelve robots occupied the six corners and six edge midpoints of the regular hexagon of radius 2.5 m
around the plaza (region 0) with a corner due east; at the end they stand on one north-south line
through the plaza's centre, 0.6 m apart, centred on it. Reads only the recorded trajectory."""

import math

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

TOL = 0.15
"""Allowed position error of a formation point (metres)."""


def _hexagon(c: np.ndarray) -> np.ndarray:
    corners = np.array(
        [c + 2.5 * np.array([math.cos(a), math.sin(a)]) for a in np.arange(6) * math.pi / 3]
    )
    mids = (corners + np.roll(corners, -1, axis=0)) / 2
    return np.vstack([corners, mids])


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    if not {0, 1} <= {r.id for r in world.regions}:
        return Verdict(False, "the world lacks regions 0, 1")
    if traj.robots.shape[1] != 12:
        return Verdict(False, "the world does not have twelve robots")
    bed = world.region(1)
    radius = min(r.radius for r in world.robots)
    for k in range(0, len(traj.times), 2):
        for i, p in enumerate(traj.robots[k]):
            if bed.distance((float(p[0]), float(p[1]))) < radius - 0.01:
                return Verdict(
                    False,
                    f"robot {traj.robot_ids[i]} stepped on the flower bed at t={traj.times[k]:.1f} s",
                )
    c = np.array(world.region(0).centroid)
    slots = _hexagon(c)
    d = np.linalg.norm(traj.robots[:, :, None, :] - slots[None, None, :, :], axis=-1)
    formed = np.flatnonzero(d.min(axis=1).max(axis=1) <= TOL)
    if not len(formed):
        return Verdict(
            False,
            "the hexagon (corners 2.5 m out, one due east, robots on corners and edge midpoints) never stood",
        )
    final = traj.robots[-1]
    if np.abs(final[:, 0] - c[0]).max() > TOL:
        return Verdict(False, f"the final line is not north-south through x = {c[0]:g}")
    ys = np.sort(final[:, 1])
    gaps = np.diff(ys)
    if np.abs(gaps - 0.6).max() > 0.1:
        return Verdict(
            False,
            f"neighbours in the final line are {np.round(gaps, 2).tolist()} m apart, not 0.6 m",
        )
    if abs(ys.mean() - c[1]) > 0.2:
        return Verdict(False, f"the final line is centred at y = {ys.mean():.2f}, not on the plaza")
    return Verdict(
        True,
        f"hexagon at t={traj.times[formed[0]]:.1f} s, then a north-south line 0.6 m apart; flower bed untouched",
    )
