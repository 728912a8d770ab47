"""Oracle of C03: robots 4-6 stood in a row at the gate (region 1) with 0.8 m between neighbours;
robots 0-3 saw at least 60% of the meadow (region 0; coverage recomputed from the trajectory with
each robot's sensing radius on 0.1 m cells, 2% tolerance); at the end all
seven robots are inside the base (region 2). Reads only the recorded trajectory."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict, missing_parts

ROBOTS = range(7)
REGIONS = (0, 1, 2)
OBJECTS = {}


def _foreign(run: Run) -> str:
    """What this mission's world has that the run's world lacks ("" when nothing)."""
    return ", ".join(missing_parts(run, ROBOTS, REGIONS, OBJECTS)[:3])


def region_cells(region, cell: float = 0.1) -> np.ndarray:
    """Centres (K, 2) of the square cells of side ``cell`` whose centres lie in ``region``."""
    xmin, ymin, xmax, ymax = region.bounds
    xs = xmin + (np.arange(int(np.ceil((xmax - xmin) / cell))) + 0.5) * cell
    ys = ymin + (np.arange(int(np.ceil((ymax - ymin) / cell))) + 0.5) * cell
    grid = np.array([(x, y) for x in xs for y in ys])
    return grid[[region.contains((float(x), float(y))) for x, y in grid]]


def coverage_curve(cells: np.ndarray, paths: np.ndarray, radius: float) -> np.ndarray:
    """Fraction of ``cells`` seen by frame k (paths: (T, N, 2)), for every k."""
    seen = np.zeros(len(cells), dtype=bool)
    curve = np.zeros(len(paths))
    for k, frame in enumerate(paths):
        d2 = ((cells[:, None, :] - frame[None, :, :]) ** 2).sum(axis=-1)
        seen |= (d2 <= radius**2).any(axis=1)
        curve[k] = seen.mean()
    return curve


def _row_ok(points: np.ndarray) -> bool:
    d = sorted(float(np.linalg.norm(points[i] - points[j])) for i, j in ((0, 1), (0, 2), (1, 2)))
    return abs(d[0] - 0.8) < 0.15 and abs(d[1] - 0.8) < 0.15 and abs(d[2] - 1.6) < 0.2


def judge(run: Run) -> Verdict:
    missing = _foreign(run)
    if missing:
        return Verdict(False, f"not a run of this mission's world (it has no {missing})")
    world = run.world
    traj = run.trajectory
    gate, base = world.region(1), world.region(2)
    guards = traj.robots[:, [run.robot_index(i) for i in (4, 5, 6)], :]
    row_frames = [
        k for k, f in enumerate(guards) if all(gate.contains(tuple(p)) for p in f) and _row_ok(f)
    ]
    if not row_frames:
        return Verdict(False, "robots 4-6 never stood in a row 0.8 m apart at the gate")
    sweepers = traj.robots[:, [run.robot_index(i) for i in (0, 1, 2, 3)], :]
    radius = min(world.robot(i).sensing_radius for i in (0, 1, 2, 3))
    curve = coverage_curve(region_cells(world.region(0)), sweepers[::2], radius)
    if curve[-1] < 0.58:
        return Verdict(False, f"robots 0-3 saw only {curve[-1]:.0%} of the meadow")
    final = traj.robots[-1]
    outside = [
        rid for rid, p in zip(traj.robot_ids, final, strict=True) if not base.contains(tuple(p))
    ]
    if outside:
        return Verdict(False, f"robots {outside} are not back inside the base")
    return Verdict(
        True, f"guards in a row at the gate, {curve[-1]:.0%} of the meadow seen, all seven home"
    )
