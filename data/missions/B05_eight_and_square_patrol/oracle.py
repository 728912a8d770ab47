"""Oracle of B05: from the midpoint between the pillars, robot 0 flew two figure-eights made of a
1 m loop counter-clockwise round the west pillar and a 1 m loop clockwise round the east pillar
(its path stayed within 0.2 m of the two circles, it wound twice round each pillar in the stated
senses and ended back at the midpoint), at most 0.8 m/s; robot 1 walked the edge of the yard
clockwise from its south-west corner (within 0.2 m of the edge), three full laps, passing every
corner three times, at most 0.6 m/s. Speed tolerance 0.05 m/s. Reads only the recorded
trajectory."""

import math

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

WEST = np.array([2.5, 4.0])
EAST = np.array([4.5, 4.0])
MID = np.array([3.5, 4.0])
LOOP = 1.0
START_TOL = 0.12
PATH_TOL = 0.2
SPEED_TOL = 0.05


def _winding(path: np.ndarray, centre: np.ndarray) -> float:
    """Signed number of turns of ``path`` around ``centre`` (counter-clockwise positive)."""
    rel = path - centre
    angle = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
    return float(angle[-1] - angle[0]) / (2 * math.pi)


def _max_speed(path: np.ndarray, times: np.ndarray) -> float:
    if len(path) < 2:
        return 0.0
    return float((np.linalg.norm(np.diff(path, axis=0), axis=1) / np.diff(times)).max())


def _square_distance(p: np.ndarray, bounds: tuple[float, float, float, float]) -> np.ndarray:
    """Distance of points (K, 2) to the boundary of an axis-aligned rectangle."""
    xmin, ymin, xmax, ymax = bounds
    dx = np.maximum(np.maximum(xmin - p[:, 0], p[:, 0] - xmax), 0)
    dy = np.maximum(np.maximum(ymin - p[:, 1], p[:, 1] - ymax), 0)
    outside = np.hypot(dx, dy)
    inside = np.minimum.reduce([p[:, 0] - xmin, xmax - p[:, 0], p[:, 1] - ymin, ymax - p[:, 1]])
    return np.where((dx > 0) | (dy > 0), outside, inside)


def _eight(run: Run) -> str | None:
    times = run.trajectory.times
    path = run.robot_path(0)
    at_mid = np.flatnonzero(np.linalg.norm(path - MID, axis=1) <= START_TOL)
    if not len(at_mid):
        return "robot 0 never reached the midpoint between the pillars"
    p = path[at_mid[0] :]
    off = np.minimum(
        np.abs(np.linalg.norm(p - WEST, axis=1) - LOOP),
        np.abs(np.linalg.norm(p - EAST, axis=1) - LOOP),
    )
    if off.max() > PATH_TOL:
        return f"robot 0 strayed {off.max():.2f} m from the figure-eight's 1 m loops"
    west, east = _winding(p, WEST), _winding(p, EAST)
    if west < 1.8 or east > -1.8:
        return (
            f"robot 0 wound {west:+.1f} turns round the west pillar and {east:+.1f} round the "
            "east one (want +2 counter-clockwise and -2 clockwise)"
        )
    if np.linalg.norm(p[-1] - MID) > 0.2:
        return "robot 0 did not end its eights back at the midpoint"
    top = _max_speed(p, times[at_mid[0] :])
    if top > 0.8 + SPEED_TOL:
        return f"robot 0 flew its eights at {top:.2f} m/s, above 0.8 m/s"
    return None


def _square(run: Run) -> str | None:
    times = run.trajectory.times
    bounds = run.world.region(0).bounds
    xmin, ymin, xmax, ymax = bounds
    centre = np.array([(xmin + xmax) / 2, (ymin + ymax) / 2])
    path = run.robot_path(1)
    at_start = np.flatnonzero(np.linalg.norm(path - (xmin, ymin), axis=1) <= START_TOL)
    if not len(at_start):
        return "robot 1 never reached the yard's south-west corner"
    p = path[at_start[0] :]
    off = _square_distance(p, bounds)
    if off.max() > PATH_TOL:
        return f"robot 1 strayed {off.max():.2f} m from the yard's edge"
    turns = _winding(p, centre)
    if turns > -2.9:
        return f"robot 1 went {turns:+.2f} turns round the yard, not three clockwise laps (-3)"
    for corner in ((xmin, ymin), (xmin, ymax), (xmax, ymax), (xmax, ymin)):
        near = np.linalg.norm(p - corner, axis=1) <= 0.2
        visits = int(np.count_nonzero(near[1:] & ~near[:-1])) + int(near[0])
        if visits < 3:
            return f"robot 1 passed the corner {corner} {visits} times, not three"
    top = _max_speed(p, times[at_start[0] :])
    if top > 0.6 + SPEED_TOL:
        return f"robot 1 walked at {top:.2f} m/s, above 0.6 m/s"
    return None


def judge(run: Run) -> Verdict:
    if sorted(run.trajectory.robot_ids) != [0, 1]:
        return Verdict(False, "the run does not have exactly robots 0 and 1")
    for check in (_eight, _square):
        problem = check(run)
        if problem:
            return Verdict(False, problem)
    return Verdict(
        True,
        "robot 0 flew two figure-eights round the pillars, robot 1 walked three "
        "clockwise laps of the yard, both within their speed limits",
    )
