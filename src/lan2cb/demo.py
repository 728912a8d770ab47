"""The scripted demo scene: robots herd objects into a pen using only the behavior library.

It is the library driving the simulator directly (no LLM, no behavior tree): herd goals from
``goals.herd``, go-to commands, the controller, the safety shield, the simulator.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from .behaviors.commands import go_to
from .behaviors.controller import Controller
from .behaviors.goals import herd
from .behaviors.shield import Shield
from .sim import Simulator
from .world import World, load_world


def demo_world_path() -> Path:
    """Path of the packaged demo world (four robots, ten herdable objects, a pen)."""
    return Path(str(resources.files("lan2cb") / "examples" / "herd_pen.yaml"))


@dataclass
class HerdOutcome:
    """What a scripted herding run achieved."""

    success: bool
    time: float
    ticks: int
    inside: int
    total: int
    shield_interventions: int
    sim: Simulator


def run_herding(
    world: World,
    pen_id: int,
    *,
    max_time: float = 120.0,
    seed: int | None = None,
    on_tick: Callable[[float], None] | None = None,
) -> HerdOutcome:
    """Herd every herdable object into region ``pen_id`` with all robots; stop when all are inside.

    Args:
        world: the scene.
        pen_id: id of the target region.
        max_time: give up after this many simulated seconds.
        seed: simulator seed (default: the world's).
        on_tick: called with the simulated time after every tick (progress display).
    """
    sim = Simulator(world, seed=seed)
    controller = Controller(world)
    shield = Shield(world)
    pen = world.region(pen_id)
    herd_idx = np.array([i for i, o in enumerate(world.objects) if o.kind == "herdable"], dtype=int)
    ids = sim.robot_ids
    previous = np.zeros((len(ids), 2))
    interventions = 0
    r_a = world.herding.interaction_radius
    inside = 0
    while True:
        objs = sim.object_positions[herd_idx]
        outside = [tuple(p) for p in objs if not pen.contains(tuple(p))]
        inside = len(herd_idx) - len(outside)
        if not outside or sim.time >= max_time:
            break
        goals = herd(sim.robot_positions.tolist(), outside, pen.centroid, interaction_radius=r_a)
        for rid, goal in zip(ids, goals, strict=True):
            controller.set_command(rid, go_to(goal))
        desired = controller.velocities(sim.robot_positions)
        result = shield.filter(sim.robot_positions, desired, previous)
        interventions += int(np.count_nonzero(result.modified))
        sim.step(result.velocities)
        previous = result.velocities
        if on_tick is not None:
            on_tick(sim.time)
    return HerdOutcome(
        success=inside == len(herd_idx),
        time=sim.time,
        ticks=sim.tick,
        inside=inside,
        total=len(herd_idx),
        shield_interventions=interventions,
        sim=sim,
    )


def load_demo_world() -> World:
    """The packaged demo world."""
    return load_world(demo_world_path())
