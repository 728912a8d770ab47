"""The dynamic part of the state handed to code units each tick (the static world is sent once)."""

from __future__ import annotations

from typing import Any

from ..sim import Simulator


def dynamic_state(sim: Simulator) -> dict[str, Any]:
    """Time, robot and object positions/velocities and region coverage, as plain JSON-able data.

    This is the ``dynamic_state`` the sandbox worker turns into the read-only ``state`` object.
    """
    pos = sim.robot_positions.tolist()
    vel = sim.robot_velocities.tolist()
    head = sim.robot_headings.tolist()
    opos = sim.object_positions.tolist()
    ovel = sim.object_velocities.tolist()
    return {
        "time": round(sim.time, 9),
        "robots": [
            {"id": rid, "position": pos[i], "velocity": vel[i], "heading": head[i]}
            for i, rid in enumerate(sim.robot_ids)
        ],
        "objects": [
            {"id": oid, "position": opos[j], "velocity": ovel[j]}
            for j, oid in enumerate(sim.object_ids)
        ],
        "coverage": {str(k): v for k, v in sim.coverages().items()}
        if sim.coverage_tracker is not None
        else {},
    }
