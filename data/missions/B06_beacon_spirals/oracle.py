"""Oracle of B06: every one of the six beacons got its own robot, which reached the point 1.2 m due
east of it and from there flew an inward spiral: counter-clockwise, about two full turns, its
distance to the beacon shrinking evenly with the angle turned (within 0.25 m of 1.2 m x (1 -
turned / two turns)), ending on the beacon (within 6 cm), at no more than 0.5 m/s (+ 0.05; the
first 0.3 s after the start point are allowed for braking). Nobody entered the pit. Reads only the
recorded trajectory."""

import math

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

OUTER = 1.2
TURNS = 2.0
START_TOL = 0.12
END_TOL = 0.06
SHAPE_TOL = 0.25
SPEED_LIMIT = 0.5
SPEED_TOL = 0.05
BRAKE_S = 0.3


def _spiral(path: np.ndarray, times: np.ndarray, beacon: np.ndarray) -> tuple[bool, str]:
    """Whether one robot's path holds the spiral around ``beacon``, and why not."""
    start = beacon + np.array([OUTER, 0.0])
    at_start = np.flatnonzero(np.linalg.norm(path - start, axis=1) <= START_TOL)
    if not len(at_start):
        return False, "never at the spiral's start"
    k0 = int(at_start[0])
    at_end = np.flatnonzero(np.linalg.norm(path[k0:] - beacon, axis=1) <= END_TOL)
    if not len(at_end):
        return False, "never ended on the beacon after the start point"
    k1 = k0 + int(at_end[0])
    rel = path[k0 : k1 + 1] - beacon
    radius = np.linalg.norm(rel, axis=1)
    angle = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
    turned = angle - angle[0]
    turns = float(turned[-1]) / (2 * math.pi)
    if turns < TURNS - 0.2:
        return False, f"turned {turns:+.2f} times (want two counter-clockwise turns)"
    if turned.min() < -0.3:
        return False, "turned clockwise"
    expected = np.clip(OUTER * (1 - turned / (2 * math.pi * TURNS)), 0.0, OUTER)
    err = float(np.abs(radius - expected).max())
    if err > SHAPE_TOL:
        return False, f"not an evenly shrinking spiral (off by {err:.2f} m)"
    t = times[k0 : k1 + 1]
    speed = np.linalg.norm(np.diff(path[k0 : k1 + 1], axis=0), axis=1) / np.diff(t)
    speed = speed[t[1:] >= t[0] + BRAKE_S]
    if len(speed) and speed.max() > SPEED_LIMIT + SPEED_TOL:
        return False, f"spiralled at {speed.max():.2f} m/s, above 0.5 m/s"
    return True, f"{turns:.1f} turns"


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    beacons = [o for o in world.objects if o.kind == "static"]
    if len(beacons) != 6:
        return Verdict(False, f"the world has {len(beacons)} beacons, not six")
    pit = [r for r in world.regions if r.forbidden]
    radius = max(r.radius for r in world.robots)
    for region in pit:
        closest = min(region.distance(tuple(p)) for frame in traj.robots[::5] for p in frame)
        if closest < radius - 1e-6:
            return Verdict(False, f"a robot entered the {region.name or 'forbidden region'}")
    used: dict[int, int] = {}
    for beacon in beacons:
        b = np.array(beacon.position)
        reasons = []
        for rid in traj.robot_ids:
            ok, why = _spiral(run.robot_path(rid), traj.times, b)
            if ok and rid not in used.values():
                used[beacon.id] = rid
                break
            reasons.append(f"robot {rid}: {why}")
        if beacon.id not in used:
            near = [r for r in reasons if "never at the spiral's start" not in r]
            detail = "; ".join(near) if near else "no robot reached the point 1.2 m east of it"
            return Verdict(
                False,
                f"beacon {beacon.id} at {tuple(beacon.position)} was not spiralled onto ({detail})",
            )
    pairs = ", ".join(f"{rid}->{bid}" for bid, rid in sorted(used.items()))
    return Verdict(True, f"six inward spirals, one robot per beacon ({pairs}), pit avoided")
