"""Oracle of B03: the ten corners of a five-pointed star centred at (7, 7.5) (tips 2.2 m out, one
due north; inner corners 0.9 m out, halfway between) were all occupied, and then the star stood
complete (every corner with a robot within 0.15 m) for five seconds without a break, everybody
still (under 0.05 m/s, drifting under 5 cm) after the first 0.5 s, allowed for braking.
Reads only the recorded trajectory."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

CENTRE = np.array([7.0, 7.5])
ANGLES = np.radians(90 + 36 * np.arange(10))
RADII = np.where(np.arange(10) % 2 == 0, 2.2, 0.9)
CORNERS = CENTRE + np.stack([RADII * np.cos(ANGLES), RADII * np.sin(ANGLES)], axis=1)
TOL = 0.15
HOLD = 5.0
HOLD_TOL = 0.1
SETTLE = 0.5
"""Seconds allowed, once the star is complete, for the robots to brake to a stop."""
STILL = 0.05
"""Fastest robot speed (m/s) that counts as holding still."""
DRIFT = 0.05


def judge(run: Run) -> Verdict:
    traj = run.trajectory
    if traj.robots.shape[1] != 10:
        return Verdict(False, f"the run has {traj.robots.shape[1]} robots, not ten")
    d = np.linalg.norm(traj.robots[:, :, None, :] - CORNERS[None, None, :, :], axis=-1)
    formed = d.min(axis=1).max(axis=1) <= TOL
    if not formed.any():
        worst = d.min(axis=1).max(axis=1).min()
        return Verdict(
            False,
            f"the star was never complete (best frame: a corner {worst:.2f} m "
            "from the nearest robot)",
        )
    # longest run of consecutive frames with the star complete
    best, best_span = (0, 0), -1.0
    k = 0
    n = len(formed)
    while k < n:
        if not formed[k]:
            k += 1
            continue
        j = k
        while j + 1 < n and formed[j + 1]:
            j += 1
        span = float(traj.times[j] - traj.times[k])
        if span > best_span:
            best, best_span = (k, j), span
        k = j + 1
    if best_span < HOLD - HOLD_TOL:
        return Verdict(
            False, f"the star stood complete for {best_span:.1f} s at most, not five seconds"
        )
    k0, k1 = best
    settled = k0 + int(np.searchsorted(traj.times[k0 : k1 + 1], traj.times[k0] + SETTLE))
    window = traj.robots[settled : k1 + 1]
    steps = np.linalg.norm(np.diff(window, axis=0), axis=-1)
    speed = steps / np.diff(traj.times[settled : k1 + 1])[:, None]
    drift = np.linalg.norm(window - window[0], axis=-1).max()
    if speed.max() > STILL or drift > DRIFT:
        return Verdict(
            False,
            f"robots kept moving while the star was held ({speed.max():.2f} m/s, {drift:.2f} m)",
        )
    t0 = traj.times[k0]
    return Verdict(
        True, f"star complete at {t0:.1f} s and held for {best_span:.1f} s (drift {drift:.3f} m)"
    )
