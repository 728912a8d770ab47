"""Arriving together: the robots of a ``go_to_each(..., together=True)`` command reach their
points at the same moment.

Each tick, every robot's speed is first worked out as for a plain go-to (its speed cap, the
braking profile, no overshoot); ``t_i = d_i / v_i`` is then the time robot ``i`` would still need
at that speed, and every robot of the team is given ``v_i = d_i / max_j t_j``. The slowest robot
sets the pace, so every robot's remaining distance shrinks by the same fraction each tick: the
robots move along their straight lines in step, as in CAPT (Turpin, Michael, Kumar 2014). With
the goals of :func:`~.alloc.capt` (minimal sum of squared distances), robots whose starts are at
least D apart and whose goals are at least D apart stay about D / sqrt(2) apart all the way, so
no robot parks in another's way and a tight ring or block fills without a jam. A robot slowed by
the shield slows its whole team with it, and the team keeps in step.
"""

from __future__ import annotations

import numpy as np


def in_step(distance: np.ndarray, speed: np.ndarray, team: np.ndarray) -> np.ndarray:
    """The speeds (K,) that bring every team to its goals at once.

    Args:
        distance: (K,) remaining distances, metres, each > 0.
        speed: (K,) each robot's own go-to speed, m/s, each > 0.
        team: (K,) team labels (robots with the same label arrive together).

    Returns:
        (K,) speeds, m/s, none above ``speed``.
    """
    labels, where = np.unique(team, return_inverse=True)
    need = distance / speed
    longest = np.zeros(len(labels))
    np.maximum.at(longest, where, need)
    return distance / longest[where]
