"""The command line, end to end through typer's CliRunner."""

from __future__ import annotations

import json
from pathlib import Path

import yaml
from typer.testing import CliRunner

from lan2cb.cli import app
from lan2cb.demo import demo_world_path

runner = CliRunner()


def test_validate_ok() -> None:
    result = runner.invoke(app, ["validate", str(demo_world_path())])
    assert result.exit_code == 0, result.output
    assert "ok:" in result.output and "4 robots" in result.output


def test_validate_broken_world_prints_each_problem(tmp_path: Path, world_data: dict) -> None:
    world_data["robots"][1]["max_speed"] = -1
    world_data["robots"][2]["speeed"] = 2
    bad = tmp_path / "broken.yaml"
    bad.write_text(yaml.safe_dump(world_data))
    result = runner.invoke(app, ["validate", str(bad)])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert lines == [
        f"error: {bad}: robots[1].max_speed: must be greater than 0 (got -1)",
        f"error: {bad}: robots[2].speeed: unknown field",
    ]
    assert "Traceback" not in result.output


def test_validate_scene_problems(tmp_path: Path, world_data: dict) -> None:
    world_data["robots"][0]["position"] = [7.2, 2.0]
    world_data["regions"][0]["circle"]["center"] = [9.5, 6]
    bad = tmp_path / "scene.yaml"
    bad.write_text(yaml.safe_dump(world_data))
    result = runner.invoke(app, ["validate", str(bad)])
    assert result.exit_code == 2
    assert f"error: {bad}: regions[0]: region 0 lies (partly) outside the arena" in result.stderr
    assert (
        f"error: {bad}: robots[0].position: robot 0 at (7.2, 2) is inside obstacle 0"
        in result.stderr
    )


def test_validate_missing_file(tmp_path: Path) -> None:
    result = runner.invoke(app, ["validate", str(tmp_path / "nope.yaml")])
    assert result.exit_code == 2
    assert "file not found" in result.stderr


def test_schema(tmp_path: Path) -> None:
    result = runner.invoke(app, ["schema"])
    assert result.exit_code == 0
    assert json.loads(result.stdout)["title"] == "lan2cb world"
    out = tmp_path / "s.json"
    assert runner.invoke(app, ["schema", "--out", str(out)]).exit_code == 0
    assert "robots" in json.loads(out.read_text())["properties"]


def test_demo_writes_picture_and_trajectory(tmp_path: Path) -> None:
    result = runner.invoke(app, ["demo", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "success: 10/10" in result.output
    png = tmp_path / "demo.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from lan2cb.sim import Trajectory

    traj = Trajectory.load(tmp_path / "trajectory.npz")
    assert traj.robots.shape[1] == 4 and traj.objects.shape[1] == 10


def test_demo_bad_pen(tmp_path: Path) -> None:
    result = runner.invoke(app, ["demo", "--out", str(tmp_path), "--pen", "9"])
    assert result.exit_code == 2
    assert "no region with id 9" in result.stderr
