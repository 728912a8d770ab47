"""The time and memory limits of a run's sandbox, chosen from the team size.

Every time limit counts the worker's CPU time, read by the host (see :mod:`.client`), with a
wall-clock backstop :data:`~.protocol.WALL_BACKSTOP` times as long. The code prompt states the
numbers of the run (:meth:`RunLimits.contract`), so the model and the sandbox agree.
"""

from __future__ import annotations

import textwrap
from dataclasses import asdict, dataclass
from typing import Any

CALL_BUDGET_S = 0.25
"""CPU seconds one unit call may use in a run: a guard against runaway code, with room for a step
that plans many paths."""
TICK_BUDGET_S = 0.5
"""CPU seconds all units of one control step may use together (shared fairly)."""
TICK_DEADLINE_S = 1.0
"""CPU seconds past which a call the soft budget cannot interrupt (a long C-level computation)
has the worker killed and restarted."""
SETUP_BASE_S = 2.0
"""The setup budget of a unit's first call for small teams, CPU seconds."""
SETUP_PER_ROBOT_S = 0.006
"""Setup CPU seconds per robot beyond that: a dense assignment (``lib.alloc.min_conflict`` or
``capt``) over 10,000 robots at random positions takes about 40 s on the 2-core development
machine (``bench/skills_speed.py``), so 10,000 robots get 60 s."""
MEMORY_BASE_MB = 1024
"""The worker's address-space limit for small teams, MiB."""
MEMORY_PER_PAIR_BYTES = 16
"""Memory per (robot, goal) pair beyond that: room for two dense n x n float matrices (a cost
matrix and the assignment's own), 1.5 GiB more for 10,000 robots."""


@dataclass(frozen=True)
class RunLimits:
    """The sandbox limits of one run.

    Attributes:
        call_budget_s: CPU seconds of one call (every call after a unit's first).
        setup_budget_s: CPU seconds of a unit's first call: its trial run and its first step.
        tick_budget_s: CPU seconds of all calls of one step together.
        tick_deadline_s: hard deadline of one call, CPU seconds (the worker is restarted).
        memory_limit_mb: the worker's address-space limit, MiB.

    Example:
        with Sandbox(world, **RunLimits.for_team(len(world.robots)).sandbox_options()) as sb: ...
    """

    call_budget_s: float = CALL_BUDGET_S
    setup_budget_s: float = SETUP_BASE_S
    tick_budget_s: float = TICK_BUDGET_S
    tick_deadline_s: float = TICK_DEADLINE_S
    memory_limit_mb: int = MEMORY_BASE_MB

    @classmethod
    def for_team(cls, robots: int) -> RunLimits:
        """The limits of a run with ``robots`` robots.

        Args:
            robots: the team size.

        Returns:
            The call, tick and deadline constants; the setup budget and the memory limit grow
            with the team (:data:`SETUP_PER_ROBOT_S`, :data:`MEMORY_PER_PAIR_BYTES`).

        Example:
            RunLimits.for_team(10_000).setup_budget_s  # -> 60.0
        """
        n = max(int(robots), 0)
        setup = max(SETUP_BASE_S, round(SETUP_PER_ROBOT_S * n, 1))
        memory = MEMORY_BASE_MB + round(MEMORY_PER_PAIR_BYTES * n * n / 2**20)
        return cls(setup_budget_s=setup, memory_limit_mb=memory)

    def sandbox_options(self) -> dict[str, Any]:
        """Keyword arguments for :class:`~lan2cb.sandbox.Sandbox`."""
        return asdict(self)

    def contract(self) -> str:
        """One bullet for the code prompt: what a unit may use, in the run's numbers."""
        text = (
            f"- CPU time: a unit's first call (its trial run, its first step) may take "
            f"{self.setup_budget_s:g} s, for setup done once (allocations, paths: keep them in "
            f"memory); later calls {self.call_budget_s:g} s, all units of a step "
            f"{self.tick_budget_s:g} s. A trial run over its budget comes back to you to repair; "
            f"any later overrun fails the unit's node."
        )
        return textwrap.fill(text, width=100, subsequent_indent="  ")
