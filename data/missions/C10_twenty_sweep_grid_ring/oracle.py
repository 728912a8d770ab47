"""Oracle of C10: robots 0-9 saw at least 60% of the west field (region 0; coverage recomputed from
the trajectory on 0.1 m cells with the robots' sensing radius, 2% tolerance); robots 10-19 at some
moment occupied the ten points of a 5 x 2 grid with 1 m spacing centred on the hangar apron (region
1); nobody entered the flower bed (region 3); at the end all twenty robots stand evenly on a circle
of radius 4 m around the monument (region 2). Reads only the recorded trajectory."""

import math

import numpy as np

from lan2cb.bench.oracle import Run, Verdict, missing_parts

ROBOTS = range(20)
REGIONS = (0, 1, 2, 3)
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


def coverage(cells: np.ndarray, paths: np.ndarray, radius: float) -> float:
    """Fraction of ``cells`` within ``radius`` of some robot in some frame (paths: (T, N, 2))."""
    seen = np.zeros(len(cells), dtype=bool)
    for frame in paths:
        d2 = ((cells[:, None, :] - frame[None, :, :]) ** 2).sum(axis=-1)
        seen |= (d2 <= radius**2).any(axis=1)
    return float(seen.mean())


def judge(run: Run) -> Verdict:
    missing = _foreign(run)
    if missing:
        return Verdict(False, f"not a run of this mission's world (it has no {missing})")
    world = run.world
    traj = run.trajectory
    field, apron, monument, bed = (world.region(i) for i in (0, 1, 2, 3))
    radius = max(r.radius for r in world.robots)
    if min(bed.distance(tuple(p)) for frame in traj.robots[::2] for p in frame) < radius - 1e-6:
        return Verdict(False, "a robot entered the flower bed")
    west = traj.robots[::2, [run.robot_index(i) for i in range(10)], :]
    seen = coverage(
        region_cells(field), west, min(world.robot(i).sensing_radius for i in range(10))
    )
    if seen < 0.58:
        return Verdict(False, f"the west team saw only {seen:.0%} of the west field")
    cx, cy = apron.centroid
    grid = np.array([(cx + i - 2.0, cy + j - 0.5) for j in range(2) for i in range(5)])
    east = traj.robots[:, [run.robot_index(i) for i in range(10, 20)], :]
    gaps = (
        np.linalg.norm(east[:, :, None, :] - grid[None, None, :, :], axis=-1)
        .min(axis=1)
        .max(axis=1)
    )
    if gaps.min() > 0.2:
        return Verdict(
            False,
            f"the east team never stood in two rows of five on the apron (worst point {gaps.min():.2f} m off)",
        )
    c = np.array(monument.centroid)
    final = traj.robots[-1]
    radii = np.linalg.norm(final - c, axis=1)
    if np.abs(radii - 4.0).max() > 0.15:
        return Verdict(
            False,
            f"final distances to the monument's centre range {radii.min():.2f}-{radii.max():.2f} m, not 4 m",
        )
    angles = np.sort(np.arctan2(final[:, 1] - c[1], final[:, 0] - c[0]))
    gap = np.diff(np.append(angles, angles[0] + 2 * math.pi)).max()
    if gap > math.radians(30):
        return Verdict(False, f"the circle has a gap of {math.degrees(gap):.0f} degrees")
    return Verdict(
        True,
        f"west field {seen:.0%} seen, east team lined up on the apron, twenty robots circle the monument",
    )
