"""Oracle of A08: the two robots that started nearest the door (region 0) each stood on a different
shelf (regions 1 and 2); the third robot stood at the door; then all three ended on an equilateral
triangle with 1 m sides centred on the workbench (region 3). Reads only the recorded trajectory."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

SIDE_TOL = 0.12
"""Allowed error on each side of the triangle (metres)."""
CENTRE_TOL = 0.15
"""Allowed distance from the triangle's centroid to the workbench centre (metres)."""


def _first_inside(run: Run, robot_id: int, region_id: int) -> int | None:
    region = run.world.region(region_id)
    for k, p in enumerate(run.robot_path(robot_id)):
        if region.contains((float(p[0]), float(p[1]))):
            return k
    return None


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    if not {0, 1, 2, 3} <= {r.id for r in world.regions}:
        return Verdict(False, "the world lacks regions 0, 1, 2, 3")
    if len(world.robots) != 3:
        return Verdict(False, "the world does not have three robots")
    door = np.array(world.region(0).centroid)
    by_distance = sorted(
        world.robots, key=lambda r: float(np.linalg.norm(np.array(r.position) - door))
    )
    near = [r.id for r in by_distance[:2]]
    rest = by_distance[2].id
    options = []
    for a, b in ((near[0], near[1]), (near[1], near[0])):
        ka, kb = _first_inside(run, a, 1), _first_inside(run, b, 2)
        if ka is not None and kb is not None:
            options.append(max(ka, kb))
    if not options:
        return Verdict(False, f"robots {near} (nearest the door) did not check one shelf each")
    k_door = _first_inside(run, rest, 0)
    if k_door is None:
        return Verdict(False, f"robot {rest} never went to the door")
    final = traj.robots[-1]
    sides = [float(np.linalg.norm(final[i] - final[j])) for i, j in ((0, 1), (1, 2), (0, 2))]
    if max(abs(s - 1.0) for s in sides) > SIDE_TOL:
        return Verdict(
            False, f"the final triangle's sides are {np.round(sides, 2).tolist()} m, not 1 m"
        )
    offset = float(np.linalg.norm(final.mean(axis=0) - np.array(world.region(3).centroid)))
    if offset > CENTRE_TOL:
        return Verdict(False, f"the triangle is centred {offset:.2f} m from the workbench")
    k_shelves = min(options)
    if traj.times[-1] <= traj.times[max(k_shelves, k_door)]:
        return Verdict(False, "the triangle did not come after the shelves and the door")
    return Verdict(
        True,
        f"shelves checked by robots {near}, robot {rest} at the door, then a 1 m triangle on the workbench",
    )
