"""Oracle of B09: the twelve points of the heart curve x = 16 sin^3 t, y = 13 cos t - 5 cos 2t -
2 cos 3t - cos 4t (0.15 m units, origin (8, 8), t every 30 degrees) were all occupied; after that
the heart was seen complete at 1.25 times its size (same origin), at its normal size, at 1.25 again
and finally at its normal size, in that order, and the run ends with the normal heart. From 0.5 s
after the first complete heart (time to brake) nobody moved faster than 0.4 m/s (+ 0.05); nobody
ever entered the flowerbed. Reads only the recorded trajectory."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

ORIGIN = np.array([8.0, 8.0])
UNIT = 0.15
TOL = 0.12
SPEED_LIMIT = 0.4
SPEED_TOL = 0.05
SETTLE = 0.5
"""Seconds allowed after the heart is first complete for the robots to brake from their arrival."""


def _heart(scale: float) -> np.ndarray:
    t = np.radians(30 * np.arange(12))
    x = 16 * np.sin(t) ** 3
    y = 13 * np.cos(t) - 5 * np.cos(2 * t) - 2 * np.cos(3 * t) - np.cos(4 * t)
    return ORIGIN + UNIT * scale * np.stack([x, y], axis=1)


def _complete(robots: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Per frame: every point has a robot within TOL."""
    d = np.linalg.norm(robots[:, :, None, :] - points[None, None, :, :], axis=-1)
    return d.min(axis=1).max(axis=1) <= TOL


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    if len(traj.robot_ids) != 12:
        return Verdict(False, f"the run has {len(traj.robot_ids)} robots, not twelve")
    radius = max(r.radius for r in world.robots)
    for region in world.forbidden_regions:
        closest = min(region.distance(tuple(p)) for frame in traj.robots[::4] for p in frame)
        if closest < radius - 1e-6:
            return Verdict(False, f"a robot walked through the {region.name or 'forbidden region'}")
    normal = _complete(traj.robots, _heart(1.0))
    big = _complete(traj.robots, _heart(1.25))
    if not normal.any():
        return Verdict(False, "the heart was never complete")
    k0 = int(np.flatnonzero(normal)[0])
    wanted = [big, normal, big, normal]
    names = ["1.25x", "normal", "1.25x", "normal"]
    k = k0
    for step, (frames, name) in enumerate(zip(wanted, names, strict=True)):
        hits = np.flatnonzero(frames[k:])
        if not len(hits):
            return Verdict(
                False,
                f"after the heart formed it beat {step // 2} time(s): never "
                f"complete at {name} size for beat step {step + 1}",
            )
        k += int(hits[0])
    if not normal[-1]:
        return Verdict(False, "the heart is not at its normal size at the end")
    ks = k0 + int(np.searchsorted(traj.times[k0:], traj.times[k0] + SETTLE))
    moves = np.linalg.norm(np.diff(traj.robots[ks:], axis=0), axis=-1)
    speed = moves / np.diff(traj.times[ks:])[:, None]
    if len(speed) and speed.max() > SPEED_LIMIT + SPEED_TOL:
        return Verdict(
            False, f"a robot moved at {speed.max():.2f} m/s while the heart beat, above 0.4 m/s"
        )
    beat = traj.times[k] - traj.times[k0]
    top = speed.max() if len(speed) else 0.0
    return Verdict(
        True,
        f"heart formed at {traj.times[k0]:.1f} s and beat twice in {beat:.1f} s "
        f"at <= {top:.2f} m/s",
    )
