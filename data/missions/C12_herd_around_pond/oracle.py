"""Oracle of C12: no robot and no sheep ever entered the pond (region 1; a sheep enters it when its
disc overlaps the pond), and at the end every sheep (objects 0-9) is inside the east pen (region 0).
Reads only the recorded trajectory."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict, missing_parts

ROBOTS = range(3)
REGIONS = (0, 1)
OBJECTS = {i: "herdable" for i in range(10)}


def _foreign(run: Run) -> str:
    """What this mission's world has that the run's world lacks ("" when nothing)."""
    regions = {r.id: r for r in run.world.regions}
    missing = missing_parts(run, ROBOTS, REGIONS)
    if 1 in regions and not regions[1].forbidden:
        missing.append("forbidden region 1")
    missing += missing_parts(run, objects=OBJECTS)
    return ", ".join(missing[:3])


def judge(run: Run) -> Verdict:
    missing = _foreign(run)
    if missing:
        return Verdict(False, f"not a run of this mission's world (it has no {missing})")
    world = run.world
    traj = run.trajectory
    pen, pond = world.region(0), world.region(1)
    radius = max(r.radius for r in world.robots)
    if min(pond.distance(tuple(p)) for frame in traj.robots for p in frame) < radius - 1e-6:
        return Verdict(False, "a robot entered the pond")
    sheep = [k for k, o in enumerate(world.objects) if o.kind == "herdable"]
    radii = np.array([world.objects[k].radius for k in sheep])
    dist = np.array([[pond.distance(tuple(p)) for p in frame[sheep]] for frame in traj.objects])
    wet = dist < radii[None, :] - 1e-6
    if wet.any():
        frame, k = np.argwhere(wet)[0]
        return Verdict(
            False,
            f"sheep {world.objects[sheep[k]].id} entered the pond at t={traj.times[frame]:.1f} s "
            f"({int(wet.any(axis=0).sum())} of {len(sheep)} sheep entered it)",
        )
    outside = sum(not pen.contains(tuple(p)) for p in traj.objects[-1][sheep])
    if outside:
        return Verdict(False, f"{outside} of {len(sheep)} sheep are not in the east pen")
    return Verdict(
        True, f"all {len(sheep)} sheep in the east pen; no robot or sheep entered the pond"
    )
