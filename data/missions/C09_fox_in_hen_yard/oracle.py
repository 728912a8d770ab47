"""Oracle of C09: until the fox (object 0) entered the hen yard (region 0), robot 0 patrolled the
north fence (y = 5.3, 1 <= x <= 7) and robot 1 the west fence (x = 0.6, 2 <= y <= 5.2), each moving
along it; after that both stayed within 1 m of the fox for 10 s without a break; at the end both are
in the kennel (region 2). Reads only the recorded trajectory."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict, missing_parts

NEAR = 1.0 + 0.1
SPELL = 10.0 - 0.5
TOL = 0.25

ROBOTS = range(2)
REGIONS = (0, 2)
OBJECTS = {0: "target"}


def _foreign(run: Run) -> str:
    """What this mission's world has that the run's world lacks ("" when nothing)."""
    return ", ".join(missing_parts(run, ROBOTS, REGIONS, OBJECTS)[:3])


def _travelled(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0


def judge(run: Run) -> Verdict:
    missing = _foreign(run)
    if missing:
        return Verdict(False, f"not a run of this mission's world (it has no {missing})")
    traj = run.trajectory
    yard, kennel = run.world.region(0), run.world.region(2)
    fox = run.object_path(0)
    k_in = next((k for k, p in enumerate(fox) if yard.contains(tuple(p))), None)
    if k_in is None:
        return Verdict(False, "the fox never got into the hen yard")
    p0, p1 = run.robot_path(0)[: k_in + 1], run.robot_path(1)[: k_in + 1]
    on_north = (np.abs(p0[:, 1] - 5.3) <= TOL) & (p0[:, 0] >= 1.0 - TOL) & (p0[:, 0] <= 7.0 + TOL)
    on_west = (np.abs(p1[:, 0] - 0.6) <= TOL) & (p1[:, 1] >= 2.0 - TOL) & (p1[:, 1] <= 5.2 + TOL)
    if not on_north.all() or _travelled(p0) < 3.0:
        return Verdict(False, "robot 0 did not patrol the north fence before the fox came")
    if not on_west.all() or _travelled(p1) < 3.0:
        return Verdict(False, "robot 1 did not patrol the west fence before the fox came")
    d = np.maximum(
        np.linalg.norm(run.robot_path(0) - fox, axis=1),
        np.linalg.norm(run.robot_path(1) - fox, axis=1),
    )
    best, start, k_end = 0.0, None, None
    for k in range(k_in, len(d)):
        if d[k] <= NEAR:
            start = k if start is None else start
            if traj.times[k] - traj.times[start] > best:
                best, k_end = float(traj.times[k] - traj.times[start]), k
        else:
            start = None
    if best < SPELL:
        return Verdict(False, f"the robots kept within 1 m of the fox for at most {best:.1f} s")
    final = run.final_robots()
    if not (kennel.contains(final[0]) and kennel.contains(final[1])):
        return Verdict(False, "the robots did not go back to the kennel")
    if k_end is not None and k_end >= len(d) - 1:
        return Verdict(False, "the robots never left the fox to go back to the kennel")
    return Verdict(True, f"fences patrolled, fox chased for {best:.0f} s, both back in the kennel")
