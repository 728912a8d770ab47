"""The world model: loading, saving, schema, and the exact messages for bad worlds."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
import shapely
import yaml

from lan2cb.errors import ValidationError
from lan2cb.world import World, load_world, save_world, world_from_data, world_json_schema


def problems(data: Any) -> list[str]:
    with pytest.raises(ValidationError) as info:
        world_from_data(data)
    return [str(p) for p in info.value.problems]


def test_valid_world_loads(world: World) -> None:
    assert [r.id for r in world.robots] == [0, 1, 2]
    assert world.region(0).name == "pen"
    assert world.forbidden_regions == [world.region(1)]
    assert world.robots[0].max_speed == 1.0 and world.robots[0].kind == "holonomic"


def test_geometry_helpers(world: World) -> None:
    pen, lake = world.region(0), world.region(1)
    assert pen.contains((8.5, 6.0)) and not pen.contains((9.5, 6.0))
    assert pen.distance((10.0, 6.0)) == pytest.approx(1.0)
    assert pen.area == pytest.approx(math.pi)
    assert lake.centroid == pytest.approx((5.0, 2.5))
    assert lake.area == pytest.approx(2.0)
    assert lake.distance((5.0, 4.0)) == pytest.approx(1.0)
    pts = lake.boundary_points(6)
    assert len(pts) == 6 and all(
        lake.geometry.exterior.distance(shapely.Point(p)) < 1e-9 for p in pts
    )
    assert pen.bounds == pytest.approx((7, 5, 9, 7))


def test_yaml_round_trip(world: World, tmp_path: Path) -> None:
    path = tmp_path / "w.yaml"
    save_world(world, path)
    assert load_world(path) == world


def test_mission_file_with_inline_and_referenced_world(world_data: dict, tmp_path: Path) -> None:
    (tmp_path / "m1").mkdir()
    (tmp_path / "m1" / "mission.yaml").write_text(yaml.safe_dump({"id": "x", "world": world_data}))
    assert len(load_world(tmp_path / "m1").robots) == 3
    (tmp_path / "world.yaml").write_text(yaml.safe_dump(world_data))
    (tmp_path / "m2.yaml").write_text(yaml.safe_dump({"id": "y", "world": "world.yaml"}))
    assert len(load_world(tmp_path / "m2.yaml").robots) == 3


def test_unknown_field_and_negative_speed(world_data: dict) -> None:
    world_data["robots"][1]["max_speed"] = -1
    world_data["robots"][2]["speeed"] = 2
    assert problems(world_data) == [
        "robots[1].max_speed: must be greater than 0 (got -1)",
        "robots[2].speeed: unknown field",
    ]


def test_field_and_scene_problems_in_one_pass(world_data: dict) -> None:
    """The README's example: scene problems come with the field problems, among the items that
    validated (robots 1 and 2 have bad fields, so only robot 0 is placed)."""
    world_data["robots"][1]["max_speed"] = -1
    world_data["robots"][2]["speeed"] = 2
    world_data["regions"][0]["circle"]["center"] = [9.5, 6]
    world_data["robots"][0]["position"] = [7.2, 2.0]
    world_data["robots"][2]["id"] = 0
    assert problems(world_data) == [
        "robots[1].max_speed: must be greater than 0 (got -1)",
        "robots[2].speeed: unknown field",
        "robots[2].id: duplicate id 0 (also robots[0])",  # read from the invalid item
        "regions[0]: region 0 lies (partly) outside the arena",
        "robots[0].position: robot 0 at (7.2, 2) is inside obstacle 0",
    ]


def test_duplicate_ids(world_data: dict) -> None:
    world_data["robots"][2]["id"] = 0
    world_data["regions"][1]["id"] = 0
    assert problems(world_data) == [
        "robots[2].id: duplicate id 0 (also robots[0])",
        "regions[1].id: duplicate id 0 (also regions[0])",
    ]


def test_region_outside_arena(world_data: dict) -> None:
    world_data["regions"][0]["circle"]["center"] = [9.5, 6]
    assert problems(world_data) == ["regions[0]: region 0 lies (partly) outside the arena"]


def test_robot_inside_obstacle_and_outside_arena(world_data: dict) -> None:
    world_data["robots"][0]["position"] = [7.2, 2.0]
    world_data["robots"][1]["position"] = [12, 1]
    assert problems(world_data) == [
        "robots[0].position: robot 0 at (7.2, 2) is inside obstacle 0",
        "robots[1].position: robot 1 at (12, 1) is not inside the arena (radius 0.15 m)",
    ]


def test_robot_in_forbidden_region_and_overlap(world_data: dict) -> None:
    world_data["robots"][0]["position"] = [5, 2.5]
    world_data["robots"][2]["position"] = [2.1, 1]
    assert problems(world_data) == [
        "robots[0].position: robot 0 at (5, 2.5) starts inside forbidden region 1",
        "robots[2].position: robot 2 overlaps robot 1 (centres 0.1 m apart)",
    ]


@pytest.mark.parametrize(
    ("mutate", "expected"),
    [
        (
            lambda d: d["arena"].update(xmax=-1),
            "arena: xmax (-1.0) must be greater than xmin (0.0)",
        ),
        (
            lambda d: d["regions"][0].update(polygon=[[0, 0], [1, 0], [0, 1]]),
            "regions[0]: give exactly one of 'circle' or 'polygon'",
        ),
        (
            lambda d: d["regions"][1].update(polygon=[[4, 2], [6, 3], [6, 2], [4, 3]]),
            "regions[1]: polygon is not simple (its edges cross or it has no area)",
        ),
        (
            lambda d: d["objects"][0].update(kind="target"),
            "objects[0]: a target needs 'motion' (a path or a velocity)",
        ),
        (
            lambda d: d["objects"][0].update(kind="ghost"),
            "objects[0].kind: must be 'herdable', 'target' or 'static' (got 'ghost')",
        ),
        (
            lambda d: d["robots"][0].update(position=[1, "a"]),
            "robots[0].position[1]: must be a valid number, unable to parse string as a number (got 'a')",
        ),
        (lambda d: d["robots"][0].pop("position"), "robots[0].position: required field is missing"),
        (
            lambda d: d.update(robots=[]),
            "robots: List should have at least 1 item after validation, not 0",
        ),
        (lambda d: d.update(dt=0), "dt: must be greater than 0 (got 0)"),
    ],
)
def test_structural_messages(world_data: dict, mutate: Any, expected: str) -> None:
    mutate(world_data)
    assert problems(world_data) == [expected]


def test_load_names_the_file_and_yaml_errors(tmp_path: Path, world_data: dict) -> None:
    bad = tmp_path / "bad.yaml"
    world_data["robots"][0]["radius"] = 0
    bad.write_text(yaml.safe_dump(world_data))
    with pytest.raises(ValidationError) as info:
        load_world(bad)
    assert [str(p) for p in info.value.problems] == [
        f"{bad}: robots[0].radius: must be greater than 0 (got 0)"
    ]
    broken = tmp_path / "broken.yaml"
    broken.write_text("arena: {xmin: 0\nrobots: [")
    with pytest.raises(ValidationError) as info:
        load_world(broken)
    assert str(info.value).startswith(f"{broken}: line ")
    with pytest.raises(ValidationError, match="file not found"):
        load_world(tmp_path / "missing.yaml")


def test_json_schema_describes_the_model() -> None:
    schema = world_json_schema()
    assert schema["title"] == "lan2cb world"
    assert {"arena", "robots", "objects", "regions", "obstacles"} <= set(schema["properties"])
    assert schema["$defs"]["Robot"]["additionalProperties"] is False
