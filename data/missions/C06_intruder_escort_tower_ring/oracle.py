"""Oracle of C06: robots 0-3 stayed in the guard house (region 2) until the intruder (object 0)
entered the courtyard (region 1); after that all four stayed within 1.2 m of it for 15 s without a
break; robots 4-9 end evenly on a circle 1 m outside the tower (region 3, radius 2 m from its centre).
Reads only the recorded trajectory."""

import math

import numpy as np

from lan2cb.bench.oracle import Run, Verdict, missing_parts

NEAR = 1.2 + 0.1
SPELL = 15.0 - 0.5

ROBOTS = range(10)
REGIONS = (1, 2, 3)
OBJECTS = {0: "target"}


def _foreign(run: Run) -> str:
    """What this mission's world has that the run's world lacks ("" when nothing)."""
    return ", ".join(missing_parts(run, ROBOTS, REGIONS, OBJECTS)[:3])


def judge(run: Run) -> Verdict:
    missing = _foreign(run)
    if missing:
        return Verdict(False, f"not a run of this mission's world (it has no {missing})")
    world = run.world
    traj = run.trajectory
    courtyard, house, tower = world.region(1), world.region(2), world.region(3)
    intruder = run.object_path(0)
    k_in = next((k for k, p in enumerate(intruder) if courtyard.contains(tuple(p))), None)
    if k_in is None:
        return Verdict(False, "the intruder never entered the courtyard")
    guards = traj.robots[:, [run.robot_index(i) for i in (0, 1, 2, 3)], :]
    left = [k for k in range(k_in) if any(house.distance(tuple(p)) > 0.1 for p in guards[k])]
    if left:
        return Verdict(
            False,
            f"a guard left the guard house at t = {traj.times[left[0]]:.1f} s, before the intruder entered",
        )
    close = (np.linalg.norm(guards - intruder[:, None, :], axis=-1) <= NEAR).all(axis=1)
    best, start = 0.0, None
    for k in range(k_in, len(close)):
        if close[k]:
            start = k if start is None else start
            best = max(best, float(traj.times[k] - traj.times[start]))
        else:
            start = None
    if best < SPELL:
        return Verdict(False, f"the four guards escorted the intruder for at most {best:.1f} s")
    ring = traj.robots[-1, [run.robot_index(i) for i in (4, 5, 6, 7, 8, 9)], :]
    c = np.array(tower.centroid)
    radii = np.linalg.norm(ring - c, axis=1)
    expected = tower.circle.radius + 1.0
    if np.abs(radii - expected).max() > 0.15:
        return Verdict(
            False,
            f"robots 4-9 end {np.round(radii, 2).tolist()} m from the tower's centre, not {expected}",
        )
    angles = np.sort(np.arctan2(ring[:, 1] - c[1], ring[:, 0] - c[0]))
    gaps = np.diff(np.append(angles, angles[0] + 2 * math.pi))
    if gaps.max() > math.radians(80):
        return Verdict(
            False, f"the ring around the tower has a gap of {math.degrees(gaps.max()):.0f} degrees"
        )
    return Verdict(
        True,
        f"guards waited, then escorted the intruder for {best:.0f} s; six robots ring the tower",
    )
