"""Oracle of B02: the field is split into three east-west strips, bottom strip for the southernmost
robot, top strip for the northernmost. In its strip every robot drove four east-west lanes 0.5 m
apart (first 0.25 m above the strip's bottom edge), each from 0.25 m inside the west edge to 0.25 m
inside the east edge: every point of every lane was passed within 0.15 m by the strip's robot
(0.35 m within 2 m of the tree, which it must go around; points in or at the tree are skipped);
the lanes were driven bottom-up, alternating eastwards and westwards, starting eastwards; no robot
ever exceeded 0.8 m/s (+ 0.05). Reads only the recorded trajectory."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

LANE_TOL = 0.15
DETOUR_SKIP = 0.35
"""Lane points closer than this to an obstacle (metres) cannot be driven over: not checked."""
DETOUR_ZONE = 2.0
"""Within this distance of an obstacle a lane may bend around it ..."""
DETOUR_TOL = 0.35
"""... by up to this much (metres)."""
SPEED_LIMIT = 0.8
SPEED_TOL = 0.05


def _first(d: np.ndarray, tol: float) -> int | None:
    hits = np.flatnonzero(d <= tol)
    return int(hits[0]) if len(hits) else None


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    xmin, ymin, xmax, ymax = world.region(0).bounds
    strip = (ymax - ymin) / 3
    by_y = sorted(world.robots, key=lambda r: r.position[1])
    xs = np.arange(xmin + 0.25, xmax - 0.25 + 1e-9, 0.25)
    for k, robot in enumerate(by_y):
        path = run.robot_path(robot.id)
        last_start = -1
        for j in range(4):
            y = ymin + k * strip + 0.25 + 0.5 * j
            clear = np.array(
                [min((o.distance((x, y)) for o in world.obstacles), default=9.0) for x in xs]
            )
            samples = np.array([(x, y) for x in xs])[clear > DETOUR_SKIP]
            tol = np.where(clear[clear > DETOUR_SKIP] < DETOUR_ZONE, DETOUR_TOL, LANE_TOL)
            d = np.linalg.norm(path[None, :, :] - samples[:, None, :], axis=-1).min(axis=1)
            if (d > tol).any():
                bad = samples[int(np.argmax(d - tol))]
                return Verdict(
                    False,
                    f"robot {robot.id} never drove over ({bad[0]:.2f}, {bad[1]:.2f}) "
                    f"of lane y = {y:.2f} (closest {d[int(np.argmax(d - tol))]:.2f} m)",
                )
            west = _first(np.linalg.norm(path - (xmin + 0.25, y), axis=1), LANE_TOL)
            east = _first(np.linalg.norm(path - (xmax - 0.25, y), axis=1), LANE_TOL)
            if west is None or east is None:
                return Verdict(
                    False, f"robot {robot.id} did not reach both ends of lane y = {y:.2f}"
                )
            start = min(west, east)
            if (j % 2 == 0) != (west < east):
                want = "eastwards" if j % 2 == 0 else "westwards"
                return Verdict(
                    False,
                    f"robot {robot.id} drove lane y = {y:.2f} the wrong way (should be {want})",
                )
            if start <= last_start:
                return Verdict(
                    False, f"robot {robot.id} did not drive its lanes from the bottom up"
                )
            last_start = start
    steps = np.linalg.norm(np.diff(traj.robots, axis=0), axis=-1)
    speed = steps / np.diff(traj.times)[:, None]
    if speed.max() > SPEED_LIMIT + SPEED_TOL:
        rid = traj.robot_ids[int(np.argmax(speed.max(axis=0)))]
        return Verdict(False, f"robot {rid} drove at {speed.max():.2f} m/s, above 0.8 m/s")
    return Verdict(
        True, f"all 12 lanes mowed in order, one strip per robot, top speed {speed.max():.2f} m/s"
    )
