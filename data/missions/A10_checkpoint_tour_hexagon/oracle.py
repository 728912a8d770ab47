"""Oracle of A10: robot 0 entered checkpoints A, B and C (regions 0, 1, 2) in that order and then came
back to its start; at some moment robots 1-5 stood on the corners of the regular pentagon (1.5 m, a
corner north) around the beacon (region 3); after robot 0 was home, all six ended on the corners of
the regular hexagon of the same size, a corner north. Reads only the recorded trajectory."""

import math

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

TOL = 0.15
"""Allowed distance from a corner or from home (metres)."""


def _corners(c: np.ndarray, sides: int) -> np.ndarray:
    a = math.pi / 2 + np.arange(sides) * 2 * math.pi / sides
    return c + 1.5 * np.column_stack([np.cos(a), np.sin(a)])


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    if not {0, 1, 2, 3} <= {r.id for r in world.regions}:
        return Verdict(False, "the world lacks regions 0, 1, 2, 3")
    if sorted(traj.robot_ids) != [0, 1, 2, 3, 4, 5]:
        return Verdict(False, "the world does not have robots 0-5")
    path = run.robot_path(0)
    k = 0
    for region_id, name in ((0, "A"), (1, "B"), (2, "C")):
        region = world.region(region_id)
        hits = [
            j
            for j in range(k, len(path))
            if region.contains((float(path[j, 0]), float(path[j, 1])))
        ]
        if not hits:
            return Verdict(
                False, f"robot 0 did not reach checkpoint {name} (after the previous ones)"
            )
        k = hits[0]
    home = np.array(world.robot(0).position)
    back = np.flatnonzero(np.linalg.norm(path[k:] - home, axis=1) <= TOL)
    if not len(back):
        return Verdict(False, "robot 0 did not come home after checkpoint C")
    k_home = k + int(back[0])
    c = np.array(world.region(3).centroid)
    penta = _corners(c, 5)
    others = [run.robot_index(i) for i in (1, 2, 3, 4, 5)]
    d = np.linalg.norm(traj.robots[:, others, None, :] - penta[None, None], axis=-1)
    formed = np.flatnonzero(d.min(axis=1).max(axis=1) <= TOL)
    if not len(formed):
        return Verdict(
            False, "robots 1-5 never stood on the corners of the pentagon around the beacon"
        )
    hexa = _corners(c, 6)
    final = traj.robots[-1]
    err = np.linalg.norm(final[:, None, :] - hexa[None], axis=-1).min(axis=0)
    if err.max() > TOL:
        return Verdict(
            False, f"the final hexagon is incomplete: corner errors {np.round(err, 2).tolist()} m"
        )
    if traj.times[-1] <= traj.times[k_home]:
        return Verdict(False, "the hexagon did not come after robot 0 was home")
    return Verdict(
        True,
        f"tour A-B-C done, home at t={traj.times[k_home]:.1f} s; pentagon, then hexagon around the beacon",
    )
