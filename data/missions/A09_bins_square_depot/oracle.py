"""Oracle of A09: the four robots that started furthest left each stood on a different bin
(regions 0-3); at some moment the other twelve stood evenly along the axis-aligned square, 4 m on a
side, centred on the well (region 4), with a robot on every corner; at the end all sixteen are inside
the depot (region 5). Reads only the recorded trajectory."""

from itertools import permutations

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

HALF = 2.0
"""Half the side of the square (metres)."""
TOL = 0.15
"""Allowed distance from the square's edge or a corner (metres)."""


def _first_inside(run: Run, robot_id: int, region_id: int) -> int | None:
    region = run.world.region(region_id)
    for k, p in enumerate(run.robot_path(robot_id)):
        if region.contains((float(p[0]), float(p[1]))):
            return k
    return None


def _square_ok(rel: np.ndarray) -> bool:
    """rel: positions relative to the square's centre. On the edge, every corner taken, evenly spread."""
    ax, ay = np.abs(rel[:, 0]), np.abs(rel[:, 1])
    if np.abs(np.maximum(ax, ay) - HALF).max() > TOL:
        return False
    corners = HALF * np.array([(1, 1), (-1, 1), (-1, -1), (1, -1)], dtype=float)
    if np.linalg.norm(rel[:, None, :] - corners[None], axis=-1).min(axis=0).max() > TOL + 0.05:
        return False
    arc = []
    for x, y in rel:
        if abs(y) >= abs(x):
            arc.append(x + HALF if y < 0 else 4 * HALF + (HALF - x))
        else:
            arc.append(2 * HALF + (y + HALF) if x > 0 else 6 * HALF + (HALF - y))
    arc = np.sort(np.array(arc) % (8 * HALF))
    gaps = np.diff(np.append(arc, arc[0] + 8 * HALF))
    ideal = 8 * HALF / len(rel)
    return bool(np.abs(gaps - ideal).max() <= 0.3 * ideal)


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    if not {0, 1, 2, 3, 4, 5} <= {r.id for r in world.regions}:
        return Verdict(False, "the world lacks regions 0, 1, 2, 3, 4, 5")
    if len(world.robots) != 16:
        return Verdict(False, "the world does not have sixteen robots")
    by_x = sorted(world.robots, key=lambda r: r.position[0])
    left = [r.id for r in by_x[:4]]
    rest = [r.id for r in by_x[4:]]
    first = {(r, b): _first_inside(run, r, b) for r in left for b in range(4)}
    done = None
    for perm in permutations(range(4)):
        frames = [first[(r, b)] for r, b in zip(left, perm, strict=True)]
        if all(f is not None for f in frames):
            done = max(frames) if done is None else min(done, max(frames))
    if done is None:
        return Verdict(False, f"the left robots {left} did not visit one bin each")
    c = np.array(world.region(4).centroid)
    idx = [run.robot_index(r) for r in rest]
    squares = [k for k in range(len(traj.times)) if _square_ok(traj.robots[k, idx, :] - c)]
    if not squares:
        return Verdict(
            False, "the other twelve never stood evenly on the 4 m square around the well"
        )
    depot = world.region(5)
    final = traj.robots[-1]
    outside = [
        traj.robot_ids[i]
        for i, p in enumerate(final)
        if not depot.contains((float(p[0]), float(p[1])))
    ]
    if outside:
        return Verdict(False, f"robots {outside} are not in the depot (region 5) at the end")
    if traj.times[-1] <= traj.times[max(done, squares[0])]:
        return Verdict(False, "the gathering did not come after the bins and the square")
    return Verdict(
        True,
        f"bins visited by {left}, square stood at t={traj.times[squares[0]]:.1f} s, all sixteen at the depot",
    )
