"""``lan2cb validate``: whole missions (the model ``run`` uses), field and scene problems in one
pass, and plan folders given directly or through their mission folder."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import pytest
import yaml
from typer.testing import CliRunner

from lan2cb.cli import app
from lan2cb.errors import ValidationError
from lan2cb.mission import load_mission
from lan2cb.validate import is_mission_data, validate_path
from lan2cb.world import world_from_data

ROOT = Path(__file__).resolve().parent.parent
PLANS = ROOT / "examples" / "plans"
runner = CliRunner()


def _mission(tmp_path: Path, world: Any, **fields: Any) -> Path:
    folder = tmp_path / "M1"
    folder.mkdir()
    data = {"id": "M1", "category": "A", "description": "go", "world": world, **fields}
    (folder / "mission.yaml").write_text(yaml.safe_dump(data))
    return folder


def _errors(path: Path) -> list[str]:
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    return result.stderr.strip().splitlines()


def test_mission_ok_says_mission(tmp_path: Path, world_data: dict) -> None:
    folder = _mission(tmp_path, world_data, limits={"max_time": 30})
    for path in (folder, folder / "mission.yaml"):
        result = runner.invoke(app, ["validate", str(path)])
        assert result.exit_code == 0, result.output
        assert result.stdout.strip() == (
            f"ok: {path}: mission 'M1' (category A, max_time 30 s), world with 3 robots, "
            "1 object, 2 regions, 1 obstacle"
        )


def test_mission_fields_are_checked_as_run_checks_them(tmp_path: Path, world_data: dict) -> None:
    folder = _mission(tmp_path, world_data, limts={"max_time": 5}, category="Z")
    file = folder / "mission.yaml"
    expected = [
        f"error: {file}: category: must be 'A', 'B' or 'C' (got 'Z')",
        f"error: {file}: limts: unknown field",
    ]
    assert _errors(folder) == expected
    assert _errors(file) == expected
    with pytest.raises(ValidationError) as info:  # what run loads
        load_mission(folder)
    assert [f"error: {p}" for p in info.value.problems] == expected


def test_field_and_scene_problems_in_one_pass(tmp_path: Path, world_data: dict) -> None:
    world_data["robots"][2]["id"] = 0  # duplicate id ...
    world_data["regions"][0]["colour"] = "red"  # ... while a region has a bad field
    world_data["regions"][1]["polygon"] = [[4, 2], [16, 2], [16, 3], [4, 3]]  # outside the arena
    world_data["robots"][1]["max_speed"] = -1  # a bad robot is left out of the scene checks
    world_data["robots"][1]["position"] = [7.2, 2.0]
    file = _mission(tmp_path, world_data) / "mission.yaml"
    assert _errors(file) == [
        f"error: {file}: world.robots[1].max_speed: must be greater than 0 (got -1)",
        f"error: {file}: world.regions[0].colour: unknown field",
        f"error: {file}: world.robots[2].id: duplicate id 0 (also robots[0])",
        f"error: {file}: world.regions[1]: region 1 lies (partly) outside the arena",
    ]


def test_world_scene_checks_skip_what_did_not_validate(world_data: dict) -> None:
    world_data["arena"]["xmax"] = -1  # no arena: no containment checks, the rest still run
    world_data["robots"][2]["position"] = [2.1, 1]
    world_data["obstacles"][0]["id"] = "x"
    with pytest.raises(ValidationError) as info:
        world_from_data(world_data)
    assert [str(p) for p in info.value.problems] == [
        "arena: xmax (-1.0) must be greater than xmin (0.0)",
        "obstacles[0].id: must be a valid integer, unable to parse string as an integer (got 'x')",
        "robots[2].position: robot 2 overlaps robot 1 (centres 0.1 m apart)",
    ]


def test_referenced_world_problems_name_the_world_file(tmp_path: Path, world_data: dict) -> None:
    world_data["robots"][0]["speeed"] = 1
    (tmp_path / "w.yaml").write_text(yaml.safe_dump(world_data))
    (tmp_path / "m.yaml").write_text(yaml.safe_dump({"id": "m", "world": "w.yaml", "x": 1}))
    assert _errors(tmp_path / "m.yaml") == [
        f"error: {tmp_path / 'w.yaml'}: robots[0].speeed: unknown field",
        f"error: {tmp_path / 'm.yaml'}: x: unknown field",
    ]


@pytest.mark.parametrize("name", sorted(p.name for p in PLANS.iterdir() if p.is_dir()))
def test_plan_folder_and_its_mission_folder(name: str) -> None:
    for path in (PLANS / name / "plan", PLANS / name):
        result = runner.invoke(app, ["validate", str(path)])
        assert result.exit_code == 0, result.output
        assert result.stdout.startswith(f"ok: {path}: mission '{name}'")
        assert "; plan: tree of" in result.stdout and "code units" in result.stdout


def test_plan_folder_problems_and_a_plan_without_mission(tmp_path: Path) -> None:
    copy = tmp_path / "p"
    shutil.copytree(PLANS / "herd_switch_pen", copy)
    (copy / "plan" / "node1_execute.py").write_text("import os\n")
    errors = _errors(copy / "plan")
    assert errors and all(str(copy / "plan" / "node1_execute.py") in e for e in errors)
    mission = copy / "mission.yaml"
    mission.write_text(mission.read_text().replace("category: C", "category: Z"))
    both = _errors(copy)  # the mission's problem and the plan's, in one pass
    assert both == [f"error: {mission}: category: must be 'A', 'B' or 'C' (got 'Z')", *errors]
    (copy / "mission.yaml").unlink()
    assert _errors(copy / "plan") == [
        f"error: {copy / 'plan'}: a plan folder is checked against its mission, but its parent "
        "folder has no mission.yaml"
    ]
    assert _errors(tmp_path) == [
        f"error: {tmp_path}: not a mission folder (no mission.yaml) nor a plan folder (no bt.json)"
    ]


def test_mission_or_world() -> None:
    assert is_mission_data({"id": "a", "world": {}}) and is_mission_data({"id": "a"})
    assert is_mission_data({"limts": 1, "description": "x"})
    assert not is_mission_data({"arena": {}, "robots": []}) and not is_mission_data([1])
    assert not is_mission_data({"world": {}, "arena": {}})
    assert validate_path(ROOT / "data" / "missions" / "A01_visit_gather_enclose").startswith("ok: ")


def test_a_bad_unit_or_tree_file_given_alone_is_one_line(tmp_path: Path) -> None:
    unit = tmp_path / "node1_execute.py"
    unit.mkdir()  # a folder named as a unit
    assert _errors(unit) == [f"error: {unit}: is a folder, not a file"]
    unit.rmdir()
    unit.write_bytes(b"def execute(state, lib, memory):\n    return {}  # \xff\n")
    assert _errors(unit) == [
        f"error: {unit}: not UTF-8 text (byte 0xff at line 2, byte offset 50); save the file as UTF-8"
    ]
    unit.write_text("   \n")
    assert _errors(unit) == [f"error: {unit}: the file has only whitespace"]
    tree = tmp_path / "bt.json"
    tree.mkdir()
    assert _errors(tree) == [f"error: {tree}: is a folder, not a file"]
    tree.rmdir()
    tree.write_text('{"idx": 0,')  # the parser's problem names the file too
    (line,) = _errors(tree)
    assert line.startswith(f"error: {tree}: line 1, column 1: ")
