"""Herdable objects follow the Strombom et al. (2014) model: flee, cohere, graze, repel."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from lan2cb.sim import Herd, Simulator, herding
from lan2cb.world.io import world_from_data
from lan2cb.world.model import HerdingParams, World


def flock_world(
    sheep: list[tuple[float, float]], robots: list[tuple[float, float]], **herding_params: Any
) -> World:
    return world_from_data(
        {
            "arena": {"xmin": 0, "xmax": 40, "ymin": 0, "ymax": 40},
            "robots": [{"id": i, "position": list(p)} for i, p in enumerate(robots)],
            "objects": [
                {"id": 100 + i, "kind": "herdable", "position": list(p)}
                for i, p in enumerate(sheep)
            ],
            "herding": herding_params,
        }
    )


def grid(n: int, x0: float, y0: float, spacing: float) -> list[tuple[float, float]]:
    side = int(np.ceil(np.sqrt(n)))
    return [(x0 + spacing * (i % side), y0 + spacing * (i // side)) for i in range(n)]


def spread(points: np.ndarray) -> float:
    """Mean distance to the centroid (m)."""
    return float(np.hypot(*(points - points.mean(axis=0)).T).mean())


def min_gap(sim: Simulator) -> float:
    return float(np.hypot(*(sim.object_positions - sim.robot_positions[0]).T).min())


def approach_then_wait(sim: Simulator, stop_x: float, wait_ticks: int) -> tuple[float, float]:
    """Drive robot 0 in +x at 0.8 m/s up to ``stop_x``, then hold; min gaps (m) then and after."""
    while sim.robot_positions[0, 0] < stop_x:
        sim.step(np.array([[0.8, 0.0]]))
    arrived = min_gap(sim)
    for _ in range(wait_ticks):
        sim.step(np.zeros((1, 2)))
    return arrived, min_gap(sim)


def test_flock_flees_an_approaching_robot() -> None:
    sim = Simulator(flock_world(grid(9, 20, 20, 0.5), [(12, 20.5)]), seed=3)
    arrived, later = approach_then_wait(sim, 17.0, 100)
    assert arrived < 5.0
    assert later > arrived + 1.5  # the flock ran away from the robot
    assert later > 6.0  # until (almost) out of detection range r_s = 6.5 m
    centre = sim.object_positions.mean(axis=0)
    assert centre[0] > 20.5 + 2.0  # pushed in +x, away from the robot
    assert abs(centre[1] - 20.5) < 1.5


def test_flock_does_not_flee_without_robot_repulsion() -> None:
    # Control for the test above: with rho_s = 0 the flock only drifts (noise + cohesion).
    sim = Simulator(flock_world(grid(9, 20, 20, 0.5), [(12, 20.5)], repulsion_robots=0.0), seed=3)
    arrived, later = approach_then_wait(sim, 17.0, 100)
    assert later < arrived + 1.0


@pytest.mark.parametrize(("n_neighbors", "factor"), [(9, 0.9), (29, 0.4)])
def test_scattered_alarmed_flock_coheres(n_neighbors: int, factor: float) -> None:
    rng = np.random.default_rng(0)
    sheep = [tuple(p) for p in rng.uniform(15, 25, (30, 2))]
    # A distant robot alarms everyone (r_s = 100 m): nearly parallel repulsion, so what changes
    # the spread is attraction to the local centre of mass of the n nearest neighbours.
    world = flock_world(sheep, [(0.5, 0.5)], detection_radius=100.0, n_neighbors=n_neighbors)
    sim = Simulator(world, seed=1)
    before = spread(sim.object_positions)
    for _ in range(200):
        sim.step(np.zeros((1, 2)))
    assert sim.herd_alarmed.all()
    assert spread(sim.object_positions) < factor * before


def test_unalarmed_agents_stay_nearly_still() -> None:
    sheep = grid(16, 20, 20, 0.5)  # spaced beyond r_a: no repulsion
    sim = Simulator(flock_world(sheep, [(2, 2)]), seed=5)
    start = sim.object_positions.copy()
    ticks = 200  # 10 s
    for _ in range(ticks):
        sim.step(np.zeros((1, 2)))
    assert not sim.herd_alarmed.any()
    moved = np.hypot(*(sim.object_positions - start).T)
    # At most one 0.005 m grazing step per tick, taken with probability ~2.5 % per tick.
    assert moved.max() <= ticks * 0.1 * sim.dt + 1e-12
    assert moved.mean() < 0.1
    assert moved.max() > 0.0  # they do graze


def test_grazing_probability_per_tick() -> None:
    p = HerdingParams(graze_probability=0.3)
    herd = Herd(p, 2000, 1, 0.05, np.random.default_rng(0))
    assert herd.graze_chance == pytest.approx(1 - 0.7**0.5)
    agents = np.column_stack((np.arange(2000) * 1.0, np.zeros(2000)))  # 1 m apart
    moved = herd.step(agents, np.array([[1e4, 1e4]])) - agents
    frac = np.mean(np.hypot(*moved.T) > 0)
    assert frac == pytest.approx(herd.graze_chance, abs=0.03)
    assert np.allclose(np.hypot(*moved.T)[np.hypot(*moved.T) > 0], p.graze_speed * 0.05)


def test_unalarmed_close_agents_repel() -> None:
    sim = Simulator(flock_world([(20, 20), (20.05, 20)], [(2, 2)], graze_probability=0.0))
    for _ in range(20):
        sim.step(np.zeros((1, 2)))
    d = np.hypot(*(sim.object_positions[0] - sim.object_positions[1]))
    assert d >= 0.2  # pushed beyond the interaction radius r_a
    assert d < 0.3  # and then they stop


def test_alarmed_agent_moves_at_speed_away_from_robot() -> None:
    sim = Simulator(flock_world([(20, 20)], [(18, 20)], noise=0.0, speed=0.4))
    sim.step(np.zeros((1, 2)))
    assert np.allclose(sim.object_velocities[0], [0.4, 0.0])


def test_dense_and_tree_neighbour_search_agree(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(2)
    agents = rng.uniform(0, 4, (60, 2))
    robots = rng.uniform(0, 8, (5, 2))
    out = []
    for limit in (10**6, 0):  # dense path, then k-d tree path
        monkeypatch.setattr(herding, "_DENSE_MAX", limit)
        herd = Herd(HerdingParams(), 60, 5, 0.05, np.random.default_rng(9))
        out.append([herd.step(agents, robots) for _ in range(3)])
    assert np.allclose(out[0], out[1], atol=1e-12)


def test_large_flock_scales_and_flees() -> None:
    sheep = [tuple(p) for p in np.random.default_rng(1).uniform(15, 25, (300, 2))]
    shift = []
    for robot in ((12.0, 20.0), (39.0, 39.0)):  # near the flock's -x side, then far away
        sim = Simulator(flock_world(sheep, [robot]), seed=0, record=False)
        start = sim.object_positions[:, 0].mean()
        for _ in range(60):
            sim.step(np.zeros((1, 2)))
        shift.append(sim.object_positions[:, 0].mean() - start)
    assert shift[0] > 0.15
    assert abs(shift[1]) < 0.02, shift
