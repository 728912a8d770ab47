"""Oracle of B10: the eight points 2 m from the tower's centre at 0, 45, ..., 315 degrees (one due
east) were all occupied; from then on every robot turned a quarter turn anticlockwise (90 +- 8
degrees) along the circle (its distance to the centre stayed within 0.2 m of 2 m: no cutting
across), the robots stayed evenly spaced while turning (every angular gap between neighbours
45 +- 12 degrees), nobody went faster than 0.3 m/s (+ 0.05; 0.5 s allowed to brake from the
arrival), and the ring stands complete again at the end. Reads only the recorded trajectory."""

import math

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

RADIUS = 2.0
SLOT_TOL = 0.12
RADIAL_TOL = 0.2
TURN_TOL = math.radians(8)
GAP_TOL = math.radians(12)
SPEED_LIMIT = 0.3
SPEED_TOL = 0.05
SETTLE = 0.5


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    if len(traj.robot_ids) != 8 or not world.obstacles or world.obstacles[0].circle is None:
        return Verdict(False, "not the eight-robot tower scene")
    centre = np.array(world.obstacles[0].circle.center)
    angles = np.radians(45 * np.arange(8))
    slots = centre + RADIUS * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    d = np.linalg.norm(traj.robots[:, :, None, :] - slots[None, None, :, :], axis=-1)
    complete = d.min(axis=1).max(axis=1) <= SLOT_TOL
    if not complete.any():
        return Verdict(False, "the ring round the tower was never complete")
    k0 = int(np.flatnonzero(complete)[0])
    if not complete[-1]:
        return Verdict(False, "the ring is not complete at the end")
    rel = traj.robots[k0:] - centre
    radius = np.linalg.norm(rel, axis=-1)
    if np.abs(radius - RADIUS).max() > RADIAL_TOL:
        return Verdict(
            False,
            f"a robot left the circle by {np.abs(radius - RADIUS).max():.2f} m "
            "while turning (cut across)",
        )
    theta = np.unwrap(np.arctan2(rel[..., 1], rel[..., 0]), axis=0)
    turned = theta[-1] - theta[0]
    if np.abs(turned - math.pi / 2).max() > TURN_TOL:
        worst = math.degrees(turned[int(np.argmax(np.abs(turned - math.pi / 2)))])
        return Verdict(False, f"a robot turned {worst:+.0f} degrees round the tower, not +90")
    wrapped = np.sort(np.mod(theta, 2 * math.pi), axis=1)
    gaps = np.diff(np.concatenate([wrapped, wrapped[:, :1] + 2 * math.pi], axis=1), axis=1)
    if np.abs(gaps - math.pi / 4).max() > GAP_TOL:
        return Verdict(
            False,
            f"the ring lost its even spacing while turning (a gap of "
            f"{math.degrees(gaps.max()):.0f} degrees)",
        )
    ks = k0 + int(np.searchsorted(traj.times[k0:], traj.times[k0] + SETTLE))
    moves = np.linalg.norm(np.diff(traj.robots[ks:], axis=0), axis=-1)
    speed = moves / np.diff(traj.times[ks:])[:, None]
    if len(speed) and speed.max() > SPEED_LIMIT + SPEED_TOL:
        return Verdict(False, f"a robot turned at {speed.max():.2f} m/s, above 0.3 m/s")
    return Verdict(
        True,
        f"ring formed at {traj.times[k0]:.1f} s, turned "
        f"{math.degrees(turned.mean()):.0f} degrees anticlockwise along the circle, evenly "
        "spaced",
    )
