"""Oracle of C13: a robot came within 0.4 m of the runner (object 0), which then stayed where it was
caught, and the runner never reached the gate (region 1). Reads only the recorded trajectory."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict, missing_parts

CAUGHT = 0.4 + 0.02  # metres: the capture radius, with a tolerance for the frame spacing
STILL = 0.1  # metres the runner may still move after the frame where a robot first got that close

ROBOTS = range(3)
REGIONS = (1,)
OBJECTS = {0: "target"}


def _foreign(run: Run) -> str:
    """What this mission's world has that the run's world lacks ("" when nothing)."""
    return ", ".join(missing_parts(run, ROBOTS, REGIONS, OBJECTS)[:3])


def judge(run: Run) -> Verdict:
    missing = _foreign(run)
    if missing:
        return Verdict(False, f"not a run of this mission's world (it has no {missing})")
    times = run.trajectory.times
    gate = run.world.region(1)
    runner = run.object_path(0)
    reached = [k for k, p in enumerate(runner) if gate.contains(tuple(p))]
    if reached:
        return Verdict(False, f"the runner reached the gate at t = {times[reached[0]]:.1f} s")
    robots = np.stack([run.robot_path(i) for i in ROBOTS], axis=1)
    nearest = np.linalg.norm(robots - runner[:, None, :], axis=-1).min(axis=1)
    close = np.flatnonzero(nearest <= CAUGHT)
    if not len(close):
        return Verdict(
            False, f"no robot caught the runner (closest approach {nearest.min():.2f} m)"
        )
    k = int(close[0])
    moved = float(np.linalg.norm(runner[k:] - runner[k], axis=1).max())
    if moved > STILL:
        return Verdict(
            False, f"the runner moved {moved:.2f} m after t = {times[k]:.1f} s: it was not caught"
        )
    left = gate.distance(tuple(runner[-1]))
    return Verdict(True, f"runner caught at t = {times[k]:.1f} s, {left:.1f} m short of the gate")
