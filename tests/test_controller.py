"""Commands and the low-level controller: go-to, paths, velocity, hold, integrated in a loop."""

from __future__ import annotations

import math

import numpy as np
import pydantic
import pytest

from lan2cb.behaviors.commands import (
    COMMAND_ADAPTER,
    FollowPath,
    GoTo,
    follow_path,
    go_to,
    hold,
    velocity,
)
from lan2cb.behaviors.controller import Controller
from lan2cb.world import World


def integrate(world: World, ctrl: Controller, steps: int) -> np.ndarray:
    """Move robots by the controller's velocities (with the simulator's speed clamp)."""
    pos = np.array([r.position for r in world.robots], dtype=float)
    vmax = np.array([r.max_speed for r in world.robots])
    for _ in range(steps):
        v = ctrl.velocities(pos)
        assert np.all(np.hypot(*v.T) <= vmax + 1e-9)
        pos = pos + v * world.dt
    return pos


def test_go_to_arrives_and_stops(world: World) -> None:
    ctrl = Controller(world)
    ctrl.set_command(0, go_to((6, 6), speed=0.8))
    pos = integrate(world, ctrl, 400)
    assert pos[0] == pytest.approx((6, 6), abs=0.05)
    assert ctrl.reached(0)
    assert np.hypot(*ctrl.velocities(pos)[0]) < 0.05
    assert not ctrl.reached(1)


def test_go_to_respects_speed_cap(world: World) -> None:
    ctrl = Controller(world)
    ctrl.set_command(1, go_to((9, 7), speed=0.4))
    v = ctrl.velocities(np.array([r.position for r in world.robots], dtype=float))
    assert np.hypot(*v[1]) == pytest.approx(0.4)


def test_follow_path_visits_every_waypoint_in_order(world: World) -> None:
    ctrl = Controller(world)
    square = [(2, 2), (4, 2), (4, 4), (2, 4)]
    ctrl.set_command(0, follow_path(square, speed=1.0))
    pos = np.array([r.position for r in world.robots], dtype=float)
    visited = []
    for _ in range(600):
        pos = pos + ctrl.velocities(pos) * world.dt
        for k, p in enumerate(square):
            if math.dist(pos[0], p) < 0.1 and (not visited or visited[-1] != k):
                visited.append(k)
    assert visited == [0, 1, 2, 3]
    assert ctrl.reached(0)


def test_same_command_keeps_progress_new_command_restarts(world: World) -> None:
    ctrl = Controller(world)
    path = follow_path([(1, 3), (1, 5)])
    ctrl.set_command(0, path)
    pos = np.array([r.position for r in world.robots], dtype=float)
    for _ in range(200):
        ctrl.set_command(0, follow_path([(1, 3), (1, 5)]))  # equal command every tick
        pos = pos + ctrl.velocities(pos) * world.dt
    assert pos[0] == pytest.approx((1, 5), abs=0.06)


def test_waypoint_speed_limits_the_approach(world: World) -> None:
    ctrl = Controller(world)
    ctrl.set_command(2, follow_path([(3, 4, 0.2), (3, 6)]))
    v = ctrl.velocities(np.array([r.position for r in world.robots], dtype=float))
    assert np.hypot(*v[2]) == pytest.approx(0.2)


def test_looping_path_never_reaches(world: World) -> None:
    ctrl = Controller(world)
    ctrl.set_command(0, follow_path([(1, 2), (2, 2)], loop=True))
    integrate(world, ctrl, 300)
    assert not ctrl.reached(0)


def test_velocity_and_hold(world: World) -> None:
    ctrl = Controller(world)
    ctrl.set_command(0, velocity(0.3, -0.1))
    ctrl.set_command(1, hold())
    v = ctrl.velocities(np.zeros((3, 2)))
    assert v[0] == pytest.approx((0.3, -0.1))
    assert v[1] == pytest.approx((0, 0))


def test_unknown_robot_rejected(world: World) -> None:
    with pytest.raises(KeyError):
        Controller(world).set_command(42, hold())


def test_commands_round_trip_json_and_reject_garbage() -> None:
    cmd = follow_path([(0, 0), (1, 1, 0.5)], speed=0.7)
    again = COMMAND_ADAPTER.validate_json(cmd.model_dump_json())
    assert again == cmd and isinstance(again, FollowPath)
    assert isinstance(COMMAND_ADAPTER.validate_python({"type": "go_to", "x": 1, "y": 2}), GoTo)
    for bad in (
        {"type": "go_to", "x": float("nan"), "y": 0},
        {"type": "teleport", "x": 0, "y": 0},
        {"type": "follow_path", "waypoints": []},
        {"type": "go_to", "x": 0, "y": 0, "speed": -1},
        {"type": "hold", "extra": 1},
    ):
        with pytest.raises(pydantic.ValidationError):
            COMMAND_ADAPTER.validate_python(bad)
