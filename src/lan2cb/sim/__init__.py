"""The built-in 2D multi-robot simulator.

:class:`Simulator` steps a :class:`~lan2cb.world.model.World`: speed-clamped holonomic or unicycle
robots, herdable objects (Strombom et al. 2014), moving targets, obstacle collisions, region
coverage and a recorded :class:`Trajectory`.
"""

from ..errors import CommandError, CoverageDisabledError, SimulatorSetupError, UnknownIdError
from .collisions import Collider
from .coverage import CoverageTracker
from .herding import Herd, unit_rows
from .simulator import Simulator
from .targets import Targets
from .trajectory import Trajectory

__all__ = [
    "Collider",
    "CommandError",
    "CoverageDisabledError",
    "CoverageTracker",
    "Herd",
    "Simulator",
    "SimulatorSetupError",
    "Targets",
    "Trajectory",
    "UnknownIdError",
    "unit_rows",
]
