"""Oracle of C01: no robot ever entered the lake. If some robot came within 1 m of the lake, every
sheep must end in the south pen (region 2); otherwise in the east pen (region 0). Reads only the
recorded trajectory (the trigger's own code is not trusted)."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict


def judge(run: Run) -> Verdict:
    world = run.world
    lake = world.region(1)
    radius = max(r.radius for r in world.robots)
    dist = np.array([[lake.distance(tuple(p)) for p in frame] for frame in run.trajectory.robots])
    if dist.min() < radius - 1e-6:
        return Verdict(False, "a robot entered the lake")
    came_close = bool((dist < 1.0).any())
    pen = world.region(2 if came_close else 0)
    sheep = [p for o, p in zip(world.objects, run.trajectory.objects[-1], strict=True) if o.kind == "herdable"]
    outside = sum(not pen.contains(tuple(p)) for p in sheep)
    which = "south pen (a robot came within 1 m of the lake)" if came_close else "east pen"
    if outside:
        return Verdict(False, f"{outside} of {len(sheep)} sheep are not in the {which}")
    return Verdict(True, f"all {len(sheep)} sheep in the {which}; nobody entered the lake")
