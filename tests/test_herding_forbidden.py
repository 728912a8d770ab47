"""Herdable objects keep out of forbidden regions (world ``herding.avoid_forbidden``, default on),
and mission C12's oracle fails a run in which a sheep enters the pond (issue 22 item 4)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lan2cb.bench.oracle import judge_run, load_run
from lan2cb.mission import mission_from_data
from lan2cb.sim import Herd, Simulator
from lan2cb.world import world_from_data
from lan2cb.world.model import HerdingParams, Region, World

C12 = Path(__file__).resolve().parent.parent / "data" / "missions" / "C12_herd_around_pond"

POND_SHAPES = {
    "circle": {"circle": {"center": [8.0, 5.0], "radius": 1.5}},
    "polygon": {"polygon": [[7.0, 3.5], [9.0, 3.5], [9.0, 6.5], [7.0, 6.5]]},
}


def pond_world(avoid: bool | None, shape: dict[str, Any], forbidden: bool = True) -> World:
    """A 3 x 3 flock west of a pond, one robot west of the flock."""
    data: dict[str, Any] = {
        "arena": {"xmin": 0, "xmax": 20, "ymin": 0, "ymax": 10},
        "seed": 1,
        "robots": [{"id": 0, "position": [1.0, 5.0]}],
        "objects": [
            {"id": i, "kind": "herdable", "position": [3.0 + 0.3 * (i % 3), 4.7 + 0.3 * (i // 3)]}
            for i in range(9)
        ],
        "regions": [{"id": 0, "name": "pond", "forbidden": forbidden, **shape}],
    }
    if avoid is not None:
        data["herding"] = {"avoid_forbidden": avoid}
    return world_from_data(data)


def push_east(world: World, seconds: float = 30.0) -> tuple[Simulator, float]:
    """Drive the robot 1.5 m behind the flock's centre, pushing it east straight at the pond.

    Returns the simulator and the smallest distance of any object to region 0 over the run."""
    sim = Simulator(world)
    pond = world.region(0)
    closest = np.inf
    for _ in range(int(seconds / world.dt)):
        goal = sim.object_positions.mean(axis=0) - np.array([1.5, 0.0])
        v = goal - sim.robot_positions[0]
        n = float(np.hypot(*v))
        sim.step((v / n * min(1.0, 2.0 * n))[None] if n > 1e-9 else np.zeros((1, 2)))
        closest = min(closest, min(pond.distance(tuple(p)) for p in sim.object_positions))
    return sim, closest


@pytest.mark.parametrize("shape", sorted(POND_SHAPES))
def test_flock_pushed_at_a_pond_stays_out_by_default(shape: str) -> None:
    world = pond_world(None, POND_SHAPES[shape])
    assert world.herding.avoid_forbidden
    _, closest = push_east(world)
    assert closest > 0.3  # within 0.5 m they turn away; none comes near the water


@pytest.mark.parametrize("shape", sorted(POND_SHAPES))
def test_without_the_option_the_flock_walks_into_the_pond(shape: str) -> None:
    sim, closest = push_east(pond_world(False, POND_SHAPES[shape]))
    assert closest == 0.0
    assert sim.object_positions[:, 0].mean() > 10.0  # straight through, as over open ground


def test_a_region_that_is_not_forbidden_is_open_ground() -> None:
    _, closest = push_east(pond_world(True, POND_SHAPES["circle"], forbidden=False))
    assert closest == 0.0


def test_far_from_forbidden_regions_the_flock_moves_exactly_as_without_them() -> None:
    far = {"circle": {"center": [18.0, 9.0], "radius": 0.5}}
    with_pond, _ = push_east(pond_world(True, far), seconds=10.0)
    without, _ = push_east(pond_world(False, far), seconds=10.0)
    assert np.array_equal(with_pond.trajectory.objects, without.trajectory.objects)
    assert np.array_equal(with_pond.trajectory.robots, without.trajectory.robots)


def test_an_unalarmed_agent_at_the_edge_steps_out_and_never_in() -> None:
    pond = Region(id=0, forbidden=True, circle={"center": (0.0, 0.0), "radius": 1.0})
    herd = Herd(HerdingParams(graze_probability=1.0), 1, 1, 0.05, np.random.default_rng(0), [pond])
    agent = np.array([[1.2, 0.0]])
    for _ in range(40):
        agent = herd.step(agent, np.array([[50.0, 50.0]]))  # no robot near: unalarmed, grazing
        assert pond.distance(tuple(agent[0])) > 0.0
    assert pond.distance(tuple(agent[0])) >= 0.5 - 0.03  # pushed out to the edge of the radius


def test_an_agent_started_inside_walks_out() -> None:
    pond = Region(id=0, forbidden=True, polygon=[(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)])
    herd = Herd(HerdingParams(), 1, 1, 0.05, np.random.default_rng(0), [pond])
    agent = np.array([[1.7, 1.0]])
    for _ in range(40):
        agent = herd.step(agent, np.array([[50.0, 50.0]]))
    assert not pond.contains(tuple(agent[0]))


def test_the_option_is_documented_in_the_schema() -> None:
    props = HerdingParams.model_json_schema()["properties"]
    for name in ("avoid_forbidden", "forbidden_radius", "repulsion_forbidden"):
        assert props[name].get("description"), name
    assert props["avoid_forbidden"]["default"] is True


def c12_run(tmp_path: Path, avoid: bool) -> Any:
    """Mission C12 on its reference responses, with ``herding.avoid_forbidden`` set."""
    from lan2cb.llm import ScriptedProvider
    from lan2cb.planner.pipeline import run_mission
    from lan2cb.yamltext import read_yaml

    data = read_yaml(C12 / "mission.yaml")
    data["world"]["herding"] = {"avoid_forbidden": avoid}
    out = tmp_path / f"avoid-{avoid}"
    provider = ScriptedProvider(C12 / "reference.yaml")
    run_mission(mission_from_data(data, C12), provider, out, gif=False)
    return judge_run(C12 / "oracle.py", load_run(out))


def test_c12_oracle_fails_the_reference_plan_when_sheep_ignore_the_pond(tmp_path: Path) -> None:
    verdict = c12_run(tmp_path, avoid=False)
    assert not verdict.success
    assert "entered the pond" in verdict.reason


def test_c12_reference_plan_succeeds_with_the_option_written_out(tmp_path: Path) -> None:
    verdict = c12_run(tmp_path, avoid=True)
    assert verdict.success, verdict.reason


def test_world_text_says_when_herdable_objects_ignore_forbidden_regions() -> None:
    from lan2cb.prompts.world import describe_world

    default = describe_world(pond_world(None, POND_SHAPES["circle"]))
    assert "avoid_forbidden" not in default  # the default is in the knowledge base, not the text
    off = describe_world(pond_world(False, POND_SHAPES["circle"]))
    assert "herdable objects do not avoid FORBIDDEN regions" in off
    data: dict[str, Any] = {
        "arena": {"xmin": 0, "xmax": 10, "ymin": 0, "ymax": 10},
        "herding": {"forbidden_radius": 1.2},
        "robots": [{"id": 0, "position": [1.0, 1.0]}],
        "objects": [{"id": 0, "kind": "herdable", "position": [3.0, 3.0]}],
        "regions": [{"id": 0, "forbidden": True, **POND_SHAPES["circle"]}],
    }
    assert "within 1.2 m of them" in describe_world(world_from_data(data))
    data["objects"] = []
    assert "herdable" not in describe_world(world_from_data(data))
