"""Oracle of C08: no robot entered the pond (region 2); the white sheep (0-5) were all in the
north-east pen (region 0) before any robot went near the orange flock (closer than 3 m to an orange
sheep); at the end every white sheep is in region 0 and every orange sheep (6-12) in the south-west
pen (region 1). Reads only the recorded trajectory."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict, missing_parts

ROBOTS = range(3)
REGIONS = (0, 1, 2)
OBJECTS = {i: "herdable" for i in range(13)}


def _foreign(run: Run) -> str:
    """What this mission's world has that the run's world lacks ("" when nothing)."""
    return ", ".join(missing_parts(run, ROBOTS, REGIONS, OBJECTS)[:3])


def judge(run: Run) -> Verdict:
    missing = _foreign(run)
    if missing:
        return Verdict(False, f"not a run of this mission's world (it has no {missing})")
    world = run.world
    traj = run.trajectory
    north, south, pond = world.region(0), world.region(1), world.region(2)
    radius = max(r.radius for r in world.robots)
    if min(pond.distance(tuple(p)) for frame in traj.robots for p in frame) < radius - 1e-6:
        return Verdict(False, "a robot entered the pond")
    white = [k for k, o in enumerate(world.objects) if o.kind == "herdable" and o.color == "white"]
    orange = [
        k for k, o in enumerate(world.objects) if o.kind == "herdable" and o.color == "orange"
    ]
    if len(white) != 6 or len(orange) != 7:
        return Verdict(
            False, f"the world has {len(white)} white and {len(orange)} orange sheep, not 6 and 7"
        )
    w_in = np.array([all(north.contains(tuple(p)) for p in frame[white]) for frame in traj.objects])
    if not w_in.any():
        best = max(sum(north.contains(tuple(p)) for p in frame[white]) for frame in traj.objects)
        return Verdict(
            False,
            f"the white sheep were never all in the north-east pen (at best {best} of {len(white)})",
        )
    k_white = int(np.argmax(w_in))
    near = np.linalg.norm(
        traj.robots[: k_white + 1, :, None, :] - traj.objects[: k_white + 1, None, orange, :],
        axis=-1,
    )
    if near.size and near.min() < 3.0:
        return Verdict(
            False, "the robots went for the orange flock before the white sheep were penned"
        )
    final = traj.objects[-1]
    w_out = sum(not north.contains(tuple(p)) for p in final[white])
    o_out = sum(not south.contains(tuple(p)) for p in final[orange])
    if w_out or o_out:
        return Verdict(
            False,
            f"at the end {w_out} white sheep are out of the north-east pen and {o_out} orange sheep out of the south-west pen",
        )
    return Verdict(
        True, "white sheep penned first in the north-east, then the orange ones in the south-west"
    )
