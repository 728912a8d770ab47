"""Oracle of spiral_search: every one of the three plots got its own robot, which reached the
plot's centre (within 0.1 m) and from there flew an outward spiral to the point 1.5 m due east of
the centre (within 0.12 m): counter-clockwise, about three full turns, its distance to the centre
growing evenly with the angle turned, 0.5 m per turn (within 0.2 m of 1.5 m - 0.5 m x the turns
still to go; points within 0.2 m of the centre, where the angle is ill-defined, are not checked),
at no more than 0.5 m/s (+ 0.05; the first 0.3 s after the centre are allowed for braking). No
robot left its spiral's end before the last spiral was done, and at the end of the run every robot
stands within 0.1 m of its start. Reads only the recorded trajectory."""

import math

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

SPACING = 0.5
TURNS = 3.0
OUTER = SPACING * TURNS
CENTRE_TOL = 0.1
END_TOL = 0.12
SHAPE_TOL = 0.2
SHAPE_MIN_R = 0.2
TURNS_TOL = 0.2
SPEED_LIMIT = 0.5
SPEED_TOL = 0.05
BRAKE_S = 0.3
WAIT_TOL = 0.15
HOME_TOL = 0.1


def _spiral(path: np.ndarray, times: np.ndarray, centre: np.ndarray) -> tuple[int | None, str]:
    """The frame where one robot's path completes the spiral around ``centre`` (None if it does
    not), and what it did."""
    at_centre = np.flatnonzero(np.linalg.norm(path - centre, axis=1) <= CENTRE_TOL)
    if not len(at_centre):
        return None, "never at the plot's centre"
    k0 = int(at_centre[0])
    end = centre + np.array([OUTER, 0.0])
    at_end = np.flatnonzero(np.linalg.norm(path[k0:] - end, axis=1) <= END_TOL)
    if not len(at_end):
        return None, "never reached the point 1.5 m east of the centre after the centre"
    k1 = k0 + int(at_end[0])
    rel = path[k0 : k1 + 1] - centre
    radius = np.linalg.norm(rel, axis=1)
    out = np.flatnonzero(radius > SHAPE_MIN_R)
    first = int(out[0])
    if (radius[first:] <= SHAPE_MIN_R).any():
        return None, "came back to the centre during the spiral"
    rel, radius = rel[first:], radius[first:]
    angle = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
    to_go = angle[-1] - angle  # radians still to turn before the outer end
    if (angle - np.maximum.accumulate(angle)).min() < -0.3:
        return None, "turned clockwise"
    turns = (float(to_go[0]) + 2 * math.pi * float(radius[0]) / SPACING) / (2 * math.pi)
    if abs(turns - TURNS) > TURNS_TOL:
        return None, f"turned {turns:.2f} times (want three counter-clockwise turns)"
    expected = OUTER - SPACING * to_go / (2 * math.pi)
    err = float(np.abs(radius - expected).max())
    if err > SHAPE_TOL:
        return None, f"not a spiral growing evenly by 0.5 m per turn (off by {err:.2f} m)"
    t = times[k0 : k1 + 1]
    speed = np.linalg.norm(np.diff(path[k0 : k1 + 1], axis=0), axis=1) / np.diff(t)
    speed = speed[t[1:] >= t[0] + BRAKE_S]
    if len(speed) and speed.max() > SPEED_LIMIT + SPEED_TOL:
        return None, f"spiralled at {speed.max():.2f} m/s, above 0.5 m/s"
    return k1, f"{turns:.1f} turns"


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    if len(world.regions) != 3:
        return Verdict(False, f"the world has {len(world.regions)} plots, not three")
    done: dict[int, tuple[int, int]] = {}  # plot id -> (robot id, frame its spiral ended)
    for plot in world.regions:
        centre = np.array(plot.centroid)
        reasons = []
        for rid in traj.robot_ids:
            if any(rid == r for r, _ in done.values()):
                continue
            k1, why = _spiral(run.robot_path(rid), traj.times, centre)
            if k1 is not None:
                done[plot.id] = (rid, k1)
                break
            reasons.append(f"robot {rid}: {why}")
        if plot.id not in done:
            return Verdict(
                False,
                f"plot {plot.id} ({plot.name}) was not spiral-searched ({'; '.join(reasons)})",
            )
    last = max(k1 for _, k1 in done.values())
    for plot_id, (rid, k1) in done.items():
        end = np.array(world.region(plot_id).centroid) + np.array([OUTER, 0.0])
        wander = np.linalg.norm(run.robot_path(rid)[k1 : last + 1] - end, axis=1).max()
        if wander > WAIT_TOL:
            return Verdict(
                False,
                f"robot {rid} left its spiral's end ({wander:.2f} m) before every plot was searched",
            )
    final = run.final_robots()
    for robot in world.robots:
        away = math.dist(final[robot.id], robot.position)
        if away > HOME_TOL:
            return Verdict(False, f"robot {robot.id} ended {away:.2f} m from its start")
    pairs = ", ".join(f"{rid}->{pid}" for pid, (rid, _) in sorted(done.items()))
    return Verdict(
        True, f"three outward spirals, one robot per plot ({pairs}), then every robot home"
    )
