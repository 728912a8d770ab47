"""Stuck robots: a robot that has not come closer to where it drives for a while is reported once.

A robot counts as stuck when its command has a point to reach (a go-to's goal, a path's next
waypoint), it is farther from that point than the command's tolerance, and for
:data:`STUCK_AFTER_S` simulated seconds it has not come :data:`PROGRESS_M` closer to it than it
was at its last such progress (or when it got the point): a robot jammed in a tight formation, pressed against an
obstacle, or held back by the shield for good. Each such robot is reported once (a ``stuck``
event naming it, where it is, where it wants to go and what is in its way, and a console line);
``state.robot(i).blocked`` is then True until it makes progress again or gets a new point, so a
plan can react (another allocation, other points, a path around). Time is simulated time, so a
busy machine reports the same robots at the same step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..behaviors.shield import Intervention
from ..world.model import World

STUCK_AFTER_S = 5.0
"""Simulated seconds without progress after which a robot is reported stuck."""
PROGRESS_M = 0.1
"""How much closer to its point a robot must come to count as making progress, metres."""
NEAR_M = 0.15
"""A robot this much beyond the separation the shield keeps is close enough to be in the way."""
_STATIC = ("obstacle", "forbidden", "arena")


@dataclass(frozen=True)
class StuckRobot:
    """One robot found stuck.

    Attributes:
        id: the robot.
        position: where it is, (x, y) metres.
        target: where it drives, (x, y) metres.
        short_m: how far it still is from ``target``, metres.
        for_s: simulated seconds since it last made progress.
        robots: ids of the robots in its way (close, ahead of it towards its target).
        blockers: the rest of what the shield held it back from this step, as
            ``"obstacle 2"``, ``"forbidden region 4"``, ``"the arena edge"``.
    """

    id: int
    position: tuple[float, float]
    target: tuple[float, float]
    short_m: float
    for_s: float
    robots: tuple[int, ...]
    blockers: tuple[str, ...]

    def as_dict(self) -> dict[str, object]:
        return {
            "id": self.id, "position": list(self.position), "target": list(self.target),
            "short_m": self.short_m, "for_s": self.for_s, "robots": list(self.robots),
            "blockers": list(self.blockers),
        }  # fmt: skip

    def text(self) -> str:
        """``robot 12 at (3.10, 4.00), 2.10 m short of (5.20, 4.00) for 5.0 s, blocked by
        robots 7, 8``."""
        what = [f"robot{'s' if len(self.robots) > 1 else ''} "
                f"{', '.join(map(str, self.robots))}"] if self.robots else []  # fmt: skip
        what += self.blockers
        by = f"blocked by {', '.join(what)}" if what else "nothing in its way"
        x, y = self.position
        tx, ty = self.target
        return (f"robot {self.id} at ({x:.2f}, {y:.2f}), {self.short_m:.2f} m short of "
                f"({tx:.2f}, {ty:.2f}) for {self.for_s:.1f} s, {by}")  # fmt: skip


class StuckWatch:
    """Watches every robot's progress towards its point; :meth:`update` after every step.

    Args:
        world: the scene (robot order, radii, the separation the shield keeps).
        after_s: simulated seconds without progress before a robot is reported.
    """

    def __init__(self, world: World, after_s: float = STUCK_AFTER_S) -> None:
        self.world = world
        self.after_s = float(after_s)
        self.ids = [r.id for r in world.robots]
        n = len(self.ids)
        self._radius = np.array([r.radius for r in world.robots], dtype=np.float64)
        self._target = np.full((n, 2), np.nan)
        self._best = np.full(n, np.inf)  # the distance at the last progress
        self._since = np.zeros(n)
        self.blocked = np.zeros(n, dtype=bool)
        """Per robot (world order): reported stuck and not moved on since."""

    def blocked_ids(self) -> list[int]:
        """The ids of the robots reported stuck that have not moved on since."""
        return [self.ids[i] for i in np.flatnonzero(self.blocked).tolist()]

    def update(
        self,
        t: float,
        positions: np.ndarray,
        targets: np.ndarray,
        tolerances: np.ndarray,
        interventions: list[Intervention] = (),  # type: ignore[assignment]
    ) -> list[StuckRobot]:
        """Take the robots at ``positions`` (N, 2) at simulated time ``t`` driving to
        ``targets`` (N, 2; NaN rows: no point) within ``tolerances`` (N,); the robots found
        stuck now (each once per episode), with the shield's ``interventions`` of this step."""
        pos = np.asarray(positions, dtype=np.float64)
        d = np.hypot(targets[:, 0] - pos[:, 0], targets[:, 1] - pos[:, 1])
        active = np.isfinite(d) & (d > tolerances)
        new_point = ~((targets == self._target) | (np.isnan(targets) & np.isnan(self._target)))
        reset = new_point.any(axis=1) | ~active | (d < self._best - PROGRESS_M)
        if reset.any():
            self._target[reset] = targets[reset]
            self._best[reset] = np.where(np.isfinite(d[reset]), d[reset], np.inf)
            self._since[reset] = t
            self.blocked[reset] = False
        found = np.flatnonzero(active & ~self.blocked & (t - self._since >= self.after_s - 1e-9))
        if not len(found):
            return []
        self.blocked[found] = True
        static: dict[int, list[str]] = {}
        for item in interventions:
            if item.reason in _STATIC:
                text = _static_text(item)
                seen = static.setdefault(item.robot_id, [])
                if text not in seen:
                    seen.append(text)
        return [
            StuckRobot(
                self.ids[i], (float(pos[i, 0]), float(pos[i, 1])),
                (float(targets[i, 0]), float(targets[i, 1])), round(float(d[i]), 3),
                round(t - float(self._since[i]), 3), self._in_the_way(i, pos, targets[i]),
                tuple(static.get(self.ids[i], ())),
            )
            for i in found.tolist()
        ]  # fmt: skip

    def _in_the_way(self, i: int, pos: np.ndarray, target: np.ndarray) -> tuple[int, ...]:
        """Robots close to robot row ``i`` and ahead of it (within 90 degrees of its target)."""
        delta = pos - pos[i]
        dist = np.hypot(delta[:, 0], delta[:, 1])
        if self.world.separation is not None:
            reach = np.full(len(pos), float(self.world.separation))
        else:
            reach = self._radius + self._radius[i] + 0.05
        ahead = delta @ (target - pos[i]) > 0.0
        near = (dist <= reach + NEAR_M) & ahead
        near[i] = False
        rows = np.flatnonzero(near)
        rows = rows[np.argsort(dist[rows], kind="stable")]
        return tuple(self.ids[k] for k in rows.tolist())


def _static_text(item: Intervention) -> str:
    if item.reason == "arena":
        return "the arena edge"
    what = "obstacle" if item.reason == "obstacle" else "forbidden region"
    return what if item.other_id is None else f"{what} {item.other_id}"


def stuck_message(robots: list[StuckRobot], after_s: float = STUCK_AFTER_S, most: int = 5) -> str:
    """One line for robots found stuck at one step (the first ``most`` in full)."""
    head = "; ".join(r.text() for r in robots[:most])
    more = f"; and {len(robots) - most} more" if len(robots) > most else ""
    noun = "robot" if len(robots) == 1 else f"{len(robots)} robots"
    return f"{noun} stuck (no progress for {after_s:g} s): {head}{more}"
