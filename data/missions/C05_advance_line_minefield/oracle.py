"""Oracle of C05: nobody entered the minefield (region 0). If some robot came closer than 0.8 m to
it, all six robots must have gathered inside the rally point (region 1) afterwards; otherwise the
line must have reached x = 17. In both cases the six robots end evenly on a circle of radius 1.2 m
around the beacon (region 2). Reads only the recorded trajectory."""

import math

import numpy as np

from lan2cb.bench.oracle import Run, Verdict, missing_parts

ROBOTS = range(6)
REGIONS = (0, 1, 2)
OBJECTS = {}


def _foreign(run: Run) -> str:
    """What this mission's world has that the run's world lacks ("" when nothing)."""
    return ", ".join(missing_parts(run, ROBOTS, REGIONS, OBJECTS)[:3])


def judge(run: Run) -> Verdict:
    missing = _foreign(run)
    if missing:
        return Verdict(False, f"not a run of this mission's world (it has no {missing})")
    world = run.world
    traj = run.trajectory
    field, rally, beacon = world.region(0), world.region(1), world.region(2)
    radius = max(r.radius for r in world.robots)
    dist = np.array([[field.distance(tuple(p)) for p in frame] for frame in traj.robots])
    if dist.min() < radius - 1e-6:
        return Verdict(False, "a robot entered the minefield")
    close = np.flatnonzero((dist < 0.8).any(axis=1))
    if len(close):
        after = traj.robots[close[0] :]
        if not any(all(rally.contains(tuple(p)) for p in frame) for frame in after):
            return Verdict(
                False,
                "a robot came within 0.8 m of the minefield but the team never gathered at the rally point",
            )
        how = "advance called off at the minefield, gathered at the rally point"
    else:
        in_line = [
            bool(
                (np.abs(f[:, 0] - 17.0) <= 0.25).all()
                and (np.abs(np.diff(np.sort(f[:, 1])) - 1.5) <= 0.25).all()
            )
            for f in traj.robots
        ]
        if not any(in_line):
            return Verdict(
                False, "the line never reached x = 17 (and nobody came near the minefield)"
            )
        how = "line reached x = 17"
    c = np.array(beacon.centroid)
    final = traj.robots[-1]
    radii = np.linalg.norm(final - c, axis=1)
    if np.abs(radii - 1.2).max() > 0.15:
        return Verdict(
            False, f"final distances to the beacon {np.round(radii, 2).tolist()}, expected 1.2"
        )
    angles = np.sort(np.arctan2(final[:, 1] - c[1], final[:, 0] - c[0]))
    gaps = np.diff(np.append(angles, angles[0] + 2 * math.pi))
    if gaps.max() > math.radians(80):
        return Verdict(False, f"the circle has a gap of {math.degrees(gaps.max()):.0f} degrees")
    return Verdict(
        True, f"{how}; six robots evenly around the beacon; nobody entered the minefield"
    )
