"""Oracle of B07: the five robots lined up on the start points (3, 4), (3, 7), (3, 10), (3, 13),
(3, 16), one each; they set off together (departures within 1.5 s of each other, all after the
last arrival) and each surfed the sine wave y = y0 + sin(2 pi (x - 3) / 6) of its own lane
eastwards: from its departure on, it stayed within 0.2 m (vertically) of the curve, reached
x = 27 and ended there, never faster than 0.8 m/s (+ 0.05). Reads only the recorded trajectory."""

import math

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

LANES = (4.0, 7.0, 10.0, 13.0, 16.0)
X0, X1 = 3.0, 27.0
START_TOL = 0.15
CURVE_TOL = 0.2
SYNC_S = 1.5
SPEED_LIMIT = 0.8
SPEED_TOL = 0.05


def _wave(x: np.ndarray, y0: float) -> np.ndarray:
    return y0 + np.sin(2 * math.pi * (x - X0) / 6.0)


def judge(run: Run) -> Verdict:
    traj = run.trajectory
    if len(traj.robot_ids) != 5:
        return Verdict(False, f"the run has {len(traj.robot_ids)} robots, not five")
    lane_of: dict[int, float] = {}
    arrive: list[int] = []
    depart: list[int] = []
    for rid in traj.robot_ids:
        path = run.robot_path(rid)
        best = None  # the start point the robot stood on longest (others it may just pass)
        for y0 in LANES:
            near = np.flatnonzero(np.linalg.norm(path - (X0, y0), axis=1) <= START_TOL)
            if len(near) and (best is None or len(near) > best[3]):
                best = (y0, int(near[0]), int(near[-1]), len(near))
        if best is None:
            return Verdict(False, f"robot {rid} never stood on a start point")
        y0, k_in, k_out, _ = best
        if y0 in lane_of.values():
            return Verdict(False, f"two robots took the start point (3, {y0:g})")
        lane_of[rid] = y0
        arrive.append(k_in)
        depart.append(k_out)
        surf = path[k_out:]
        if surf[:, 0].max() < X1 - 0.1:
            return Verdict(
                False,
                f"robot {rid} did not surf its wave to x = 27 (got to x = {surf[:, 0].max():.1f})",
            )
        if surf[:, 0].min() < X0 - 0.2 or surf[:, 0].max() > X1 + 0.2:
            return Verdict(False, f"robot {rid} left the wave's span x = 3..27")
        err = np.abs(surf[:, 1] - _wave(surf[:, 0], y0))
        if err.max() > CURVE_TOL:
            k = int(np.argmax(err))
            return Verdict(
                False,
                f"robot {rid} was {err.max():.2f} m off its sine wave at x = {surf[k, 0]:.1f}",
            )
        if np.linalg.norm(surf[-1] - (X1, y0)) > 0.15:
            return Verdict(False, f"robot {rid} did not stop at the end of its wave (27, {y0:g})")
        steps = np.linalg.norm(np.diff(surf, axis=0), axis=1) / np.diff(traj.times[k_out:])
        if len(steps) and steps.max() > SPEED_LIMIT + SPEED_TOL:
            return Verdict(False, f"robot {rid} surfed at {steps.max():.2f} m/s, above 0.8 m/s")
    t_dep = traj.times[depart]
    if t_dep.min() < traj.times[max(arrive)] - 1e-9:
        return Verdict(False, "a robot set off before all five were lined up")
    if t_dep.max() - t_dep.min() > SYNC_S:
        return Verdict(
            False,
            f"the robots did not set off together (departures "
            f"{t_dep.max() - t_dep.min():.1f} s apart)",
        )
    return Verdict(True, "five robots lined up, then surfed their sine waves together to x = 27")
