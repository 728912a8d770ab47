"""Does the setup budget cover a whole-team assignment? Prints one line per case:
``case=<fn> robots=<n> cpu_s=<number> setup_budget_s=<number> ratio=<cpu/budget> ok=<bool>``.

Each case runs, in a real sandbox worker with a run's limits for the team
(:meth:`lan2cb.sandbox.limits.RunLimits.for_team`), an execute unit whose first call assigns every
robot a goal with ``lib.alloc.min_conflict`` or ``lib.alloc.capt`` (robots on a shuffled grid,
goals at random in the same arena: no structure the solver could exploit) and stores it in memory,
as generated code does. ``cpu_s`` is the worker's CPU time for that call as the host measured it
(``Sandbox.unit_times``); ``ok`` says the call finished within the setup budget. Run it beside
``bench/under_load.py`` to see the same figures on a busy machine.

Run: ``.venv/bin/python bench/setup_budget.py [--robots 1000 --robots 10000]``.
"""

from __future__ import annotations

import argparse
import math
import random

from lan2cb.runtime.snapshot import dynamic_state
from lan2cb.sandbox import Sandbox
from lan2cb.sandbox.limits import RunLimits
from lan2cb.world import World, world_from_data

UNIT = """
def execute(state, lib, memory):
    if "goal" not in memory:
        starts = [r.position for r in state.robots]
        span = state.arena.xmax - 2.0
        seed = 12345
        goals = []
        for k in range(len(starts)):  # pseudo-random goals (a linear congruential generator)
            seed = (seed * 1103515245 + 12345) % 2147483648
            x = 1.0 + span * seed / 2147483648
            seed = (seed * 1103515245 + 12345) % 2147483648
            goals.append((x, 1.0 + span * seed / 2147483648))
        memory["goal"] = {FN}
    return lib.commands.hold_each([r.id for r in state.robots])
"""
CALLS = {
    "min_conflict": "lib.alloc.min_conflict(starts, goals)",
    "capt": "lib.alloc.capt(starts, goals, 1.0).goal_index",
}


def team_world(n: int, seed: int = 0) -> World:
    """``n`` robots on a shuffled 2 m grid in a square arena."""
    side = math.ceil(math.sqrt(n))
    size = 2.0 * side + 2.0
    cells = [(1.0 + 2.0 * (k % side), 1.0 + 2.0 * (k // side)) for k in range(side * side)]
    random.Random(seed).shuffle(cells)
    robots = [{"id": i, "position": list(cells[i]), "radius": 0.2} for i in range(n)]
    return world_from_data({"arena": {"xmin": 0, "xmax": size, "ymin": 0, "ymax": size},
                            "robots": robots})  # fmt: skip


def run_case(fn: str, n: int) -> str:
    world = team_world(n)
    limits = RunLimits.for_team(n)
    source = UNIT.replace("{FN}", CALLS[fn])
    with Sandbox(world, **limits.sandbox_options()) as box:
        box.load("setup", "execute", source, robot_ids=[r.id for r in world.robots])
        state = _state(world)
        result = box.tick(state, ["setup"])["setup"]
        cpu = box.unit_times()["setup"]
    budget = limits.setup_budget_s
    detail = "" if result.ok else f" error={result.error}"
    return (f"case={fn} robots={n} cpu_s={cpu:.2f} setup_budget_s={budget:g} "
            f"ratio={cpu / budget:.2f} ok={result.ok}{detail}")  # fmt: skip


def _state(world: World) -> dict:
    """The dynamic state at time 0, as the executive sends it."""
    from lan2cb.behaviors.controller import Controller
    from lan2cb.sim import Simulator

    return dynamic_state(Simulator(world), Controller(world), [], compact=True)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, action="append", help="team size (repeatable)")
    parser.add_argument("--fn", choices=sorted(CALLS), action="append", help="default: both")
    args = parser.parse_args(argv)
    for n in args.robots or [1000, 3000, 10_000]:
        for fn in args.fn or sorted(CALLS, reverse=True):
            print(run_case(fn, n), flush=True)


if __name__ == "__main__":
    main()
