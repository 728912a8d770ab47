"""Oracle of A01: robots 0-2 each reached a different one of regions 0-2; robots 3-5 were together
inside region 3 at some moment; at the end all six stand evenly around region 3, 0.5 m outside it.
Reads only the recorded trajectory."""

import math

import numpy as np

from lan2cb.bench.oracle import Run, Verdict


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    left = [run.robot_index(i) for i in (0, 1, 2)]
    right = [run.robot_index(i) for i in (3, 4, 5)]
    reached = []
    for r in (0, 1, 2):
        c = np.array(world.region(r).centroid)
        d = np.linalg.norm(traj.robots[:, left, :] - c, axis=-1).min(axis=0)
        if d.min() > 0.25:
            return Verdict(False, f"none of robots 0-2 reached region {r} (closest {d.min():.2f} m)")
        reached.append(int(np.argmin(d)))
    if len(set(reached)) != 3:
        return Verdict(False, "robots 0-2 did not visit one region each")
    yard = world.region(3)
    together = any(all(yard.contains(tuple(p)) for p in frame[right]) for frame in traj.robots)
    if not together:
        return Verdict(False, "robots 3-5 were never all inside region 3 at once")
    c = np.array(yard.centroid)
    final = traj.robots[-1]
    radii = np.linalg.norm(final - c, axis=1)
    expected = yard.circle.radius + 0.5 if yard.circle else None
    if expected is None or np.abs(radii - expected).max() > 0.2:
        return Verdict(False, f"final distances to region 3's centre {np.round(radii, 2).tolist()}, expected {expected}")
    angles = np.sort(np.arctan2(final[:, 1] - c[1], final[:, 0] - c[0]))
    gaps = np.diff(np.append(angles, angles[0] + 2 * math.pi))
    if gaps.max() > math.radians(80):
        return Verdict(False, f"the ring has a gap of {math.degrees(gaps.max()):.0f} degrees")
    return Verdict(True, "regions 0-2 visited, 3-5 gathered in region 3, six robots evenly around region 3")
