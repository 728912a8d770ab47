"""``lan2cb export RUN_DIR --mcap FILE``: a run folder as a ROS 2 MCAP recording, read back with
mcap-ros2-support and cross-checked with rosbags."""

from __future__ import annotations

import json
import math
import re
import shutil
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from typer.testing import CliRunner

from lan2cb.cli import app
from lan2cb.ros2 import INSTALL_HINT
from lan2cb.ros2 import recording as rec
from lan2cb.runtime.session import read_session
from lan2cb.sim import Trajectory

runner = CliRunner()
MISSION = "C01_herd_switch_pen"  # 4 robots herd 8 sheep, one replan: objects and several trees


@pytest.fixture(scope="module")
def run_dir(reference_run: Any) -> Path:
    """The reference run of a herding mission (robots, objects, tree events)."""
    return Path(reference_run(MISSION))


@pytest.fixture(scope="module")
def exported(run_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """The run exported through the CLI: the MCAP file and the command's output."""
    out = tmp_path_factory.mktemp("export") / "run.mcap"
    result = runner.invoke(app, ["export", str(run_dir), "--mcap", str(out)])
    assert result.exit_code == 0, result.output
    return out, result.output


@pytest.fixture(scope="module")
def recording(exported: tuple[Path, str]) -> dict[str, Any]:
    """Everything read back from the MCAP file: header, summary, messages per topic."""
    path, _ = exported
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header, summary = reader.get_header(), reader.get_summary()
        by_topic: dict[str, list[tuple[Any, Any, Any]]] = defaultdict(list)
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            by_topic[channel.topic].append((schema, message, decoded))
    return {"header": header, "summary": summary, "topics": by_topic}


@pytest.fixture(scope="module")
def traj(run_dir: Path) -> Trajectory:
    return Trajectory.load(run_dir / "trajectory.npz")


@pytest.fixture(scope="module")
def events(run_dir: Path) -> list[dict[str, Any]]:
    return list(read_session(run_dir / "session.jsonl"))


def test_the_cli_reports_what_it_wrote(exported: tuple[Path, str], traj: Trajectory) -> None:
    path, output = exported
    topics = len(traj.robot_ids) + len(traj.object_ids) + 2
    assert output.startswith(f"wrote {path}: ")
    assert f"messages on {topics} topics ({traj.times[-1]:g} s of simulated time)" in output
    assert re.search(rf"^  /robot0/odom +{len(traj)}$", output, flags=re.MULTILINE)
    assert not list(path.parent.glob(".*partial"))  # the temporary file was renamed


def test_profile_schemas_and_counts(
    recording: dict[str, Any], traj: Trajectory, events: list[dict[str, Any]]
) -> None:
    assert recording["header"].profile == "ros2"
    summary = recording["summary"]
    schemas = {s.name: s.encoding for s in summary.schemas.values()}
    assert schemas == {"nav_msgs/msg/Odometry": "ros2msg", "geometry_msgs/msg/PoseStamped":
                       "ros2msg", "std_msgs/msg/String": "ros2msg"}  # fmt: skip
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
    types = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert len(traj.robot_ids) == 4 and len(traj.object_ids) == 8 and len(traj) > 100
    counts = {topic: len(messages) for topic, messages in recording["topics"].items()}
    for rid in traj.robot_ids:
        assert counts[f"/robot{rid}/odom"] == len(traj)
        assert types[f"/robot{rid}/odom"] == "nav_msgs/msg/Odometry"
    for oid in traj.object_ids:
        assert counts[f"/object{oid}/pose"] == len(traj)
        assert types[f"/object{oid}/pose"] == "geometry_msgs/msg/PoseStamped"
    trees = [e for e in events if e["event"] == "tree"]
    run_events = [e for e in events if e["event"] in rec.RUN_EVENTS]
    assert len(trees) >= 3
    assert counts["/lan2cb/status"] == len(trees)
    assert counts["/lan2cb/events"] == len(run_events)
    assert len(counts) == len(traj.robot_ids) + len(traj.object_ids) + 2
    assert summary.statistics.message_count == sum(counts.values())


def test_odometry_matches_the_trajectory(recording: dict[str, Any], traj: Trajectory) -> None:
    odom = recording["topics"]["/robot1/odom"]
    for k in (0, 1, len(traj) // 2, len(traj) - 1):
        _, message, msg = odom[k]
        ns = round(float(traj.times[k]) * 1e9)
        assert message.log_time == message.publish_time == ns
        assert msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec == ns
        assert msg.header.frame_id == "odom" and msg.child_frame_id == "robot1/base_link"
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        assert (p.x, p.y, p.z) == (traj.robots[k, 1, 0], traj.robots[k, 1, 1], 0.0)
        yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
        heading = float(traj.headings[k, 1])
        assert math.isclose(math.remainder(yaw - heading, math.tau), 0.0, abs_tol=1e-12)
        assert math.isclose(q.x**2 + q.y**2 + q.z**2 + q.w**2, 1.0)
    first = odom[0][2].twist.twist
    assert (first.linear.x, first.linear.y, first.angular.z) == (0.0, 0.0, 0.0)
    k = len(traj) // 2
    step = traj.times[k] - traj.times[k - 1]
    world = (traj.robots[k, 1] - traj.robots[k - 1, 1]) / step
    h = traj.headings[k, 1]
    body = (math.cos(h) * world[0] + math.sin(h) * world[1],
            -math.sin(h) * world[0] + math.cos(h) * world[1])  # fmt: skip
    twist = odom[k][2].twist.twist
    assert np.allclose((twist.linear.x, twist.linear.y), body, atol=1e-12)
    turn = math.remainder(traj.headings[k, 1] - traj.headings[k - 1, 1], math.tau)
    assert math.isclose(twist.angular.z, turn / step, abs_tol=1e-9)


def test_object_poses_match_the_trajectory(recording: dict[str, Any], traj: Trajectory) -> None:
    poses = recording["topics"]["/object3/pose"]
    for k in (0, len(traj) - 1):
        msg = poses[k][2]
        assert msg.header.frame_id == "odom"
        p = msg.pose.position
        assert (p.x, p.y, p.z) == (traj.objects[k, 3, 0], traj.objects[k, 3, 1], 0.0)
        assert msg.pose.orientation.w == 1.0


def test_odometry_bytes_are_what_rosbags_reads(recording: dict[str, Any]) -> None:
    typestore = get_typestore(Stores.ROS2_HUMBLE)
    _, message, decoded = recording["topics"]["/robot2/odom"][10]
    msg = typestore.deserialize_cdr(message.data, "nav_msgs/msg/Odometry")
    assert msg.child_frame_id == "robot2/base_link" and msg.header.frame_id == "odom"
    assert msg.header.stamp.sec == decoded.header.stamp.sec
    assert msg.header.stamp.nanosec == decoded.header.stamp.nanosec
    assert msg.pose.pose.position.x == decoded.pose.pose.position.x
    assert msg.pose.pose.orientation.z == decoded.pose.pose.orientation.z
    assert msg.twist.twist.linear.x == decoded.twist.twist.linear.x
    assert list(msg.pose.covariance) == [0.0] * 36


def test_rosbags_reads_the_file(exported: tuple[Path, str], traj: Trajectory) -> None:
    with AnyReader([exported[0]]) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        odom = [c for c in reader.connections if c.topic == "/robot3/odom"]
        first = next(reader.messages(connections=odom))
        msg = reader.deserialize(first[2], first[0].msgtype)
    assert topics["/robot3/odom"] == "nav_msgs/msg/Odometry"
    assert topics["/lan2cb/status"] == "std_msgs/msg/String"
    assert msg.pose.pose.position.x == traj.robots[0, 3, 0]


def test_status_messages_carry_the_tree_statuses(
    recording: dict[str, Any], events: list[dict[str, Any]]
) -> None:
    trees = [e for e in events if e["event"] == "tree"]
    statuses = recording["topics"]["/lan2cb/status"]
    for event, (_, message, msg) in zip(trees, statuses, strict=True):
        data = json.loads(msg.data)
        assert set(data) == {"t", "why", "statuses", "text"}
        assert data["t"] == event["t"] and data["why"] == event["why"]
        assert data["text"] == event["text"]
        assert data["statuses"][str(event["tree"]["idx"])] == event["tree"]["status"]
        for child in event["tree"]["children"]:
            assert data["statuses"][str(child["idx"])] == child["status"]
        assert message.log_time == round(event["t"] * 1e9)
    assert json.loads(statuses[-1][2].data)["statuses"]["0"] == "Success"


def test_event_messages_are_the_run_events(
    recording: dict[str, Any], events: list[dict[str, Any]]
) -> None:
    got = [json.loads(m[2].data) for m in recording["topics"]["/lan2cb/events"]]
    assert got == [e for e in events if e["event"] in rec.RUN_EVENTS]
    kinds = {e["event"] for e in got}
    assert {"run_start", "start", "trigger", "replan", "finish", "run_end"} <= kinds
    assert not kinds & {"llm", "config", "analysis", "tree"}


def test_message_definitions_hold_every_dependency() -> None:
    text = rec.message_definition("nav_msgs/msg/Odometry")
    blocks = text.split("=" * 80 + "\n")
    assert blocks[0].startswith("std_msgs/Header header\n")
    names = [b.splitlines()[0] for b in blocks[1:]]
    assert names[0] == "MSG: std_msgs/Header" and "MSG: builtin_interfaces/Time" in names
    assert len(names) == len(set(names)) == 9
    assert rec.message_definition("std_msgs/msg/String") == "string data\n"


def _invoke(*args: str) -> Any:
    result = runner.invoke(app, ["export", *args])
    assert "Traceback" not in result.output
    return result


def test_not_a_run_folder_is_one_line(tmp_path: Path) -> None:
    result = _invoke(str(tmp_path), "--mcap", str(tmp_path / "x.mcap"))
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines() == [
        f"error: {tmp_path}: not a run folder (session.jsonl, result.json, mission.yaml missing)"
    ]
    assert not (tmp_path / "x.mcap").exists()


def test_existing_file_needs_force(run_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "x.mcap"
    out.write_bytes(b"keep me")
    result = _invoke(str(run_dir), "--mcap", str(out))
    assert result.exit_code == 2
    assert result.stderr.strip() == f"error: {out}: already exists (use --force to replace it)"
    assert out.read_bytes() == b"keep me"
    result = _invoke(str(run_dir), "--mcap", str(out), "--force")
    assert result.exit_code == 0, result.output
    assert out.read_bytes().startswith(b"\x89MCAP")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.mcap"]


@pytest.mark.parametrize("damage", ["missing", "garbage", "not-npz"])
def test_bad_trajectory_is_one_line(run_dir: Path, tmp_path: Path, damage: str) -> None:
    folder = tmp_path / "run"
    shutil.copytree(run_dir, folder)
    trajectory = folder / "trajectory.npz"
    if damage == "missing":
        trajectory.unlink()
    elif damage == "garbage":
        trajectory.write_bytes(trajectory.read_bytes()[:200])  # a torn zip
    else:
        trajectory.write_text("hello")
    result = _invoke(str(folder), "--mcap", str(tmp_path / "x.mcap"))
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {trajectory}: ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_corrupt_session_line_is_named(run_dir: Path, tmp_path: Path) -> None:
    folder = tmp_path / "run"
    shutil.copytree(run_dir, folder)
    session = folder / "session.jsonl"
    lines = session.read_text(encoding="utf-8").splitlines()
    session.write_text("\n".join([lines[0], "{oops", *lines[1:]]) + "\n", encoding="utf-8")
    result = _invoke(str(folder), "--mcap", str(tmp_path / "x.mcap"))
    assert result.exit_code == 2
    assert result.stderr.strip() == f"error: {session}: line 2 is not JSON"
    session.write_text("\n".join([*lines, '{"event": "tor']), encoding="utf-8")  # a killed run
    assert _invoke(str(folder), "--mcap", str(tmp_path / "x.mcap")).exit_code == 0


def test_bad_output_paths(run_dir: Path, tmp_path: Path) -> None:
    result = _invoke(str(run_dir), "--mcap", str(tmp_path / "no" / "x.mcap"))
    assert result.exit_code == 2
    assert result.stderr.strip() == f"error: {tmp_path / 'no'}: no such folder for the recording"
    result = _invoke(str(run_dir), "--mcap", str(tmp_path), "--force")
    assert result.exit_code == 2 and len(result.stderr.strip().splitlines()) == 1
    assert "is a folder" in result.stderr


def test_interrupted_export_leaves_no_file(
    run_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = {"n": 0}
    real = rec._odometry

    def flaky(*args: Any) -> dict[str, Any]:
        calls["n"] += 1
        if calls["n"] == 50:
            raise KeyboardInterrupt
        return real(*args)

    monkeypatch.setattr(rec, "_odometry", flaky)
    out = tmp_path / "x.mcap"
    result = _invoke(str(run_dir), "--mcap", str(out))
    assert result.exit_code == 130
    assert result.stderr.strip() == f"interrupted: {out} not written"
    assert list(tmp_path.iterdir()) == []


def test_missing_extra_names_the_install_command(
    run_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "mcap_ros2.writer", None)  # import fails
    result = _invoke(str(run_dir), "--mcap", str(tmp_path / "x.mcap"))
    assert result.exit_code == 2
    assert result.stderr.strip() == f"error: {INSTALL_HINT}"


def test_namespaces_can_be_chosen(run_dir: Path, tmp_path: Path) -> None:
    summary = rec.export_mcap(run_dir, tmp_path / "x.mcap", namespace_of=lambda r: f"/fleet/r{r}")
    assert "/fleet/r0/odom" in summary.messages and "/robot0/odom" not in summary.messages
    with (tmp_path / "x.mcap").open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        _, _, _, msg = next(reader.iter_decoded_messages(topics=["/fleet/r2/odom"]))
    assert msg.child_frame_id == "fleet/r2/base_link"
    assert summary.total == sum(summary.messages.values()) and summary.duration_s > 10
