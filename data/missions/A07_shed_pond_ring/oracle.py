"""Oracle of A07: no robot ever entered the pond (region 1, forbidden); at some moment all five
robots were together at the shed (region 0): all inside it, or all within 1 m of its centre as the
expert template's gather convention allows (the shed's radius is only 0.9 m); at the end each robot
stands about 0.4 m outside the pond's shore and the five are evenly spread along that line. Reads
only the recorded trajectory."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

STANDOFF = 0.4
"""Distance from the shore asked by the mission (metres)."""
STANDOFF_TOL = 0.15
"""Allowed error on that distance (metres)."""
GATHER_REACH = 1.0
"""'Together at the shed' also counts with every robot within this distance of the shed's centre
(metres): the gather convention's "all inside it or within 1 m of its centroid"."""


def _arc_positions(ring: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, float]:
    """Arc-length position (metres) of each point's projection on the closed polyline ``ring``
    ((K, 2), first point repeated at the end), and the ring's length."""
    a, b = ring[:-1], ring[1:]
    seg = b - a
    lengths = np.linalg.norm(seg, axis=1)
    start = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
    out = []
    for p in points:
        t = np.clip(((p - a) * seg).sum(axis=1) / np.maximum(lengths**2, 1e-12), 0.0, 1.0)
        d = np.linalg.norm(a + t[:, None] * seg - p, axis=1)
        j = int(np.argmin(d))
        out.append(start[j] + t[j] * lengths[j])
    return np.array(out), float(lengths.sum())


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    if not {0, 1} <= {r.id for r in world.regions}:
        return Verdict(False, "the world lacks regions 0, 1")
    if traj.robots.shape[1] != 5:
        return Verdict(False, "the world does not have five robots")
    pond = world.region(1)
    radius = min(r.radius for r in world.robots)
    for k in range(0, len(traj.times), 2):
        for i, p in enumerate(traj.robots[k]):
            if pond.distance((float(p[0]), float(p[1]))) < radius - 0.01:
                return Verdict(
                    False, f"robot {traj.robot_ids[i]} entered the pond at t={traj.times[k]:.1f} s"
                )
    shed = world.region(0)
    centre = np.array(shed.centroid)
    together = [
        k
        for k, frame in enumerate(traj.robots)
        if all(shed.contains((float(x), float(y))) for x, y in frame)
        or float(np.linalg.norm(frame - centre, axis=1).max()) <= GATHER_REACH
    ]
    if not together:
        return Verdict(False, "the five robots were never all at the shed together")
    final = traj.robots[-1]
    dist = np.array([pond.distance((float(x), float(y))) for x, y in final])
    if np.abs(dist - STANDOFF).max() > STANDOFF_TOL:
        return Verdict(
            False,
            f"final distances to the shore {np.round(dist, 2).tolist()} m, expected about 0.4 m",
        )
    ring = np.array(pond.geometry.buffer(STANDOFF).exterior.coords)
    arc, length = _arc_positions(ring, final)
    arc = np.sort(arc)
    gaps = np.diff(np.append(arc, arc[0] + length))
    ideal = length / len(final)
    if np.abs(gaps - ideal).max() > 0.25 * ideal:
        return Verdict(
            False,
            f"the robots are not evenly spread around the pond: gaps {np.round(gaps, 2).tolist()} m along the shore line",
        )
    if traj.times[-1] <= traj.times[together[0]]:
        return Verdict(False, "the ring around the pond did not come after the gathering")
    return Verdict(
        True,
        f"gathered at the shed at t={traj.times[together[0]]:.1f} s, then evenly around the pond; pond never entered",
    )
