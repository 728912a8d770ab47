"""Oracle of C07: the VIP (object 0) reached the exit (region 3) and the run ended within 1 s of
that; when the VIP passed the middle of the hall (x = 11) and again when it reached the last pair
(x = 14) robots 0-7 stood in the guard of honour (rows y = 3 and y = 7 at x = 8, 10, 12, 14); after
the VIP was past (x > 14.5) robots 0-7 stood in a line at x = 13, y = 1.5 .. 8.5 before the end;
robots 8-11 stayed within 1.5 m of the VIP from the time it passed x = 6 until it reached the exit.
Reads only the recorded trajectory."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict, missing_parts

SLOTS = np.array([(x, y) for y in (3.0, 7.0) for x in (8.0, 10.0, 12.0, 14.0)])
LINE = np.array([(13.0, 1.5 + k) for k in range(8)])


def _worst(robots: np.ndarray, points: np.ndarray) -> float:
    """Largest distance from a point to its nearest robot, metres."""
    return float(np.linalg.norm(robots[:, None, :] - points[None, :, :], axis=-1).min(axis=0).max())


ROBOTS = range(12)
REGIONS = (3,)
OBJECTS = {0: "target"}


def _foreign(run: Run) -> str:
    """What this mission's world has that the run's world lacks ("" when nothing)."""
    return ", ".join(missing_parts(run, ROBOTS, REGIONS, OBJECTS)[:3])


def judge(run: Run) -> Verdict:
    missing = _foreign(run)
    if missing:
        return Verdict(False, f"not a run of this mission's world (it has no {missing})")
    traj = run.trajectory
    exit_ = run.world.region(3)
    vip = run.object_path(0)
    k_exit = next((k for k, p in enumerate(vip) if exit_.contains(tuple(p))), None)
    if k_exit is None:
        return Verdict(False, "the VIP never reached the exit (the run ended first)")
    late = float(traj.times[-1] - traj.times[k_exit])
    if late > 1.0:
        return Verdict(False, f"the mission went on {late:.1f} s after the VIP reached the exit")
    guard = traj.robots[:, [run.robot_index(i) for i in range(8)], :]
    for x in (11.0, 14.0):
        k = int(np.argmax(vip[:, 0] >= x))
        gap = _worst(guard[k], SLOTS)
        if gap > 0.2:
            return Verdict(
                False,
                f"when the VIP reached x = {x:g} a point of the guard of honour was {gap:.2f} m from the nearest of robots 0-7",
            )
    k_past = int(np.argmax(vip[:, 0] > 14.5))
    if not any(_worst(frame, LINE) <= 0.2 for frame in guard[k_past:]):
        return Verdict(False, "robots 0-7 never closed ranks in a line at x = 13 behind the VIP")
    k_six = int(np.argmax(vip[:, 0] >= 6.0))
    escorts = traj.robots[k_six : k_exit + 1, [run.robot_index(i) for i in (8, 9, 10, 11)], :]
    far = np.linalg.norm(escorts - vip[k_six : k_exit + 1, None, :], axis=-1).max()
    if far > 1.5:
        return Verdict(False, f"an escort was {far:.2f} m from the VIP on its way down the hall")
    return Verdict(
        True,
        "guard of honour held, ranks closed, four robots escorted the VIP, mission over at the exit",
    )
