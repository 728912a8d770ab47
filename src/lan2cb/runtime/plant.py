"""The plant: what the executive drives. The built-in :class:`~lan2cb.sim.Simulator` is one; a
ROS 2 fleet (:class:`lan2cb.ros2.bridge.FleetPlant`) is another, in the simulator's place."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ..sim.coverage import CoverageTracker
from ..sim.trajectory import Trajectory
from ..world.model import World

__all__ = ["Plant"]


class Plant(Protocol):
    """The part of the simulator's interface the executive, the actuator and the state snapshot
    use. Arrays are in the order of ``world.robots`` / ``world.objects``, world frame, SI units.

    A plant may also offer ``drain_faults() -> list[tuple[str, int, str]]``: faults of its own
    since the last call (``(robot|object, id, message)``), reported as run faults."""

    world: World
    dt: float
    seed: int
    tick: int
    time: float
    robot_ids: list[int]
    object_ids: list[int]
    trajectory: Trajectory

    @property
    def robot_positions(self) -> np.ndarray: ...

    @property
    def robot_velocities(self) -> np.ndarray: ...

    @property
    def robot_headings(self) -> np.ndarray: ...

    @property
    def object_positions(self) -> np.ndarray: ...

    @property
    def object_velocities(self) -> np.ndarray: ...

    @property
    def coverage_tracker(self) -> CoverageTracker | None: ...

    def coverages(self) -> dict[int, float]: ...

    def step(self, velocities: np.ndarray) -> None: ...
