"""Targets that react to robots: flee robots within a radius, get caught, head for a region.

A reactive target (``motion.flee``, ``motion.capture_radius`` or ``motion.goal_region`` set, see
:class:`~lan2cb.world.model.TargetMotion`) decides each tick from the positions at the start of
the tick, in this order:

1. **caught**: it was caught before, or a robot centre is within ``capture_radius`` of its
   centre: it stays where it is, for good (velocity 0);
2. **flee**: some robot centre is closer than ``flee.radius``: it moves at ``flee.speed`` along
   the sum of the unit vectors pointing away from those robots, each weighted by
   ``1 - distance / flee.radius``, clipped to the arena (so it slides along a wall);
3. **go on**: otherwise a goal-region target moves straight for the region's centroid at
   ``speed`` (and waits there once it arrives); a path target walks back at ``speed`` to the
   path point where it broke off, then continues along the path as a plain path target.

Obstacles are handled by the simulator's collision step, as for every object. This module only
decides; :class:`~lan2cb.sim.targets.Targets` applies the decisions.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..world.model import Region, WorldObject

CAUGHT, FLEE, GO_ON = 0, 1, 2
"""What a reactive target does this tick."""


class Reactive:
    """The robot-aware part of the target motion, for the reactive rows of :class:`Targets`.

    Args:
        objects: All target objects, in the order of their rows.
        regions: The world's regions (goal regions are looked up by id).

    Example:
        reactive = Reactive(target_objects, world.regions)
    """

    def __init__(self, objects: Sequence[WorldObject], regions: Sequence[Region]) -> None:
        motions = [o.motion for o in objects]
        self.rows = np.array(
            [i for i, m in enumerate(motions) if m is not None and m.reactive], dtype=int
        )
        """Rows (into ``objects``) of the reactive targets."""
        by_id = {r.id: r for r in regions}
        self._capture = np.full(len(self.rows), -1.0)
        self._flee_radius = np.zeros(len(self.rows))
        self._flee_speed = np.zeros(len(self.rows))
        self._speed = np.zeros(len(self.rows))
        self._goal = np.zeros((len(self.rows), 2))
        self.is_goal = np.zeros(len(self.rows), dtype=bool)
        """(K,) True for the goal-region targets (the others follow a path)."""
        for k, i in enumerate(self.rows):
            m = motions[i]
            assert m is not None
            self._speed[k] = m.speed
            if m.capture_radius is not None:
                self._capture[k] = m.capture_radius
            if m.flee is not None:
                self._flee_radius[k], self._flee_speed[k] = m.flee.radius, m.flee.speed
            if m.goal_region is not None:
                region = by_id.get(m.goal_region)
                if region is None:
                    raise ValueError(
                        f"target {objects[i].id}: goal_region {m.goal_region} is not a region"
                    )
                self._goal[k] = region.centroid
                self.is_goal[k] = True
        self.caught = np.zeros(len(self.rows), dtype=bool)
        """(K,) True for each reactive target caught so far (it never moves again)."""

    def decide(
        self, positions: np.ndarray, robots: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """What each reactive target does this tick, from the state at its start.

        Args:
            positions: (K, 2) positions of the reactive targets (in the order of ``rows``).
            robots: (N, 2) robot positions, or None (no robots: nothing to react to).

        Returns:
            (K,) actions (``CAUGHT``, ``FLEE`` or ``GO_ON``) and (K, 2) unit flee directions
            (zero rows for targets that do not flee).
        """
        action = np.full(len(self.rows), GO_ON)
        away = np.zeros((len(self.rows), 2))
        for k in range(len(self.rows)):
            if self.caught[k]:
                action[k] = CAUGHT
                continue
            if robots is None or not len(robots):
                continue
            diff = positions[k] - robots
            dist = np.hypot(diff[:, 0], diff[:, 1])
            if self._capture[k] >= 0 and dist.min() <= self._capture[k]:
                self.caught[k] = True
                action[k] = CAUGHT
                continue
            radius = self._flee_radius[k]
            near = (dist < radius) & (dist > 1e-12)
            if radius > 0 and near.any():
                w = (1.0 - dist[near] / radius) / dist[near]
                v = (diff[near] * w[:, None]).sum(axis=0)
                n = float(np.hypot(v[0], v[1]))
                if n > 1e-12:
                    action[k] = FLEE
                    away[k] = v / n
        return action, away

    def flee_speed(self) -> np.ndarray:
        """(K,) flee speeds in m/s."""
        return self._flee_speed

    def towards(self, positions: np.ndarray, goals: np.ndarray, dt: float) -> np.ndarray:
        """Positions after moving straight towards ``goals`` at ``speed`` for ``dt`` (no overshoot).

        Args:
            positions: (K, 2) current positions.
            goals: (K, 2) points to head for.
            dt: Time step in seconds.

        Returns:
            (K, 2) new positions (a new array).
        """
        d = goals - positions
        n = np.hypot(d[:, 0], d[:, 1])
        step = np.minimum(self._speed * dt, n)
        scale = np.where(n > 0, step / np.where(n > 0, n, 1.0), 0.0)
        return positions + d * scale[:, None]

    @property
    def goals(self) -> np.ndarray:
        """(K, 2) goal-region centroids (zero rows for path targets)."""
        return self._goal
