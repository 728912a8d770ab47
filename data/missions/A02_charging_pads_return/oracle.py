"""Oracle of A02: robots 0 and 1 each stood on a different charging pad (regions 0 and 1), and after
both pads were reached each robot ended back on its own start position. Reads only the recorded
trajectory."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

HOME_TOL = 0.15
"""How close to its start a robot must end (metres)."""


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    if sorted(r.id for r in world.robots) != [0, 1]:
        return Verdict(False, "the world does not have robots 0 and 1 only")
    if not {0, 1} <= {r.id for r in world.regions}:
        return Verdict(False, "the world lacks regions 0, 1")
    pads = [world.region(0), world.region(1)]
    # first frame at which robot r stood on pad p (None if never)
    first: dict[tuple[int, int], int] = {}
    for r in (0, 1):
        path = run.robot_path(r)
        for p, pad in enumerate(pads):
            hits = [k for k, q in enumerate(path) if pad.contains((float(q[0]), float(q[1])))]
            if hits:
                first[(r, p)] = hits[0]
    options = []
    for a, b in (((0, 0), (1, 1)), ((0, 1), (1, 0))):
        if a in first and b in first:
            options.append(max(first[a], first[b]))
    if not options:
        on = sorted({p for (_, p) in first})
        return Verdict(False, f"the two robots did not stand on one pad each (pads reached: {on})")
    k_charged = min(options)
    for r in (0, 1):
        start = np.array(world.robot(r).position)
        end = run.robot_path(r)[-1]
        d = float(np.linalg.norm(end - start))
        if d > HOME_TOL:
            return Verdict(False, f"robot {r} ended {d:.2f} m from where it started")
    if traj.times[-1] <= traj.times[k_charged]:
        return Verdict(False, "the robots did not come back after charging")
    return Verdict(
        True,
        f"both pads reached by t={traj.times[k_charged]:.1f} s, both robots back at their starts",
    )
