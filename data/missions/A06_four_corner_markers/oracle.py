"""Oracle of A06: each corner marker (regions 0-3) was reached by a different robot; after the last
marker was reached, the four robots ended on the corners of the axis-aligned square with 1.2 m sides
centred on region 4. Reads only the recorded trajectory."""

from itertools import permutations

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

TOL = 0.15
"""Allowed distance from a square corner (metres)."""


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    if not {0, 1, 2, 3, 4} <= {r.id for r in world.regions}:
        return Verdict(False, "the world lacks regions 0, 1, 2, 3, 4")
    ids = list(traj.robot_ids)
    if len(ids) != 4:
        return Verdict(False, "the world does not have four robots")
    # first[r][m]: first frame at which robot r stood on marker m (None if never)
    first = []
    for i in range(4):
        row = []
        for m in range(4):
            marker = world.region(m)
            hits = [
                k
                for k, p in enumerate(traj.robots[:, i, :])
                if marker.contains((float(p[0]), float(p[1])))
            ]
            row.append(hits[0] if hits else None)
        first.append(row)
    best = None
    for perm in permutations(range(4)):
        frames = [first[i][perm[i]] for i in range(4)]
        if all(f is not None for f in frames):
            done = max(frames)
            best = done if best is None else min(best, done)
    if best is None:
        reached = [m for m in range(4) if any(first[i][m] is not None for i in range(4))]
        return Verdict(
            False,
            f"the four markers were not reached by four different robots (reached: {reached})",
        )
    c = np.array(world.region(4).centroid)
    corners = c + 0.6 * np.array([(1, 1), (-1, 1), (-1, -1), (1, -1)], dtype=float)
    final = traj.robots[-1]
    d = np.linalg.norm(final[:, None, :] - corners[None, :, :], axis=-1)
    if d.min(axis=0).max() > TOL:
        return Verdict(
            False,
            f"the final square is incomplete: corner errors {np.round(d.min(axis=0), 2).tolist()} m",
        )
    if traj.times[-1] <= traj.times[best]:
        return Verdict(False, "the square did not come after the markers")
    return Verdict(
        True, f"all markers reached by t={traj.times[best]:.1f} s, then a 1.2 m square on region 4"
    )
