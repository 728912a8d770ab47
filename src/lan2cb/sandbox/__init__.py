"""The code sandbox: the AST gate and a hardened worker process that runs generated code units.

Use :class:`Sandbox` (host side) to load units and run them each tick; :func:`check_unit` gates a
unit's source on its own (for repair loops). See :mod:`.worker` and :mod:`.harden` for what
protects the host.
"""

from .client import Sandbox
from .gate import GateError, GateProblem, GateResult, UnitKind, check_unit, gate_problems
from .process import SandboxError
from .reference import unit_reference
from .results import CallResult, Fault

__all__ = [
    "CallResult",
    "Fault",
    "GateError",
    "GateProblem",
    "GateResult",
    "Sandbox",
    "SandboxError",
    "UnitKind",
    "check_unit",
    "gate_problems",
    "unit_reference",
]
