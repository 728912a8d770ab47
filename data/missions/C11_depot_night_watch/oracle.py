"""Oracle of C11: at the end robots 0-49 stand on the 50 points of a 10 x 5 grid, 1 m apart,
centred on the car park (region 0); robots 50-99 on two rows of 25, 1 m apart, centred on the
loading dock (region 1); robots 100-149 on the 50 points x = 1, y = 8, 8.5, ..., 32.5 (one robot on
each point of each formation); robots 150-199 stayed in the barracks (region 2) without moving until
the intruder (object 0) got into the storehouse yard (region 3), and at the end stand 1 m outside
the yard's fence, evenly spaced all round it. Reads only the recorded trajectory."""

import math

import numpy as np

from lan2cb.bench.oracle import Run, Verdict, missing_parts

TOL = 0.15
"""Allowed position error of a formation point (metres)."""

ROBOTS = range(200)
REGIONS = (0, 1, 2, 3)
OBJECTS = {0: "target"}


def _foreign(run: Run) -> str:
    """What this mission's world has that the run's world lacks ("" when nothing)."""
    return ", ".join(missing_parts(run, ROBOTS, REGIONS, OBJECTS)[:3])


def _team(run: Run, first: int) -> list[int]:
    return [run.robot_index(i) for i in range(first, first + 50)]


def _grid(c: tuple[float, float], cols: int, rows: int, step: float) -> np.ndarray:
    x0, y0 = c[0] - (cols - 1) * step / 2, c[1] - (rows - 1) * step / 2
    return np.array([(x0 + i * step, y0 + j * step) for j in range(rows) for i in range(cols)])


def _misplaced(final: np.ndarray, points: np.ndarray) -> int:
    """How many points lack a robot within TOL (each robot counted for one point at most)."""
    d = np.linalg.norm(final[:, None, :] - points[None, :, :], axis=-1)
    nearest = d.argmin(axis=1)
    ok = d[np.arange(len(final)), nearest] <= TOL
    return len(points) - len(set(nearest[ok].tolist()))


def judge(run: Run) -> Verdict:
    missing = _foreign(run)
    if missing:
        return Verdict(False, f"not a run of this mission's world (it has no {missing})")
    world = run.world
    traj = run.trajectory
    final = traj.robots[-1]
    park, dock, barracks, yard = (world.region(i) for i in REGIONS)
    shapes = [
        ("robots 0-49 (the car park grid)", 0, _grid(park.centroid, 10, 5, 1.0)),
        ("robots 50-99 (two rows on the dock)", 50, _grid(dock.centroid, 25, 2, 1.0)),
        ("robots 100-149 (the west fence line)", 100, np.array([(1.0, 8.0 + 0.5 * k) for k in range(50)])),
    ]  # fmt: skip
    for name, first, points in shapes:
        bad = _misplaced(final[_team(run, first)], points)
        if bad:
            return Verdict(False, f"{name}: {bad} of the 50 points have no robot at the end")
    fox = run.object_path(0)
    k_in = next((k for k, p in enumerate(fox) if yard.contains(tuple(p))), None)
    if k_in is None:
        return Verdict(False, "the intruder never got into the storehouse yard")
    south_east = traj.robots[: k_in + 1, _team(run, 150), :]
    moved = np.linalg.norm(south_east - south_east[0], axis=-1).max()
    outside = any(not barracks.contains(tuple(p)) for p in south_east[-1])
    if moved > 0.3 or outside:
        return Verdict(
            False,
            f"robots 150-199 did not wait in the barracks until the intruder came (moved {moved:.2f} m)",
        )
    ring = final[_team(run, 150)]
    gaps = np.array([yard.distance(tuple(p)) for p in ring])
    if np.abs(gaps - 1.0).max() > TOL:
        return Verdict(
            False,
            f"robots 150-199 end {gaps.min():.2f}-{gaps.max():.2f} m from the yard's fence, not 1 m",
        )
    c = np.array(yard.centroid)
    order = np.argsort(np.arctan2(ring[:, 1] - c[1], ring[:, 0] - c[0]))
    around = ring[order]
    steps = np.linalg.norm(around - np.roll(around, -1, axis=0), axis=1)
    even = (yard.geometry.length + 2 * math.pi * 1.0) / len(ring)
    if np.abs(steps - even).max() > 0.25:
        return Verdict(
            False,
            f"the ring round the yard is uneven: neighbours {steps.min():.2f}-{steps.max():.2f} m "
            f"apart, not {even:.2f} m",
        )
    return Verdict(
        True,
        f"three teams in formation; the south-east team waited until t={traj.times[k_in]:.1f} s, "
        "then surrounded the yard 1 m out",
    )
