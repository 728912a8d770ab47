"""Path targets that stop at the end of an open path (``at_end: stop``), and ``at_end`` checks."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from lan2cb.cli import app
from lan2cb.errors import ValidationError
from lan2cb.sim import Simulator
from lan2cb.world import load_world, save_world, world_from_data, world_json_schema
from lan2cb.world.model import TargetMotion, World

ARENA = {"xmin": 0, "xmax": 10, "ymin": 0, "ymax": 10}
PATH = [[2, 2], [4, 2], [4, 3]]  # 3 m long


def target(position: list[float], **motion: Any) -> dict[str, Any]:
    return {"id": 5, "kind": "target", "position": position, "motion": motion}


def make_world(*objects: dict[str, Any]) -> World:
    return world_from_data(
        {"arena": ARENA, "robots": [{"id": 0, "position": [9, 9]}], "objects": list(objects)}
    )


def run(sim: Simulator, seconds: float) -> tuple[np.ndarray, np.ndarray]:
    """Object positions and velocities after every tick: (ticks, M, 2) arrays."""
    pos, vel = [], []
    for _ in range(round(seconds / sim.dt)):
        sim.step(np.zeros((1, 2)))
        pos.append(sim.object_positions.copy())
        vel.append(sim.object_velocities.copy())
    return np.array(pos), np.array(vel)


def test_stopping_target_reaches_the_last_point_and_stays() -> None:
    w = make_world(target([2, 2], path=PATH, speed=1.0, loop=False, at_end="stop"))
    sim = Simulator(w)
    pos, vel = run(sim, 6.0)
    t = (np.arange(len(pos)) + 1) * w.dt
    before = t < 3.0 - 1e-9
    # On the way: 1 m/s along the path (2 m along x, then up).
    assert np.allclose(np.hypot(*vel[before, 0].T), 1.0)
    assert np.allclose(pos[np.isclose(t, 1.0), 0], [3, 2])
    assert np.allclose(pos[np.isclose(t, 2.5), 0], [4, 2.5])
    # From t = 3 s on: at the last point (up to the rounding of the arc sum), then exactly there
    # with velocity exactly 0, for good.
    assert np.allclose(pos[~before, 0], [4, 3], atol=1e-9)
    later = t > 3.1
    assert (pos[later, 0] == pos[-1, 0]).all() and np.allclose(pos[-1, 0], [4, 3], atol=1e-12)
    assert not vel[later].any()
    assert sim.object_velocities[0].tolist() == [0.0, 0.0]


def test_stopping_target_starts_at_its_nearest_path_point() -> None:
    mid = make_world(target([4.5, 2.5], path=PATH, speed=2.0, loop=False, at_end="stop"))
    sim = Simulator(mid)
    assert np.allclose(sim.object_positions[0], [4, 2.5])  # 2.5 m along the path
    pos, vel = run(sim, 1.0)
    assert np.allclose(pos[-1, 0], [4, 3]) and not vel[-1].any()
    at_end = make_world(target([4, 3.2], path=PATH, loop=False, at_end="stop"))
    pos, vel = run(Simulator(at_end), 1.0)
    assert np.allclose(pos[:, 0], [4, 3]) and not vel.any()


def test_reverse_is_the_default_ping_pong() -> None:
    default = make_world(target([3, 2.5], path=[[2, 2], [6, 2]], speed=2.0, loop=False))
    explicit = make_world(
        target([3, 2.5], path=[[2, 2], [6, 2]], speed=2.0, loop=False, at_end="reverse")
    )
    assert default.objects[0].motion.at_end == "reverse"  # type: ignore[union-attr]
    pos, _ = run(Simulator(default), 4.0)  # 8 m: 3 -> 6 -> 2 -> 3
    pos2, _ = run(Simulator(explicit), 4.0)
    assert np.array_equal(pos, pos2)
    assert pos[:, 0, 0].max() == pytest.approx(6.0) and pos[:, 0, 0].min() == pytest.approx(2.0)
    assert pos[-1, 0, 0] == pytest.approx(3.0)


def test_mixed_targets_move_together() -> None:
    square = [[2, 5], [4, 5], [4, 7], [2, 7]]
    objs = [
        target([2, 5], path=square, speed=1.0),
        target([6, 2], path=[[6, 2], [8, 2]], speed=1.0, loop=False),
        target([6, 4], path=[[6, 4], [8, 4]], speed=1.0, loop=False, at_end="stop"),
        target([6, 6], velocity=[0.5, 0.0]),
        target([7, 8], path=[[6, 8], [8, 8]], speed=1.0, loop=False, at_end="stop"),
    ]
    for k, o in enumerate(objs):
        o["id"] = k
    sim = Simulator(make_world(*objs))
    pos, vel = run(sim, 3.0)
    assert np.allclose(pos[-1, 0], [4, 6])  # looping: 3 m around the square
    assert np.allclose(pos[-1, 1], [7, 2])  # ping-pong: 2 m out, 1 m back
    assert np.allclose(pos[-1, 2], [8, 4]) and not vel[-1, 2].any()  # stopped after 2 m
    assert np.allclose(pos[-1, 3], [7.5, 6])
    assert np.allclose(pos[-1, 4], [8, 8]) and not vel[-1, 4].any()  # started half-way


def test_at_end_stop_needs_an_open_path() -> None:
    with pytest.raises(ValueError, match="'at_end: stop' needs 'loop: false'"):
        TargetMotion(path=[(0, 0), (1, 0)], at_end="stop")
    with pytest.raises(ValidationError) as info:
        make_world(target([2, 2], path=PATH, loop=True, at_end="stop"))
    assert [str(p) for p in info.value.problems] == [
        "objects[0].motion: 'at_end: stop' needs 'loop: false': a looping path has no end to stop at"
    ]
    with pytest.raises(ValidationError) as info:
        make_world(target([2, 2], velocity=[1, 0], at_end="stop"))
    assert [str(p) for p in info.value.problems] == [
        "objects[0].motion: 'at_end: stop' needs a 'path'; a 'velocity' target never ends"
    ]
    with pytest.raises(ValidationError) as info:
        make_world(target([2, 2], path=PATH, loop=False, at_end="halt"))
    assert [str(p) for p in info.value.problems] == [
        "objects[0].motion.at_end: must be 'reverse' or 'stop' (got 'halt')"
    ]
    # 'reverse' is fine either way (it only matters without 'loop').
    assert TargetMotion(path=[(0, 0), (1, 0)], at_end="reverse").loop


def test_at_end_is_in_the_schema_and_round_trips(tmp_path: Path) -> None:
    prop = world_json_schema()["$defs"]["TargetMotion"]["properties"]["at_end"]
    assert prop["enum"] == ["reverse", "stop"] and prop["default"] == "reverse"
    assert "loop: false" in prop["description"]
    result = CliRunner().invoke(app, ["schema"])
    assert result.exit_code == 0
    assert "at_end" in json.loads(result.stdout)["$defs"]["TargetMotion"]["properties"]
    w = make_world(target([2, 2], path=PATH, loop=False, at_end="stop"))
    save_world(w, tmp_path / "w.yaml")
    assert load_world(tmp_path / "w.yaml") == w
