"""Oracle of C02: at some moment every sheep was inside the fold (region 1); at the end robots 0-2
stand in a line about 0.5 m beyond the fold's left side, spread along it, robots 3-4 likewise beyond
its right side, and every sheep is still in the fold. Reads only the recorded trajectory."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict, missing_parts

STANDOFF = 0.5
TOL = 0.2

ROBOTS = range(5)
REGIONS = (1,)
OBJECTS = {i: "herdable" for i in range(9)}


def _foreign(run: Run) -> str:
    """What this mission's world has that the run's world lacks ("" when nothing)."""
    return ", ".join(missing_parts(run, ROBOTS, REGIONS, OBJECTS)[:3])


def _side_ok(ys: np.ndarray, ymin: float, ymax: float, n: int) -> bool:
    """n robots spread along a side: inside its extent, no two closer than half the even spacing."""
    ys = np.sort(ys)
    spacing = (ymax - ymin) / n
    inside = bool(((ys >= ymin - TOL) & (ys <= ymax + TOL)).all())
    return inside and bool((np.diff(ys) >= 0.5 * spacing).all())


def judge(run: Run) -> Verdict:
    missing = _foreign(run)
    if missing:
        return Verdict(False, f"not a run of this mission's world (it has no {missing})")
    world = run.world
    fold = world.region(1)
    xmin, ymin, xmax, ymax = fold.bounds
    rows = [k for k, o in enumerate(world.objects) if o.kind == "herdable"]
    objects = run.trajectory.objects[:, rows, :]
    penned = [all(fold.contains(tuple(p)) for p in frame) for frame in objects]
    if not any(penned):
        inside = max(sum(fold.contains(tuple(p)) for p in frame) for frame in objects)
        return Verdict(
            False, f"the sheep were never all in the fold (at best {inside} of {len(rows)})"
        )
    k_penned = penned.index(True)
    final = run.final_robots()
    left = np.array([final[i] for i in (0, 1, 2)])
    right = np.array([final[i] for i in (3, 4)])
    if np.abs(left[:, 0] - (xmin - STANDOFF)).max() > TOL:
        return Verdict(
            False,
            f"robots 0-2 end at x = {np.round(left[:, 0], 2).tolist()}, not {xmin - STANDOFF}",
        )
    if np.abs(right[:, 0] - (xmax + STANDOFF)).max() > TOL:
        return Verdict(
            False,
            f"robots 3-4 end at x = {np.round(right[:, 0], 2).tolist()}, not {xmax + STANDOFF}",
        )
    if not _side_ok(left[:, 1], ymin, ymax, 3):
        return Verdict(
            False,
            f"robots 0-2 are not spread along the left side (y = {np.round(left[:, 1], 2).tolist()})",
        )
    if not _side_ok(right[:, 1], ymin, ymax, 2):
        return Verdict(
            False,
            f"robots 3-4 are not spread along the right side (y = {np.round(right[:, 1], 2).tolist()})",
        )
    if run.trajectory.times[-1] - run.trajectory.times[k_penned] < 1.0:
        return Verdict(False, "the sides were not blocked after the sheep were penned")
    out = sum(not fold.contains(tuple(p)) for p in objects[-1])
    if out:
        return Verdict(False, f"{out} sheep left the fold while its sides were being blocked")
    return Verdict(
        True, "all nine sheep penned; robots 0-2 block the left side, 3-4 the right side"
    )
