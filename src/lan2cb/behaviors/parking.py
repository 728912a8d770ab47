"""Parking: what the controller sends a robot that has arrived, or that turns in place.

A unicycle whose go-to or path is complete gets a zero velocity (no orbiting around its goal). A
robot with a heading to face (:func:`~.commands.turn_to`, or ``heading=`` on go_to/follow_path)
gets, until it faces it, a creeping velocity (:data:`CREEP`, m/s) in the direction of the heading:
the plant turns a unicycle towards it at up to its turn-rate limit (its forward speed stays at most
:data:`CREEP`), and a holonomic robot's heading becomes that direction at once. Once faced (within
the tolerance), the robot gets zero; ``turned`` is kept until the robot gets a new command.
"""

from __future__ import annotations

import math

import numpy as np

CREEP = 1e-6
"""Speed of the velocity that turns a robot in place, m/s (a unicycle moves less than a micron a
second while it turns)."""


def heading_error(goal: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """``goal - heading`` wrapped to [-pi, pi), radians."""
    return (goal - heading + math.pi) % (2.0 * math.pi) - math.pi


def park(
    goal: np.ndarray,
    heading: np.ndarray,
    tolerance: np.ndarray,
    unicycle: np.ndarray,
    turned: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Velocities (K, 2) of K parked robots and their new ``turned`` flags.

    Args:
        goal: (K,) headings to face, radians (NaN: none, the robot just stops).
        heading: (K,) their headings now, radians.
        tolerance: (K,) heading tolerances, radians.
        unicycle: (K,) True for a unicycle.
        turned: (K,) True for a robot that has faced its heading already.

    Returns:
        The velocities (zero, or :data:`CREEP` towards the heading) and the flags: a robot within
        its tolerance has turned; a holonomic robot has once it has been sent one creep (its
        heading is then the goal; on a fleet it has no way to turn further).
    """
    out = np.zeros((len(goal), 2))
    free = np.isnan(goal)
    err = np.abs(heading_error(np.where(free, 0.0, goal), heading))
    done = turned | free | (err <= tolerance)
    turn = np.flatnonzero(~done)
    if len(turn):
        g = goal[turn]
        out[turn, 0] = CREEP * np.cos(g)
        out[turn, 1] = CREEP * np.sin(g)
    return out, done | (~unicycle & ~free)
