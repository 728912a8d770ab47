"""The fleet file (issue 11): loading, defaults, one-line problems, DDS topic names, schema."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from lan2cb.errors import ValidationError
from lan2cb.ros2.fleet import (
    Fleet,
    RobotMap,
    Transform,
    check_fleet,
    dds_topic,
    fleet_json_schema,
    load_fleet,
)
from lan2cb.world import World, load_world

ROOT = Path(__file__).resolve().parents[1]
HERD_PEN_WORLD = ROOT / "src" / "lan2cb" / "examples" / "herd_pen.yaml"
HERD_PEN_FLEET = ROOT / "examples" / "fleets" / "herd_pen_fleet.yaml"

GOOD: dict[str, Any] = {
    "robots": {
        0: {"namespace": "robot0", "kind": "holonomic"},
        1: {"namespace": "robot1", "kind": "holonomic"},
        2: {"namespace": "robot2", "kind": "holonomic"},
    },
    "objects": {0: {"topic": "/vrpn/sheep0/pose", "message": "pose_stamped"}},
}


def write(tmp_path: Path, data: Any) -> Path:
    path = tmp_path / "fleet.yaml"
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data), encoding="utf-8")
    return path


def problems(tmp_path: Path, data: Any, world: World | None = None) -> list[str]:
    path = write(tmp_path, data)
    with pytest.raises(ValidationError) as info:
        load_fleet(path, world)
    lines = [str(p) for p in info.value.problems]
    assert all("\n" not in line and line.startswith(f"{path}: ") for line in lines)
    return [line.removeprefix(f"{path}: ") for line in lines]


def with_robot(**fields: Any) -> dict[str, Any]:
    data = json.loads(json.dumps(GOOD))  # deep copy; keys become strings, which load as ints
    data["robots"]["0"].update(fields)
    return data


def test_good_file_loads_with_defaults(tmp_path: Path, world: World) -> None:
    fleet = load_fleet(write(tmp_path, GOOD), world)
    assert fleet.domain == 0
    assert set(fleet.robots) == {0, 1, 2}
    r = fleet.robots[0]
    assert (r.namespace, r.kind, r.command_topic) == ("robot0", "holonomic", "cmd_vel")
    assert (r.pose.source, r.pose.resolved_topic, r.pose.message) == ("odom", "odom", "odometry")
    assert fleet.objects[0].message == "pose_stamped"
    assert fleet.transform == Transform(x=0, y=0, yaw=0)
    assert (fleet.qos.commands.reliability, fleet.qos.commands.depth) == ("reliable", 10)
    assert (fleet.qos.poses.reliability, fleet.qos.poses.depth) == ("best_effort", 5)
    assert (fleet.stale_pose_s, fleet.start_timeout_s) == (0.5, 10.0)
    assert check_fleet(fleet, world) == []


def test_example_fleet_fits_herd_pen_world() -> None:
    world = load_world(HERD_PEN_WORLD)
    fleet = load_fleet(HERD_PEN_FLEET, world)
    assert check_fleet(fleet, world) == []
    assert fleet.pose_topic(1) == "rt/robot1/odometry/filtered"
    assert fleet.pose_topic(2) == "rt/vrpn/robot2/pose"
    assert fleet.robots[2].pose.message == "pose_stamped"
    assert fleet.object_topic(9) == "rt/vrpn/sheep9/pose"


@pytest.mark.parametrize(
    ("fields", "expected"),
    [
        (
            {"comand_topic": "x"},
            "robots[0].comand_topic: unknown field (did you mean 'command_topic'?)",
        ),
        ({"kind": "legged"}, "robots[0].kind: must be 'holonomic' or 'unicycle' (got 'legged')"),
        (
            {"namespace": "1robot"},
            "robots[0].namespace: namespace token '1robot' must not start with a digit",
        ),
        (
            {"namespace": "robot-0"},
            "robots[0].namespace: namespace may only contain letters, digits",
        ),
        ({"namespace": "a//b"}, "robots[0].namespace: namespace must not contain an empty token"),
        ({"command_topic": "cmd vel"}, "robots[0].command_topic: topic name may only contain"),
        ({"pose": {"source": "mocap"}}, "robots[0].pose: a mocap pose source needs a 'topic'"),
        ({"pose": {"source": "gps"}}, "robots[0].pose.source: must be 'odom' or 'mocap'"),
    ],
)
def test_bad_robot_field(tmp_path: Path, fields: dict[str, Any], expected: str) -> None:
    lines = problems(tmp_path, with_robot(**fields))
    assert len(lines) == 1 and lines[0].startswith(expected), lines


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ({"stale_pose_s": -0.1}, "stale_pose_s: must be greater than 0 (got -0.1)"),
        ({"start_timeout_s": 0}, "start_timeout_s: must be greater than 0 (got 0)"),
        ({"domain": 233}, "domain: must be less than or equal to 232 (got 233)"),
        ({"domain": -1}, "domain: must be greater than or equal to 0 (got -1)"),
        ({"qos": {"poses": {"depth": 0}}}, "qos.poses.depth: must be greater than or equal to 1"),
        ({"qos": {"commands": {"reliability": "sometimes"}}}, "qos.commands.reliability: must be"),
        ({"transform": {"yaw": ".nan"}}, "transform.yaw: "),
        ({"domian": 3}, "domian: unknown field (did you mean 'domain'?)"),
        ({"robots": {}}, "robots: "),
        ({"robots": {"r0": {"namespace": "a", "kind": "unicycle"}}}, "robots[r0]: id must be"),
        ({"objects": {0: {"topic": "/a"}}}, "objects[0].message: required field is missing"),
    ],
)
def test_bad_top_level_field(tmp_path: Path, change: dict[str, Any], expected: str) -> None:
    lines = problems(tmp_path, {**GOOD, **change})
    assert len(lines) == 1 and lines[0].startswith(expected), lines


def test_every_problem_is_listed(tmp_path: Path) -> None:
    lines = problems(tmp_path, {**with_robot(kind="x", namespace="9"), "domain": 999})
    assert [line.split(":")[0] for line in lines] == [
        "domain",
        "robots[0].namespace",
        "robots[0].kind",
    ]


def test_duplicate_command_topic(tmp_path: Path) -> None:
    data = with_robot(command_topic="/robot1/cmd_vel")
    assert problems(tmp_path, data) == [
        "robots[1].command_topic: DDS topic 'rt/robot1/cmd_vel' is also used by "
        "robots[0].command_topic"
    ]


def test_duplicate_topic_in_code_is_found_by_check_fleet(world: World) -> None:
    fleet = Fleet.model_validate(GOOD)
    fleet.robots[2] = RobotMap(namespace="robot0", kind="holonomic")  # shares robot 0's topics
    found = [str(p) for p in check_fleet(fleet, world, file="f.yaml")]
    assert found == [
        "f.yaml: robots[2].command_topic: DDS topic 'rt/robot0/cmd_vel' is also used by "
        "robots[0].command_topic",
        "f.yaml: robots[2].pose.topic: DDS topic 'rt/robot0/odom' is also used by "
        "robots[0].pose.topic",
    ]


def test_fleet_against_world(tmp_path: Path, world: World) -> None:
    data = json.loads(json.dumps(GOOD))
    del data["robots"]["2"]
    data["robots"]["7"] = {"namespace": "robot7", "kind": "holonomic"}
    data["robots"]["1"]["kind"] = "unicycle"
    data["objects"] = {"5": {"topic": "sheep5/pose", "message": "odometry"}}
    assert problems(tmp_path, data, world) == [
        "robots[1].kind: is 'unicycle' but world robot 1 is 'holonomic'",
        "robots[7]: the world has no robot 7 (0, 1, 2)",
        "robots: world robot 2 has no entry",
        "objects[5]: the world has no object 5 (0)",
        "objects: world object 0 (herdable) has no pose topic",
    ]


def test_yaml_syntax_error_names_the_line(tmp_path: Path) -> None:
    text = "domain: 0\nrobots:\n  0: {namespace: robot0, kind: holonomic\n"
    (line,) = problems(tmp_path, text)
    assert line.startswith("line 4, column 1: YAML syntax error")


def test_not_a_mapping_and_missing_file(tmp_path: Path) -> None:
    assert problems(tmp_path, "- just\n- a list\n") == ["expected a mapping with 'robots'"]
    with pytest.raises(ValidationError, match=r"nope\.yaml: file not found"):
        load_fleet(tmp_path / "nope.yaml")


def test_dds_topic_names() -> None:
    assert dds_topic("cmd_vel", "robot1") == "rt/robot1/cmd_vel"
    assert dds_topic("cmd_vel", "/fleet/robot1") == "rt/fleet/robot1/cmd_vel"
    assert dds_topic("/vrpn/robot1/pose", "robot1") == "rt/vrpn/robot1/pose"
    assert dds_topic("odom") == "rt/odom"
    fleet = Fleet.model_validate(
        {
            "robots": {
                0: {"namespace": "/robot0", "kind": "unicycle"},
                1: {
                    "namespace": "lab/robot1",
                    "kind": "holonomic",
                    "command_topic": "base/cmd_vel",
                    "pose": {"source": "mocap", "topic": "/vrpn/robot1/pose"},
                },
            },
            "objects": {3: {"topic": "ball/odom", "message": "odometry"}},
        }
    )
    assert fleet.robots[0].namespace == "robot0"
    assert fleet.command_topic(0) == "rt/robot0/cmd_vel"
    assert fleet.pose_topic(0) == "rt/robot0/odom"
    assert fleet.command_topic(1) == "rt/lab/robot1/base/cmd_vel"
    assert fleet.pose_topic(1) == "rt/vrpn/robot1/pose"
    assert fleet.object_topic(3) == "rt/ball/odom"


def test_transform_convention() -> None:
    t = Transform(x=1.0, y=2.0, yaw=math.pi / 2)
    assert t.to_world(1.0, 0.0, 0.0) == pytest.approx((1.0, 3.0, math.pi / 2))
    assert t.to_fleet(*t.to_world(0.3, -0.7, 0.2)) == pytest.approx((0.3, -0.7, 0.2))
    assert Transform().to_world(4.0, 5.0, 1.0) == (4.0, 5.0, 1.0)


def test_json_schema() -> None:
    schema = fleet_json_schema()
    json.dumps(schema)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert schema["type"] == "object" and schema["required"] == ["robots"]
    props = schema["properties"]
    assert {"domain", "robots", "objects", "transform", "qos", "stale_pose_s"} <= set(props)
    assert props["domain"]["minimum"] == 0 and props["domain"]["maximum"] == 232
    assert props["robots"]["additionalProperties"]["$ref"] == "#/$defs/RobotMap"
    robot = schema["$defs"]["RobotMap"]
    assert robot["additionalProperties"] is False
    assert set(robot["required"]) == {"namespace", "kind"}
    assert robot["properties"]["kind"]["enum"] == ["holonomic", "unicycle"]
    assert all("description" in p for p in robot["properties"].values())


def test_fleet_module_does_not_import_cyclonedds() -> None:
    code = "import sys, lan2cb.ros2.fleet; assert 'cyclonedds' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


# -- lan2cb validate FLEET.yaml, lan2cb schema --fleet ---------------------------------------

A01 = ROOT / "data" / "missions" / "A01_visit_gather_enclose"


def test_validate_fleet_file_through_the_cli() -> None:
    from typer.testing import CliRunner

    from lan2cb.cli import app

    runner = CliRunner()
    ok = runner.invoke(app, ["validate", str(HERD_PEN_FLEET)])
    assert ok.exit_code == 0, ok.output
    assert "fleet file for 4 robots, 10 objects on DDS domain 0" in ok.output
    matched = runner.invoke(
        app, ["validate", str(HERD_PEN_FLEET), "--against", str(HERD_PEN_WORLD)]
    )
    assert matched.exit_code == 0 and "matches" in matched.output, matched.output
    wrong = runner.invoke(app, ["validate", str(HERD_PEN_FLEET), "--against", str(A01)])
    assert wrong.exit_code == 2
    lines = wrong.output.strip().splitlines()
    assert "robots: world robot 4 has no entry" in wrong.output
    assert all(line.startswith(f"error: {HERD_PEN_FLEET}: ") for line in lines), lines
    assert "Traceback" not in wrong.output
    not_fleet = runner.invoke(app, ["validate", str(HERD_PEN_WORLD), "--against", str(A01)])
    assert not_fleet.exit_code == 2 and "--against is only for a fleet file" in not_fleet.output


def test_validate_bad_fleet_file_one_line_each(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from lan2cb.cli import app

    bad = tmp_path / "fleet.yaml"
    bad.write_text(
        "domain: 300\nrobots:\n  0: {namespace: 0robot, kind: holonomik}\n  1: {namespce: r1}\n",
        encoding="utf-8",
    )
    result = CliRunner().invoke(app, ["validate", str(bad)])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) >= 4 and all(line.startswith(f"error: {bad}: ") for line in lines), lines
    assert any("domain" in line for line in lines)
    assert any("did you mean 'namespace'" in line for line in lines), lines


def test_schema_fleet_through_the_cli(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from lan2cb.cli import app

    out = tmp_path / "fleet.schema.json"
    result = CliRunner().invoke(app, ["schema", "--fleet", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert json.loads(out.read_text(encoding="utf-8")) == fleet_json_schema()


def test_readme_fleet_example_is_valid(tmp_path: Path) -> None:
    """The fleet file shown in the README's "Run on ROS 2 robots" section loads."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    after = readme[readme.index("**Connecting your robots: the fleet file.**") :]
    block = after[after.index("```yaml") + len("```yaml") : after.index("```\n", 10)]
    path = tmp_path / "fleet.yaml"
    path.write_text(block, encoding="utf-8")
    fleet = load_fleet(path)
    assert fleet.robots[1].pose.source == "mocap" and fleet.transform.x == 2.0
