"""Herding with the library: 4 robots drive 10 herdable objects into a pen within the time limit,
using only lib.goals.herd goals, go-to commands, the controller, the shield and the simulator."""

from __future__ import annotations

import numpy as np
import pytest

from lan2cb.demo import load_demo_world, run_herding
from lan2cb.world import world_from_data, world_to_data


def scattered_world(seed: int) -> dict:
    """The demo scene with the ten objects scattered over a 5 x 6 m field."""
    data = world_to_data(load_demo_world())
    rng = np.random.default_rng(seed)
    for obj in data["objects"]:
        obj["position"] = [float(rng.uniform(3.0, 8.0)), float(rng.uniform(2.5, 7.5))]
    return data


def test_demo_scene_is_herded_into_the_pen() -> None:
    outcome = run_herding(load_demo_world(), pen_id=0, max_time=60.0)
    assert outcome.success and outcome.inside == outcome.total == 10
    pen = load_demo_world().region(0)
    final = outcome.sim.object_positions
    assert all(pen.contains(tuple(p)) for p in final)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_scattered_flock_is_herded_within_time_limit(seed: int) -> None:
    world = world_from_data(scattered_world(seed))
    outcome = run_herding(world, pen_id=0, max_time=120.0)
    assert outcome.success, (
        f"only {outcome.inside}/{outcome.total} in the pen after {outcome.time:.0f} s"
    )
    # the shield kept robots apart throughout
    traj = outcome.sim.trajectory
    d = np.linalg.norm(traj.robots[:, :, None, :] - traj.robots[:, None, :, :], axis=-1)
    n = d.shape[1]
    assert d[:, ~np.eye(n, dtype=bool)].min() >= 0.35 - 1e-6


def test_without_robots_moving_nothing_is_herded() -> None:
    world = world_from_data(scattered_world(1))
    from lan2cb.sim import Simulator

    sim = Simulator(world)
    for _ in range(400):
        sim.step(np.zeros((4, 2)))
    pen = world.region(0)
    assert not any(pen.contains(tuple(p)) for p in sim.object_positions)
