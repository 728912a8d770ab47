"""Oracle of B01: at some moment all seven points of the letter H (grid step 1.2 m, centred at
(7, 5)) were occupied; afterwards robot 0 flew an outward spiral of about three turns around
(2.5, 5) growing to 1.5 m, no faster than 0.6 m/s (+ tolerance), while the others kept the H.
Reads only the recorded trajectory."""

import math

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

GRID = np.array([(0, 0), (0, 1), (0, 2), (1, 1), (2, 0), (2, 1), (2, 2)], dtype=float)
SLOTS = (GRID - GRID.mean(axis=0)) * 1.2 + np.array([7.0, 5.0])
CENTRE = np.array([2.5, 5.0])


def judge(run: Run) -> Verdict:
    traj = run.trajectory
    d = np.linalg.norm(traj.robots[:, :, None, :] - SLOTS[None, None, :, :], axis=-1)
    formed = np.flatnonzero(d.min(axis=1).max(axis=1) < 0.15)
    if not len(formed):
        return Verdict(False, "the letter H was never complete")
    k0 = formed[0]
    r0 = run.robot_index(0)
    path = traj.robots[k0:, r0, :] - CENTRE
    near = np.flatnonzero(np.linalg.norm(path, axis=1) < 0.15)
    if not len(near):
        return Verdict(False, "robot 0 never reached the spiral's centre (2.5, 5) after the H")
    spiral = path[near[0] :]
    radius = np.linalg.norm(spiral, axis=1)
    angle = np.unwrap(np.arctan2(spiral[:, 1], spiral[:, 0]))
    turns = abs(angle[-1] - angle[0]) / (2 * math.pi)
    if turns < 2.6:
        return Verdict(False, f"robot 0 turned {turns:.1f} times around (2.5, 5), not three")
    if abs(radius[-1] - 1.5) > 0.2:
        return Verdict(False, f"the spiral ends {radius[-1]:.2f} m from its centre, not 1.5 m")
    expected = np.clip(1.5 * np.abs(angle - angle[0]) / (6 * math.pi), 0, 1.5)
    if np.abs(radius - expected).max() > 0.35:
        return Verdict(False, "robot 0's path is not an evenly growing spiral")
    k1 = k0 + near[0]
    speed = np.linalg.norm(np.diff(traj.robots[k1:, r0, :], axis=0), axis=1) / np.diff(traj.times[k1:])
    if speed.max() > 0.6 + 0.05:
        return Verdict(False, f"robot 0 flew at {speed.max():.2f} m/s, above 0.6 m/s")
    others = [run.robot_index(i) for i in range(1, 7)]
    final = traj.robots[-1, others, :]
    held = np.linalg.norm(final[:, None, :] - SLOTS[None, :, :], axis=-1).min(axis=1).max()
    if held > 0.2:
        return Verdict(False, "the other robots left the H")
    return Verdict(True, f"H formed, then a {turns:.1f}-turn spiral to {radius[-1]:.2f} m")
