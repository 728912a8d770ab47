"""Oracle of B08: the robots are ranked by their starting x. At some moment the five furthest west
occupied the L (2 m upright at x = 5 from y = 8 to 10, foot to x = 7), the next five the T (top bar
y = 10 from x = 11 to 13, stem down x = 12) and the next five the V (arms from (17, 10) and (19, 10)
to (18, 8), a robot halfway along each), one metre between robots along the strokes. After that,
the robot furthest east drew the zigzag: its 21 corners (x = 17, 16.5, ..., 7; y alternately 6.9
and 6.1, upper first) visited in order, the path between the first and the last corner within
0.15 m of the zigzag, at most 0.7 m/s (+ 0.05); the letters still stand at the end.
Reads only the recorded trajectory."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

LETTERS = {
    "L": [(5.0, 8.0), (5.0, 9.0), (5.0, 10.0), (6.0, 8.0), (7.0, 8.0)],
    "T": [(11.0, 10.0), (12.0, 10.0), (13.0, 10.0), (12.0, 9.0), (12.0, 8.0)],
    "V": [(17.0, 10.0), (17.5, 9.0), (18.0, 8.0), (18.5, 9.0), (19.0, 10.0)],
}
CORNERS = np.array([(17.0 - 0.5 * k, 6.9 if k % 2 == 0 else 6.1) for k in range(21)])
SLOT_TOL = 0.15
CORNER_TOL = 0.15
PATH_TOL = 0.15
SPEED_LIMIT = 0.7
SPEED_TOL = 0.05


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of points (K, 2) to the segment a-b."""
    ab = b - a
    t = np.clip(((p - a) @ ab) / float(ab @ ab), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    if len(world.robots) != 16:
        return Verdict(False, f"the run has {len(world.robots)} robots, not sixteen")
    by_x = [r.id for r in sorted(world.robots, key=lambda r: r.position[0])]
    groups = {"L": by_x[0:5], "T": by_x[5:10], "V": by_x[10:15]}
    writer = by_x[15]
    formed = np.ones(len(traj.times), dtype=bool)
    for name, slots in LETTERS.items():
        cols = [run.robot_index(i) for i in groups[name]]
        d = np.linalg.norm(
            traj.robots[:, cols, None, :] - np.array(slots)[None, None, :, :], axis=-1
        )
        ok = d.min(axis=1).max(axis=1) <= SLOT_TOL
        if not ok.any():
            return Verdict(False, f"robots {sorted(groups[name])} never formed the letter {name}")
        formed &= ok
    if not formed.any():
        return Verdict(False, "the three letters never stood at the same time")
    k0 = int(np.flatnonzero(formed)[0])
    if not formed[-1]:
        return Verdict(False, "the letters did not stay in place until the end")
    path = run.robot_path(writer)[k0:]
    times = traj.times[k0:]
    hits = []
    k = 0
    for c in CORNERS:
        near = np.flatnonzero(np.linalg.norm(path[k:] - c, axis=1) <= CORNER_TOL)
        if not len(near):
            return Verdict(
                False,
                f"robot {writer} (furthest east) did not pass the zigzag corner "
                f"({c[0]:g}, {c[1]:g}) in order after the letters stood",
            )
        k += int(near[0])
        hits.append(k)
    seg = path[hits[0] : hits[-1] + 1]
    off = np.min([_segment_distance(seg, CORNERS[i], CORNERS[i + 1]) for i in range(20)], axis=0)
    if off.max() > PATH_TOL:
        return Verdict(
            False,
            f"robot {writer}'s zigzag strays {off.max():.2f} m from the line between its corners",
        )
    speed = np.linalg.norm(np.diff(seg, axis=0), axis=1) / np.diff(times[hits[0] : hits[-1] + 1])
    if speed.max() > SPEED_LIMIT + SPEED_TOL:
        return Verdict(
            False, f"robot {writer} drew the zigzag at {speed.max():.2f} m/s, above 0.7 m/s"
        )
    return Verdict(
        True,
        f"L, T and V stood by the right robots; robot {writer} underlined them with "
        f"the 21-corner zigzag at <= {speed.max():.2f} m/s",
    )
