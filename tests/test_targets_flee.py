"""Reactive targets: flee robots within a radius, get caught, head for a goal region."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lan2cb.bench.oracle import Run, judge_run
from lan2cb.errors import ValidationError
from lan2cb.mission import load_mission
from lan2cb.prompts.world import describe_world
from lan2cb.sim import Simulator
from lan2cb.world import world_from_data, world_json_schema
from lan2cb.world.model import TargetMotion, World

ARENA = {"xmin": 0, "xmax": 10, "ymin": 0, "ymax": 10}
GATE = {"id": 1, "name": "gate", "circle": {"center": [8, 5], "radius": 0.5}}
FLEE = {"radius": 2.0, "speed": 0.8}


def make_world(motion: dict[str, Any], robots: list[list[float]], **extra: Any) -> World:
    return world_from_data(
        {
            "arena": ARENA,
            "robots": [{"id": i, "position": p} for i, p in enumerate(robots)],
            "objects": [{"id": 0, "kind": "target", "position": [2, 5], "motion": motion}],
            "regions": [GATE],
            **extra,
        }
    )


def run(sim: Simulator, seconds: float, command: Any = None) -> np.ndarray:
    """Target positions after every tick, (ticks, 2); ``command(sim)`` gives robot velocities."""
    out = []
    n = len(sim.world.robots)
    for _ in range(round(seconds / sim.dt)):
        sim.step(np.zeros((n, 2)) if command is None else command(sim))
        out.append(sim.object_positions[0].copy())
    return np.array(out)


def test_goal_region_target_heads_for_the_region_and_waits_there() -> None:
    sim = Simulator(make_world({"goal_region": 1, "speed": 0.5, "flee": FLEE}, [[9, 9.5]]))
    pos = run(sim, 16.0)
    assert np.allclose(pos[round(4.0 / sim.dt) - 1], [4, 5])  # 0.5 m/s straight east
    assert np.allclose(pos[-1], [8, 5]) and sim.world.region(1).contains(tuple(pos[-1]))
    assert not sim.object_velocities.any()


def test_a_near_robot_makes_the_target_flee_at_its_speed_then_it_resumes() -> None:
    # A robot stands 1.5 m east of the target's way: the target flees west at 0.8 m/s, away
    # from it, as long as the robot is within 2 m; once out of range it heads east again.
    sim = Simulator(make_world({"goal_region": 1, "speed": 0.5, "flee": FLEE}, [[3.5, 5]]))
    sim.step(np.zeros((1, 2)))
    v = sim.object_velocities[0]
    assert np.allclose(v, [-0.8, 0.0])
    pos = run(sim, 3.0)
    assert (np.hypot(*(pos - [3.5, 5]).T) >= 1.45).all()
    assert np.allclose(np.hypot(*sim.object_velocities[0]), 0.5)  # out of range: heading east
    assert sim.object_velocities[0][0] > 0


def test_fleeing_target_stays_in_the_arena_and_slides_along_the_wall() -> None:
    w = make_world({"goal_region": 1, "speed": 0.5, "flee": FLEE}, [[3.0, 5.2]])
    sim = Simulator(w)

    def chase(s: Simulator) -> np.ndarray:  # 0.5 m/s towards the target: it keeps fleeing
        d = s.object_positions[0] - s.robot_positions[0]
        return (0.5 * d / np.hypot(*d)).reshape(1, 2)

    pos = run(sim, 12.0, chase)
    r = w.objects[0].radius
    assert (pos >= r - 1e-9).all() and (pos <= 10 - r + 1e-9).all()
    assert pos[-1][0] == pytest.approx(r)  # pinned against the west wall, still moving along it


def test_a_robot_within_the_capture_radius_stops_the_target_for_good() -> None:
    motion = {"goal_region": 1, "speed": 0.5, "flee": FLEE, "capture_radius": 0.4}
    sim = Simulator(make_world(motion, [[2.3, 5]]))
    sim.step(np.zeros((1, 2)))
    caught_at = sim.object_positions[0].copy()
    assert np.allclose(caught_at, [2, 5]) and not sim.object_velocities.any()
    # The robot leaves; the target stays where it was caught.
    pos = run(sim, 5.0, lambda s: np.array([[1.0, 0.0]]))
    assert (pos == caught_at).all()


def test_an_idle_robot_far_away_lets_the_target_reach_its_goal() -> None:
    motion = {"goal_region": 1, "speed": 0.5, "flee": FLEE, "capture_radius": 0.4}
    sim = Simulator(make_world(motion, [[9, 1]]))
    pos = run(sim, 14.0)
    assert sim.world.region(1).contains(tuple(pos[-1]))


def test_reactive_path_target_returns_to_its_path_and_goes_on() -> None:
    path = [[2, 5], [8, 5]]
    motion = {"path": path, "speed": 0.5, "loop": False, "at_end": "stop", "flee": FLEE}
    sim = Simulator(make_world(motion, [[3.5, 6.2]]))

    def leave_at_2s(s: Simulator) -> np.ndarray:  # the robot walks off north after 2 s
        return np.array([[0.0, 1.0 if s.time >= 2.0 else 0.0]])

    pos = run(sim, 30.0, leave_at_2s)
    assert (pos[:, 1] < 5 - 0.05).any()  # it was pushed off its path
    assert np.allclose(pos[-1], [8, 5], atol=1e-9)  # and still finished the path
    assert not sim.object_velocities.any()


def test_plain_targets_ignore_robots() -> None:
    motion = {"path": [[2, 5], [8, 5]], "speed": 0.5, "loop": False}
    near = Simulator(make_world(motion, [[2.2, 5]]))
    far = Simulator(make_world(motion, [[9, 9]]))
    assert near._targets is not None and near._targets.reactive is None
    assert (run(near, 5.0) == run(far, 5.0)).all()


@pytest.mark.parametrize(
    ("motion", "message"),
    [
        ({"velocity": [0.1, 0], "flee": FLEE}, "need a 'path' or 'goal_region'"),
        ({"velocity": [0.1, 0], "capture_radius": 0.3}, "need a 'path' or 'goal_region'"),
        ({"goal_region": 1, "path": [[1, 1], [2, 2]]}, "exactly one of 'path', 'velocity'"),
        ({"goal_region": 1, "flee": {"radius": 2.0}}, "speed"),
        ({"goal_region": 1, "capture_radius": 0}, "greater than 0"),
    ],
)
def test_bad_reactive_options_are_errors(motion: dict[str, Any], message: str) -> None:
    with pytest.raises(ValidationError, match=message):
        make_world(motion, [[9, 9]])


def test_goal_region_must_exist() -> None:
    with pytest.raises(ValidationError, match="no region 7"):
        make_world({"goal_region": 7}, [[9, 9]])


def test_flee_options_are_frozen_and_in_the_schema() -> None:
    m = TargetMotion.model_validate({"goal_region": 1, "flee": FLEE})
    with pytest.raises(ValueError):
        m.flee.radius = 5.0  # type: ignore[union-attr,misc]
    text = str(world_json_schema())
    assert "capture_radius" in text and "flee" in text and "1 - distance/radius" in text


def test_world_text_describes_the_reaction() -> None:
    motion = {"goal_region": 1, "speed": 0.5, "flee": FLEE, "capture_radius": 0.4}
    text = describe_world(make_world(motion, [[9, 9]]))
    line = next(x for x in text.splitlines() if x.startswith("object 0 "))
    assert "heads straight for region 1" in line and "0.5 m/s" in line
    assert "flees robots closer than 2 m at 0.8 m/s" in line
    assert "within 0.4 m" in line and "stops for good" in line
    plain = describe_world(make_world({"path": [[2, 5], [8, 5]]}, [[9, 9]]))
    assert "flees" not in plain and "caught" not in plain


def test_c13_idle_robots_let_the_runner_reach_the_gate_and_the_oracle_fails_the_run() -> None:
    folder = Path(__file__).resolve().parent.parent / "data" / "missions" / "C13_intercept_runner"
    mission = load_mission(folder)
    sim = Simulator(mission.world)
    zeros = np.zeros((len(mission.world.robots), 2))
    for _ in range(round(30.0 / mission.world.dt)):
        sim.step(zeros)
    assert mission.world.region(1).contains(tuple(sim.object_positions[0]))
    verdict = judge_run(folder / "oracle.py", Run(mission, sim.trajectory, events=[], tree=None))
    assert not verdict.success
    assert "the runner reached the gate at t = 2" in verdict.reason
