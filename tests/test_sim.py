"""Simulator: determinism, robot kinematics, command safety, collisions, targets, trajectories."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
import shapely

from lan2cb.errors import Lan2cbError
from lan2cb.sim import CommandError, Simulator, Trajectory, UnknownIdError
from lan2cb.world.io import world_from_data
from lan2cb.world.model import World

ARENA = {"xmin": 0, "xmax": 10, "ymin": 0, "ymax": 10}


def make_world(**extra: Any) -> World:
    data: dict[str, Any] = {"arena": ARENA, "robots": [{"id": 0, "position": [1, 1]}]}
    data.update(extra)
    return world_from_data(data)


def herd_world(seed: int = 0) -> World:
    sheep = [
        {"id": 10 + i, "kind": "herdable", "position": [5 + 0.3 * (i % 4), 5 + 0.3 * (i // 4)]}
        for i in range(12)
    ]
    return make_world(
        robots=[{"id": 0, "position": [2, 5]}, {"id": 1, "position": [2, 6]}],
        objects=sheep,
        seed=seed,
    )


def run_towards(sim: Simulator, point: tuple[float, float], ticks: int) -> None:
    for _ in range(ticks):
        sim.step((np.asarray(point) - sim.robot_positions) * 2.0)


# -- determinism ---------------------------------------------------------------------------


def test_same_seed_gives_identical_trajectories() -> None:
    a, b = Simulator(herd_world()), Simulator(herd_world())
    run_towards(a, (5, 5), 100)
    run_towards(b, (5, 5), 100)
    assert a.trajectory == b.trajectory
    assert np.array_equal(a.trajectory.objects, b.trajectory.objects)


def test_different_seed_gives_different_herd_motion() -> None:
    a, b = Simulator(herd_world(), seed=1), Simulator(herd_world(), seed=2)
    run_towards(a, (5, 5), 100)
    run_towards(b, (5, 5), 100)
    assert np.array_equal(a.trajectory.robots, b.trajectory.robots)  # robots are deterministic
    assert not np.allclose(a.trajectory.objects, b.trajectory.objects)


def test_default_seed_is_the_world_seed() -> None:
    a, b = Simulator(herd_world(seed=7)), Simulator(herd_world(), seed=7)
    run_towards(a, (5, 5), 50)
    run_towards(b, (5, 5), 50)
    assert a.trajectory == b.trajectory


# -- kinematics and commands ---------------------------------------------------------------


def test_holonomic_speed_is_clamped_without_acceleration_limit() -> None:
    w = make_world(robots=[{"id": 0, "position": [5, 5], "max_speed": 0.8, "max_accel": 0.1}])
    sim = Simulator(w)
    sim.step(np.array([[10.0, 0.0]]))
    assert np.allclose(sim.robot_velocities, [[0.8, 0.0]])  # full speed at once
    assert np.allclose(sim.robot_positions, [[5 + 0.8 * w.dt, 5]])
    sim.step(np.array([[0.3, -0.4]]))  # below the limit: unchanged
    assert np.allclose(sim.robot_velocities, [[0.3, -0.4]])
    assert sim.robot_headings[0] == pytest.approx(math.atan2(-0.4, 0.3))
    sim.step(np.zeros((1, 2)))  # no command keeps the heading
    assert sim.robot_headings[0] == pytest.approx(math.atan2(-0.4, 0.3))


def test_unicycle_turn_rate_is_limited_and_it_never_reverses() -> None:
    w = make_world(
        robots=[
            {"id": 0, "position": [5, 5], "kind": "unicycle", "heading": 0.0, "max_turn_rate": 2.0}
        ]
    )
    sim = Simulator(w)
    limit = 2.0 * w.dt
    prev = float(sim.robot_headings[0])
    for _ in range(10):  # desired: straight behind
        sim.step(np.array([[-1.0, 0.0]]))
        h = float(sim.robot_headings[0])
        turn = abs((h - prev + math.pi) % (2 * math.pi) - math.pi)
        assert turn <= limit + 1e-12
        v = sim.robot_velocities[0]
        assert v @ np.array([math.cos(h), math.sin(h)]) >= -1e-12  # forward only
        prev = h
    assert turn == pytest.approx(limit)
    for _ in range(60):
        sim.step(np.array([[-1.0, 0.0]]))
    assert abs(abs(float(sim.robot_headings[0])) - math.pi) < 1e-9  # reached the direction
    assert np.allclose(sim.robot_velocities, [[-1.0, 0.0]], atol=1e-9)


def test_non_finite_commands_are_treated_as_zero() -> None:
    w = make_world(robots=[{"id": 0, "position": [5, 5]}, {"id": 1, "position": [6, 6]}])
    sim = Simulator(w)
    for bad in (np.nan, np.inf, -np.inf):
        sim.step(np.array([[bad, 0.5], [0.5, 0.0]]))
        assert np.isfinite(sim.robot_positions).all()
        assert np.array_equal(sim.robot_velocities[0], [0.0, 0.0])
        assert sim.robot_velocities[1, 0] == pytest.approx(0.5)


@pytest.mark.parametrize("bad", [np.zeros((2, 2)), np.zeros(2), np.zeros((1, 3)), [["a", "b"]]])
def test_wrong_command_shape_raises_value_error(bad: Any) -> None:
    sim = Simulator(make_world())
    with pytest.raises(ValueError, match=r"\(1, 2\)|numbers"):
        sim.step(bad)
    with pytest.raises(CommandError):
        sim.step(bad)


def test_state_arrays_are_read_only_and_not_mutated_in_place() -> None:
    sim = Simulator(make_world())
    before = sim.robot_positions
    with pytest.raises(ValueError):
        before[0, 0] = 3.0
    sim.step(np.array([[1.0, 0.0]]))
    assert np.array_equal(before, [[1, 1]])
    assert sim.tick == 1 and sim.time == pytest.approx(sim.dt)


def test_indices_and_unknown_ids() -> None:
    w = make_world(
        robots=[{"id": 4, "position": [1, 1]}, {"id": 2, "position": [2, 2]}],
        objects=[{"id": 9, "kind": "static", "position": [5, 5]}],
    )
    sim = Simulator(w)
    assert sim.robot_index(2) == 1 and sim.object_index(9) == 0
    with pytest.raises(KeyError):
        sim.robot_index(7)
    with pytest.raises(UnknownIdError, match="no object with id 3"):
        sim.object_index(3)


# -- collisions ----------------------------------------------------------------------------

OBSTACLES = [
    {"id": 0, "circle": {"center": [3, 7], "radius": 1.0}},
    {
        "id": 1,
        "polygon": [[6, 6], [8, 6], [8, 8.5], [7.5, 8.5], [7.5, 6.5], [6, 6.5]],
    },  # L, concave
    {"id": 2, "polygon": [[4, 2], [6, 2.5], [5, 4]]},
    {
        "id": 3,
        "circle": {"center": [9.5, 2], "radius": 0.3},
    },  # gap to the wall narrower than a robot
]


def collision_world(seed: int) -> World:
    rng = np.random.default_rng(seed)
    robots = []
    starts = [(1, 1), (1, 4), (2, 9), (5, 9), (9, 9), (9, 5), (6, 5), (8, 1)]
    for i, p in enumerate(starts):
        kind = "unicycle" if i % 3 == 0 else "holonomic"
        robots.append(
            {
                "id": i,
                "position": list(p),
                "kind": kind,
                "max_speed": 1.5,
                "heading": float(rng.uniform(-3, 3)),
            }
        )
    sheep = [
        {"id": 100 + i, "kind": "herdable", "position": [4.5 + 0.3 * (i % 3), 5.0 + 0.3 * (i // 3)]}
        for i in range(9)
    ]
    sheep.append(
        {"id": 200, "kind": "target", "position": [1, 2], "motion": {"velocity": [1.9, 0.7]}}
    )
    sheep.append(
        {
            "id": 201,
            "kind": "target",
            "position": [2, 4],
            "radius": 0.2,
            "motion": {"path": [[2, 4], [9, 9]]},
        }
    )
    return world_from_data(
        {"arena": ARENA, "robots": robots, "objects": sheep, "obstacles": OBSTACLES, "seed": seed}
    )


def assert_clear(sim: Simulator) -> None:
    w = sim.world
    geoms = [o.geometry for o in w.obstacles]
    for pos, radii in (
        (sim.robot_positions, sim.robot_radii),
        (sim.object_positions, sim.object_radii),
    ):
        if not len(pos):
            continue
        assert (pos[:, 0] >= w.arena.xmin + radii - 1e-9).all()
        assert (pos[:, 0] <= w.arena.xmax - radii + 1e-9).all()
        assert (pos[:, 1] >= w.arena.ymin + radii - 1e-9).all()
        assert (pos[:, 1] <= w.arena.ymax - radii + 1e-9).all()
        pts = shapely.points(pos)
        for g in geoms:
            assert not shapely.covers(g, pts).any()
            assert (shapely.distance(g, pts) >= radii - 1e-6).all()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_nothing_ever_enters_an_obstacle_or_leaves_the_arena(seed: int) -> None:
    sim = Simulator(collision_world(seed), record=False, coverage=False)
    rng = np.random.default_rng(100 + seed)
    goals = np.array([[3, 7], [7, 7], [5, 3], [9.9, 2], [0, 0], [10, 10], [7.8, 8.4], [9.9, 2]])
    n = len(sim.robot_ids)
    for t in range(400):
        if t % 50 == 0:
            goal = goals[rng.integers(0, len(goals), n)] + rng.normal(0, 0.3, (n, 2))
        cmd = (goal - sim.robot_positions) * 10.0 + rng.normal(0, 0.5, (n, 2))
        sim.step(cmd)
        assert_clear(sim)


@pytest.mark.parametrize("speed", [18.0, 20.0, 26.0])  # ends overlapping, on the edge, inside
def test_disc_pushed_out_of_polygon_to_nearest_side(speed: float) -> None:
    w = make_world(
        robots=[{"id": 0, "position": [4.0, 5.0], "radius": 0.2, "max_speed": speed}],
        obstacles=[{"id": 0, "polygon": [[5, 4], [7, 4], [7, 6], [5, 6]]}],
    )
    sim = Simulator(w)
    sim.step(np.array([[speed, 0.0]]))  # a 0.9 to 1.3 m jump in one tick
    assert sim.robot_positions[0, 0] == pytest.approx(4.8, abs=1e-6)
    assert sim.robot_positions[0, 1] == pytest.approx(5.0)


def test_static_objects_never_move() -> None:
    w = make_world(objects=[{"id": 3, "kind": "static", "position": [0.02, 9.99], "radius": 0.3}])
    sim = Simulator(w)
    for _ in range(5):
        sim.step(np.array([[0.0, 1.0]]))
    assert np.array_equal(sim.object_positions, [[0.02, 9.99]])


# -- targets -------------------------------------------------------------------------------


def test_path_target_loops_at_its_speed() -> None:
    square = [[2, 2], [4, 2], [4, 4], [2, 4]]
    w = make_world(
        objects=[
            {
                "id": 5,
                "kind": "target",
                "position": [2, 2],
                "motion": {"path": square, "speed": 1.0},
            }
        ]
    )
    sim = Simulator(w)
    ticks = round(1.0 / w.dt)
    for _ in range(ticks):
        sim.step(np.zeros((1, 2)))
    assert np.allclose(sim.object_positions[0], [3, 2], atol=1e-9)
    for _ in range(2 * ticks):
        sim.step(np.zeros((1, 2)))
    assert np.allclose(sim.object_positions[0], [4, 3], atol=1e-9)
    for _ in range(6 * ticks):  # 9 m in all: one 8 m lap and 1 m
        sim.step(np.zeros((1, 2)))
    assert np.allclose(sim.object_positions[0], [3, 2], atol=1e-9)
    speeds = np.hypot(*sim.object_velocities[0])
    assert speeds == pytest.approx(1.0)


def test_path_target_ping_pongs_and_starts_at_nearest_path_point() -> None:
    w = make_world(
        objects=[
            {
                "id": 5,
                "kind": "target",
                "position": [3, 2.5],
                "motion": {"path": [[2, 2], [6, 2]], "speed": 2.0, "loop": False},
            }
        ]
    )
    sim = Simulator(w)
    assert np.allclose(sim.object_positions[0], [3, 2])
    xs = []
    for _ in range(round(4.0 / w.dt)):  # 8 m: 3 -> 6 -> 2 -> 3
        sim.step(np.zeros((1, 2)))
        xs.append(sim.object_positions[0, 0])
    assert max(xs) == pytest.approx(6.0) and min(xs) == pytest.approx(2.0)
    assert sim.object_positions[0, 0] == pytest.approx(3.0)
    assert np.allclose(sim.object_positions[:, 1], 2.0)


def test_velocity_target_bounces_off_walls_and_obstacles() -> None:
    w = make_world(
        objects=[
            {"id": 5, "kind": "target", "position": [8, 5], "motion": {"velocity": [2.0, 0.0]}}
        ],
        obstacles=[{"id": 0, "polygon": [[3, 4], [4, 4], [4, 6], [3, 6]]}],
    )
    sim = Simulator(w)
    xs = []
    for _ in range(round(6.0 / w.dt)):
        sim.step(np.zeros((1, 2)))
        xs.append(sim.object_positions[0, 0])
    assert max(xs) == pytest.approx(9.9, abs=1e-9)  # the wall minus the 0.1 m radius
    assert min(xs) == pytest.approx(4.1, abs=1e-6)  # the obstacle's right side plus radius
    assert np.allclose(sim.object_positions[:, 1], 5.0)
    assert np.allclose(sim.object_velocities[0], [2.0, 0.0])  # moving right again after 12 m


# -- trajectory ----------------------------------------------------------------------------


def test_trajectory_records_initial_state_and_every_kth_tick(tmp_path: Any) -> None:
    sim = Simulator(herd_world(), record_every=3)
    run_towards(sim, (5, 5), 10)
    traj = sim.trajectory
    assert len(traj) == 4  # ticks 0, 3, 6, 9
    assert np.allclose(traj.times, [0, 3 * sim.dt, 6 * sim.dt, 9 * sim.dt])
    assert traj.robots.shape == (4, 2, 2) and traj.headings.shape == (4, 2)
    assert traj.objects.shape == (4, 12, 2)
    assert np.array_equal(traj.robots[0], [[2, 5], [2, 6]])
    assert traj.robot_ids == [0, 1] and traj.object_ids == list(range(10, 22))


def test_trajectory_save_load_round_trip(tmp_path: Any) -> None:
    sim = Simulator(herd_world())
    run_towards(sim, (5, 5), 300)  # past the first buffer growth
    path = sim.trajectory.save(tmp_path / "traj.npz")
    loaded = Trajectory.load(path)
    assert loaded == sim.trajectory
    assert loaded.dt == sim.dt
    assert np.array_equal(loaded.objects, sim.trajectory.objects)
    with np.load(path, allow_pickle=False) as data:
        assert set(data.files) >= {"times", "robots", "headings", "objects"}


def test_trajectory_load_rejects_other_files(tmp_path: Any) -> None:
    p = tmp_path / "x.npz"
    np.savez_compressed(p, a=np.zeros(3))
    with pytest.raises(Lan2cbError, match="not a trajectory"):
        Trajectory.load(p)
    with pytest.raises(Lan2cbError):
        Trajectory.load(tmp_path / "missing.npz")


def test_no_recording_when_disabled() -> None:
    sim = Simulator(make_world(), record=False)
    sim.step(np.zeros((1, 2)))
    assert len(sim.trajectory) == 0
    with pytest.raises(Lan2cbError):
        Simulator(make_world(), record_every=0)


def test_objects_too_close_to_a_wall_are_settled_at_start() -> None:
    w = make_world(objects=[{"id": 3, "kind": "herdable", "position": [0.02, 5.0], "radius": 0.2}])
    sim = Simulator(w)
    assert np.allclose(sim.object_positions, [[0.2, 5.0]])
    assert np.allclose(sim.trajectory.objects[0], [[0.2, 5.0]])
