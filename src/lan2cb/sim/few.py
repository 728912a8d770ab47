"""The step of a few holonomic robots and no objects, in plain Python floats.

For a handful of robots numpy's per-call overhead dominates a tick, so :class:`FewRobots` does
the arithmetic of :meth:`Simulator.step <lan2cb.sim.simulator.Simulator.step>` row by row, the
same IEEE operations in the same order (so the results are bit-identical), and calls numpy only
for the headings (``np.arctan2``), the result arrays and, when some disc is near an obstacle, the
collider's push-out.
"""

from __future__ import annotations

import math

import numpy as np

from .collisions import Collider

MAX_ROBOTS = 16
"""Largest team stepped in plain Python."""

_STILL = 1e-9
"""Commanded speeds below this (m/s) leave a robot's heading unchanged (as in the simulator)."""


class FewRobots:
    """Steps up to :data:`MAX_ROBOTS` holonomic robots of a world without objects.

    Args:
        max_speed: (N,) speed limits, m/s.
        collider: the simulator's collider of the N robot discs.
        dt: time step, seconds.

    Example:
        few = FewRobots(np.full(4, 1.0), collider, 0.05)
    """

    def __init__(self, max_speed: np.ndarray, collider: Collider, dt: float) -> None:
        self._max_speed = [float(s) for s in max_speed]
        self._collider = collider
        self._dt = float(dt)
        lo, hi = collider.arena_bounds()
        self._rows = list(zip(self._max_speed, lo, hi, strict=True))
        self._box = collider.obstacle_box()

    def step(
        self, v: np.ndarray, old: np.ndarray, old_pts: list[list[float]], headings: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """One tick: speed clamp, heading update, move, arena clamp and obstacle push-out.

        Args:
            v: (N, 2) commands, m/s.
            old: (N, 2) positions at the start of the tick, metres; ``old_pts``: the same as
                lists [x, y].
            headings: (N,) headings, radians.

        Returns:
            (new positions (N, 2) m, realised velocities (N, 2) m/s, headings (N,) rad: the same
            array when no robot moves), or None when a command is not finite (nothing done).

        Example:
            pos, vel, headings = few.step(v, old, old.tolist(), sim.robot_headings)
        """
        dt = self._dt
        bx0, by0, bx1, by1 = self._box
        flat: list[float] = []
        moving: list[bool] = []
        near = False
        for (vx, vy), (ox, oy), (ms, (x0, y0), (x1, y1)) in zip(
            v.tolist(), old_pts, self._rows, strict=True
        ):
            if vx - vx or vy - vy:  # NaN (not 0.0) for inf and NaN
                return None
            sp = math.sqrt(vx * vx + vy * vy)  # as np.sqrt(np.einsum("ij,ij->i", v, v))
            moving.append(sp > _STILL)
            if not (sp <= ms and ms >= _STILL):  # else the scale below is exactly 1
                q = ms / (_STILL if sp < _STILL else sp)  # min(1, ms / max(sp, _STILL))
                if q < 1.0:
                    vx, vy = vx * q, vy * q
            x, y = ox + vx * dt, oy + vy * dt
            if x0 > x:  # min(max(x, x0), x1), as the collider's arena clamp
                x = x0
            if x1 < x:
                x = x1
            if y0 > y:
                y = y0
            if y1 < y:
                y = y1
            if bx0 < x < bx1 and by0 < y < by1:
                near = True
            flat += (x, y)
        new = np.array(flat).reshape(-1, 2)
        if near and self._collider.maybe_touching(zip(flat[0::2], flat[1::2], strict=True)):
            self._collider.resolve(new, old)
        if all(moving):
            headings = np.arctan2(v[:, 1], v[:, 0])
        elif any(moving):
            headings = np.where(moving, np.arctan2(v[:, 1], v[:, 0]), headings)
        return new, (new - old) / dt, headings
