"""Actuation: the controller's velocities through the safety shield into the plant (the simulator,
or a ROS 2 fleet through :class:`lan2cb.ros2.bridge.FleetPlant`), with the shield's interventions
counted (all of them) and logged (the safety ones, once per simulated second, grouped by robot and
reason), and the plant's own faults (a fleet's stale poses) reported."""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from typing import Any

import numpy as np

from ..behaviors.controller import Controller
from ..behaviors.shield import Intervention, Shield
from .plant import Plant

SAFETY_REASONS = ("arena", "obstacle", "forbidden", "separation")
"""Shield interventions that are logged (speed and acceleration clamps are routine)."""


class Actuator:
    """Steps the plant with the shielded velocities of the controller's commands.

    Args:
        sim: the plant (the simulator, or a fleet).
        controller: turns the robots' commands into desired velocities.
        log: called as ``log("shield", interventions={...})`` with the safety interventions of the
            last simulated second.
        on_fault: called with each fault the plant reports after a step, as
            ``(robot|object, id, message)`` (plants with a ``drain_faults()`` method).

    Attributes:
        counts: every intervention so far, by reason.
    """

    def __init__(
        self,
        sim: Plant,
        controller: Controller,
        log: Callable[..., Any],
        on_fault: Callable[[str, int, str], None] | None = None,
    ) -> None:
        self.sim = sim
        drain = getattr(sim, "drain_faults", None)
        self._drain: Callable[[], list[tuple[str, int, str]]] | None = drain
        self._on_fault = on_fault
        self.controller = controller
        self.shield = Shield(sim.world)
        self.counts: Counter[str] = Counter()
        self._log = log
        self._window: Counter[str] = Counter()
        self._previous = np.zeros((len(sim.world.robots), 2))
        self.last: list[Intervention] = []
        """The shield's interventions of the last step."""
        self._flush_every = max(1, round(1.0 / sim.world.dt))

    def step(self) -> None:
        """One simulator step with the shielded velocities."""
        positions = self.sim.robot_positions
        desired = self.controller.velocities(positions, self.sim.robot_headings)
        result = self.shield.filter(positions, desired, self._previous)
        for item in result.interventions:
            self.counts[item.reason] += 1
            if item.reason in SAFETY_REASONS:
                self._window[f"{item.robot_id}:{item.reason}"] += 1
        self.sim.step(result.velocities)
        self._previous = result.velocities
        self.last = result.interventions
        if self._drain is not None and self._on_fault is not None:
            for fault in self._drain():
                self._on_fault(*fault)
        if self.sim.tick % self._flush_every == 0:
            self.flush()

    def flush(self) -> None:
        """Log the safety interventions not logged yet."""
        if self._window:
            self._log("shield", interventions=dict(self._window))
            self._window.clear()
