"""Commands and the low-level controller: go-to, paths, velocity, hold, integrated in a loop."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pydantic
import pytest

from lan2cb.behaviors.commands import (
    COMMAND_ADAPTER,
    FollowPath,
    GoTo,
    follow_path,
    go_to,
    go_to_each,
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


def _circle(n: int = 500, moved: int | None = None) -> list[tuple[float, float]]:
    points = [(5 + 2 * math.cos(i * 0.0125), 4 + 2 * math.sin(i * 0.0125)) for i in range(n)]
    if moved is not None:
        points[moved] = (points[moved][0] + 0.01, points[moved][1])
    return points


def _walk(world: World, ctrl: Controller, pos: np.ndarray, steps: int, again: object) -> np.ndarray:
    """Move robot 0 for ``steps`` ticks, giving it ``again`` (a command) before each one."""
    for _ in range(steps):
        ctrl.set_command(0, again)  # type: ignore[arg-type]
        pos = pos + ctrl.velocities(pos) * world.dt
    return pos


def test_the_same_command_object_keeps_progress_without_comparing(
    world: World, monkeypatch: pytest.MonkeyPatch
) -> None:
    ctrl = Controller(world)
    path = follow_path(_circle(), speed=0.4)
    pos = np.array([r.position for r in world.robots], dtype=float)
    pos[0] = (7.0, 4.0)  # on the first waypoint

    def no_deep_comparison(self: object, other: object) -> bool:
        raise AssertionError("the same object must not be compared field by field")

    ctrl.set_command(0, path)
    monkeypatch.setattr(FollowPath, "__eq__", no_deep_comparison)
    pos = _walk(world, ctrl, pos, 60, path)
    monkeypatch.undo()
    assert ctrl.command(0) is path
    assert math.dist(pos[0], (7.0, 4.0)) > 0.8  # progress along the circle was kept
    # an equal command built again (another object) keeps progress too
    before = ctrl.velocities(pos)[0]
    ctrl.set_command(0, follow_path(_circle(), speed=0.4))
    assert ctrl.command(0) is path
    assert ctrl.velocities(pos)[0] == pytest.approx(before)


@pytest.mark.parametrize(
    "changed",
    [
        lambda: follow_path(_circle(moved=250), speed=0.4),  # one point moved
        lambda: follow_path(_circle(), speed=0.5),  # another speed
    ],
    ids=["point_moved", "speed_changed"],
)
def test_a_changed_long_command_restarts_from_the_first_waypoint(
    world: World, changed: Callable[[], FollowPath]
) -> None:
    ctrl = Controller(world)
    path = follow_path(_circle(), speed=0.4)
    pos = np.array([r.position for r in world.robots], dtype=float)
    pos[0] = (7.0, 4.0)
    ctrl.set_command(0, path)
    pos = _walk(world, ctrl, pos, 60, path)
    new = changed()
    ctrl.set_command(0, new)
    assert ctrl.command(0) is new
    v = ctrl.velocities(pos)[0]
    back = np.array((7.0, 4.0)) - pos[0]
    assert float(np.dot(v, back)) > 0.9 * np.hypot(*v) * np.hypot(*back)  # heads to waypoint 0


def test_a_driven_robot_is_done_only_with_its_own_nodes_command(world: World) -> None:
    ctrl = Controller(world)
    pos = np.array([r.position for r in world.robots], dtype=float)
    assert ctrl.done_flags(pos) == [True, True, True]  # nobody drives them: holds are done
    ctrl.drive([0, 1], 7)
    assert ctrl.done_flags(pos) == [False, False, True]  # node 7 has not commanded them yet
    assert not ctrl.is_done(0, pos[0]) and ctrl.driver(0) == 7
    ctrl.set_command(0, hold(), issuer=7)
    ctrl.hold_all([1])  # the executive's hold (a fault, no execute unit): nobody's command
    assert ctrl.done_flags(pos) == [True, False, True] and ctrl.issuer(1) == -1
    ctrl.release([0, 1], 7)
    assert ctrl.done_flags(pos) == [True, True, True]
    # a new start of a node with the same robots: the commands of the earlier start do not count
    ctrl.drive([0], 8)
    assert ctrl.done_flags(pos)[0] is False
    team = go_to_each([0], [pos[0].tolist()])
    ctrl.set_team(team, issuer=8)
    assert ctrl.done_flags(pos)[0] is True
    ctrl.release([0], 9)  # another node's release leaves node 8's robot alone
    assert ctrl.driver(0) == 8
