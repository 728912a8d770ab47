"""``lan2cb export RUN_DIR --mcap FILE``: a run folder as a ROS 2 MCAP recording with the
Foxglove scene, read back with mcap-ros2-support and cross-checked with rosbags."""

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
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from typer.testing import CliRunner

from lan2cb.cli import app
from lan2cb.ros2 import INSTALL_HINT, scene_msgs
from lan2cb.ros2 import recording as rec
from lan2cb.runtime.session import read_session
from lan2cb.sim import Trajectory
from lan2cb.viz.report import event_text
from lan2cb.viz.scene import event_level

runner = CliRunner()
MISSION = "C01_herd_switch_pen"  # 4 robots herd 8 sheep, one replan: objects and several trees
SCENE_TOPICS = {  # topic -> ROS 2 type of the Foxglove scene channels
    "/world": "foxglove_msgs/msg/SceneUpdate",
    "/bodies": "foxglove_msgs/msg/SceneUpdate",
    "/tf": "foxglove_msgs/msg/FrameTransforms",
    "/robots/poses": "foxglove_msgs/msg/PosesInFrame",
    "/objects/poses": "foxglove_msgs/msg/PosesInFrame",
    "/tree": "lan2cb_msgs/msg/Tree",
    "/log": "foxglove_msgs/msg/Log",
}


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
    topics = len(traj.robot_ids) + len(traj.object_ids) + 2 + len(SCENE_TOPICS)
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
    ros = {"nav_msgs/msg/Odometry", "geometry_msgs/msg/PoseStamped", "std_msgs/msg/String"}
    assert schemas == dict.fromkeys(ros | set(SCENE_TOPICS.values()), "ros2msg")
    # one serialization format for every topic, as rosbag2's reader demands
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
    for topic, datatype in SCENE_TOPICS.items():
        assert types[topic] == datatype
    for topic in ("/tf", "/robots/poses", "/objects/poses"):
        assert counts[topic] == len(traj)
    repeats = math.floor(traj.times[-1] / rec.SCENE_EVERY_S) + 1  # at 0 s, 10 s, ...
    assert counts["/world"] == counts["/bodies"] == repeats == 2
    assert counts["/tree"] == len(trees) and counts["/log"] == len(run_events)
    assert len(counts) == len(traj.robot_ids) + len(traj.object_ids) + 2 + len(SCENE_TOPICS)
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
    for topic, datatype in SCENE_TOPICS.items():
        assert topics[topic] == datatype


def test_rosbags_decodes_the_scene_channels(exported: tuple[Path, str], traj: Trajectory) -> None:
    """rosbags builds the foxglove_msgs and lan2cb_msgs types from the file's definitions."""
    with AnyReader([exported[0]]) as reader:
        scene_conns = [c for c in reader.connections if c.topic in SCENE_TOPICS]
        got: dict[str, Any] = {}
        for conn, _, raw in reader.messages(connections=scene_conns):
            got.setdefault(conn.topic, reader.deserialize(raw, conn.msgtype))
    assert set(got) == set(SCENE_TOPICS)
    assert got["/world"].entities[0].id == "arena"
    first = got["/tf"].transforms[0]
    assert first.child_frame_id == "robot0"
    assert (first.translation.x, first.translation.y) == tuple(traj.robots[0, 0])
    assert got["/log"].message.startswith("run started: mission C01_herd_switch_pen")
    assert got["/tree"].nodes[0].status == "Idle"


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


@pytest.mark.parametrize("module", ["mcap_ros2.writer", "foxglove.messages", "google.protobuf"])
def test_missing_extra_names_the_install_command(
    run_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, module: str
) -> None:
    monkeypatch.setitem(sys.modules, module, None)  # import fails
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


# -- the Foxglove scene ---------------------------------------------------------------------------
def _decoded(recording: dict[str, Any], topic: str) -> list[Any]:
    return [decoded for _, _, decoded in recording["topics"][topic]]


def _times(recording: dict[str, Any], topic: str) -> list[int]:
    return [message.log_time for _, message, _ in recording["topics"][topic]]


def _yaw(q: Any) -> float:
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def _mission(run_dir: Path) -> dict[str, Any]:
    return yaml.safe_load((run_dir / "mission.yaml").read_text(encoding="utf-8"))


def test_world_shows_the_arena_and_the_named_regions(
    recording: dict[str, Any], run_dir: Path
) -> None:
    world = _mission(run_dir)["world"]
    assert _times(recording, "/world") == [0, round(rec.SCENE_EVERY_S * 1e9)]
    update = _decoded(recording, "/world")[0]
    entities = {e.id: e for e in update.entities}
    assert set(entities) == {"arena"} | {f"region{r['id']}" for r in world["regions"]}
    assert {e.frame_id for e in update.entities} == {"world"}
    assert not any(e.frame_locked for e in update.entities)
    a = world["arena"]
    outline = [(p.x, p.y) for p in entities["arena"].lines[0].points]
    corners = [(a["xmin"], a["ymin"]), (a["xmax"], a["ymin"]), (a["xmax"], a["ymax"]),
               (a["xmin"], a["ymax"])]  # fmt: skip
    assert outline[:4] == corners and outline[-1] == outline[0]
    for region in world["regions"]:
        entity = entities[f"region{region['id']}"]
        assert region["name"] in entity.texts[0].text
        assert ("forbidden" in entity.texts[0].text) == region["forbidden"]
        assert len(entity.triangles[0].points) >= 3 and len(entity.triangles[0].points) % 3 == 0
        if "circle" in region:  # the label sits at the centre, the fill within the circle
            (cx, cy), radius = region["circle"]["center"], region["circle"]["radius"]
            label = entity.texts[0].pose.position
            assert math.isclose(label.x, cx, abs_tol=1e-6) and math.isclose(
                label.y, cy, abs_tol=1e-6
            )
            far = max(math.hypot(p.x - cx, p.y - cy) for p in entity.triangles[0].points)
            assert far <= radius + 1e-6
    assert any(r["forbidden"] for r in world["regions"])  # the lake


def test_bodies_are_locked_to_their_frames(recording: dict[str, Any], run_dir: Path) -> None:
    world = _mission(run_dir)["world"]
    update = _decoded(recording, "/bodies")[0]
    robots = {f"robot{r['id']}": r for r in world["robots"]}
    objects = {f"object{o['id']}": o for o in world["objects"]}
    assert [e.id for e in update.entities] == [*robots, *objects]
    for entity in update.entities:
        assert entity.frame_locked and entity.frame_id == entity.id
        body = robots.get(entity.id) or objects[entity.id]
        assert math.isclose(entity.cylinders[0].size.x, 2 * body["radius"])
    assert all(len(e.arrows) == 1 for e in update.entities if e.id in robots)


def test_transforms_and_poses_follow_the_trajectory(
    recording: dict[str, Any], traj: Trajectory
) -> None:
    frames = [f"robot{i}" for i in traj.robot_ids] + [f"object{i}" for i in traj.object_ids]
    tfs, robot_poses = _decoded(recording, "/tf"), _decoded(recording, "/robots/poses")
    object_poses = _decoded(recording, "/objects/poses")
    nanos = [round(float(t) * 1e9) for t in traj.times]
    assert _times(recording, "/tf") == _times(recording, "/robots/poses") == nanos
    for k, msg in enumerate(tfs):
        assert [t.child_frame_id for t in msg.transforms] == frames
        assert {t.parent_frame_id for t in msg.transforms} == {"world"}
        stamp = msg.transforms[0].timestamp
        assert stamp.sec * 1_000_000_000 + stamp.nanosec == nanos[k]
        got = np.array([(t.translation.x, t.translation.y) for t in msg.transforms])
        want = np.concatenate([traj.robots[k], traj.objects[k]])
        assert np.array_equal(got, want)
        if k % 50 == 0:
            for i, t in enumerate(msg.transforms[: len(traj.robot_ids)]):
                turn = math.remainder(_yaw(t.rotation) - traj.headings[k, i], math.tau)
                assert math.isclose(turn, 0.0, abs_tol=1e-9)
    for k in (0, len(traj) - 1):
        assert robot_poses[k].frame_id == object_poses[k].frame_id == "world"
        got = [(p.position.x, p.position.y) for p in robot_poses[k].poses]
        assert got == [tuple(xy) for xy in traj.robots[k]]
        assert [(p.position.x, p.position.y) for p in object_poses[k].poses] == [
            tuple(xy) for xy in traj.objects[k]
        ]
    first = np.array([(p.position.x, p.position.y) for p in object_poses[0].poses])
    last = np.array([(p.position.x, p.position.y) for p in object_poses[-1].poses])
    assert np.linalg.norm(last - first, axis=1).max() > 1.0  # the sheep were herded


def test_tree_messages_carry_the_session_trees(
    recording: dict[str, Any], events: list[dict[str, Any]]
) -> None:
    trees = [e for e in events if e["event"] == "tree"]
    got = recording["topics"]["/tree"]
    assert len(got) == len(trees)
    for event, (_, message, msg) in zip(trees, got, strict=True):
        assert message.log_time == round(event["t"] * 1e9) and msg.time == event["t"]
        assert msg.text == event["text"]
        want = {}
        stack = [event["tree"]]
        while stack:
            node = stack.pop()
            want[node["idx"]] = (node["status"], node["node_type"], node["task_name"])
            stack.extend(node.get("children") or [])
        assert {n.idx: (n.status, n.node_type, n.task_name) for n in msg.nodes} == want
        assert msg.nodes[0].idx == event["tree"]["idx"]  # root first
    assert got[-1][2].nodes[0].status == "Success"
    assert {n.status for n in got[0][2].nodes} == {"Idle"}


def test_log_has_a_line_per_run_event(
    recording: dict[str, Any], events: list[dict[str, Any]]
) -> None:
    run_events = [e for e in events if e["event"] in rec.RUN_EVENTS]
    logs = recording["topics"]["/log"]
    assert len(logs) == len(run_events)
    lines = [msg.message for _, _, msg in logs]
    assert {msg.name for _, _, msg in logs} == {"lan2cb"}
    assert {msg.level for _, _, msg in logs} == {2}  # INFO: this run had no fault
    for event, (_, message, msg) in zip(run_events, logs, strict=True):
        assert message.log_time == round(event["t"] * 1e9)
        assert "{" not in msg.message and msg.message  # a readable line, no JSON
    assert lines[0] == "run started: mission C01_herd_switch_pen, seed 3"
    assert lines[-1] == "run ended: mission_finished"
    assert "node 1 started: herd all sheep into the east pen (robots 0–3)" in lines
    assert any(line.startswith("safety shield stepped in: robot ") for line in lines)
    for event, line in zip(run_events, lines, strict=True):  # the report's line, as live
        assert event_text(event) in (line, None)


@pytest.mark.parametrize(
    ("event", "level", "line"),
    [
        ({"event": "fault", "unit": "node2.execute", "node": 2, "error": "ZeroDivisionError",
          "message": "division by zero", "line": 7}, "error",
         "unit node2.execute (node 2): ZeroDivisionError: division by zero (line 7)"),
        ({"event": "gate_failure", "unit": "node1.execute", "kind": "execute",
          "problems": "no execute(); import os"}, "warning",
         "unit node1.execute (execute) rejected by the code gate: no execute(); import os"),
        ({"event": "shield", "interventions": {"0:separation": 1, "2:forbidden": 3}}, "info",
         "safety shield stepped in: robot 0 separation (1 step), robot 2 forbidden (3 steps)"),
        ({"event": "run_end", "reason": "max_time"}, "info", "run ended: max_time"),
        ({"event": "start", "node": 4, "task": "go", "robots": [0, 1, 2, 5]}, "info",
         "node 4 started: go (robots 0–2, 5)"),
        ({"event": "error", "reason": "planning_failed", "message": "no tree"}, "error",
         "planning_failed: no tree"),
        ({"event": "run_start", "mission": "M1", "seed": 7}, "info",
         "run started: mission M1, seed 7"),
    ],
)  # fmt: skip
def test_log_lines_and_levels(event: dict[str, Any], level: str, line: str) -> None:
    assert scene_msgs.log_line(event) == (level, line)


def test_log_lines_are_the_live_views() -> None:
    """The report's line at the live view's level; a line of the recording's own only for the
    run events the report leaves out, and none for an event neither has."""
    for kind in sorted(rec.RUN_EVENTS):
        event = {"event": kind, "node": 1, "unit": "node1.execute", "reason": "r", "message": "m"}
        got = scene_msgs.log_line(event)
        assert got is not None and got[1], kind  # every /lan2cb/events line has its /log line
        text = event_text(event)
        if text is not None:
            assert got == (event_level(kind), text), kind
        else:  # a line of the recording's own
            assert got[0] == event_level(kind) == "info", kind
    fallback = {kind for kind in rec.RUN_EVENTS if event_text({"event": kind}) is None}
    assert fallback == {"run_start", "shield"}
    assert scene_msgs.log_line({"event": "llm", "stage": "code"}) is None
    assert scene_msgs.log_line({"event": "node_failed", "node": 3, "reason": "timeout"}) == (
        "error", "node 3 failed: timeout")  # fmt: skip


def test_the_fallback_gives_way_to_a_report_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(scene_msgs, "event_text", lambda event: "the report's line")
    assert scene_msgs.log_line({"event": "run_start", "mission": "M1"}) == (
        "info", "the report's line")  # fmt: skip


FOXGLOVE_MSGS = {  # Foxglove's foxglove_msgs (ros_foxglove_msgs/ros2), comments left out
    "foxglove_msgs/Color": "float64 r\nfloat64 g\nfloat64 b\nfloat64 a",
    "foxglove_msgs/KeyValuePair": "string key\nstring value",
    "foxglove_msgs/ArrowPrimitive": "geometry_msgs/Pose pose\nfloat64 shaft_length\n"
    "float64 shaft_diameter\nfloat64 head_length\nfloat64 head_diameter\nfoxglove_msgs/Color color",
    "foxglove_msgs/CubePrimitive": "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 size\n"
    "foxglove_msgs/Color color",
    "foxglove_msgs/SpherePrimitive": "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 size\n"
    "foxglove_msgs/Color color",
    "foxglove_msgs/CylinderPrimitive": "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 size\n"
    "float64 bottom_scale\nfloat64 top_scale\nfoxglove_msgs/Color color",
    "foxglove_msgs/LinePrimitive": "uint8 LINE_STRIP=0\nuint8 LINE_LOOP=1\nuint8 LINE_LIST=2\n"
    "uint8 type\ngeometry_msgs/Pose pose\nfloat64 thickness\nbool scale_invariant\n"
    "geometry_msgs/Point[] points\nfoxglove_msgs/Color color\nfoxglove_msgs/Color[] colors\n"
    "uint32[] indices",
    "foxglove_msgs/TriangleListPrimitive": "geometry_msgs/Pose pose\n"
    "geometry_msgs/Point[] points\nfoxglove_msgs/Color color\nfoxglove_msgs/Color[] colors\n"
    "uint32[] indices",
    "foxglove_msgs/TextPrimitive": "geometry_msgs/Pose pose\nbool billboard\nfloat64 font_size\n"
    "bool scale_invariant\nfoxglove_msgs/Color color\nstring text",
    "foxglove_msgs/ModelPrimitive": "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\n"
    "foxglove_msgs/Color color\nbool override_color\nstring url\nstring media_type\nuint8[] data",
    "foxglove_msgs/SceneEntity": "builtin_interfaces/Time timestamp\nstring frame_id\nstring id\n"
    "builtin_interfaces/Duration lifetime\nbool frame_locked\n"
    "foxglove_msgs/KeyValuePair[] metadata\nfoxglove_msgs/ArrowPrimitive[] arrows\n"
    "foxglove_msgs/CubePrimitive[] cubes\nfoxglove_msgs/SpherePrimitive[] spheres\n"
    "foxglove_msgs/CylinderPrimitive[] cylinders\nfoxglove_msgs/LinePrimitive[] lines\n"
    "foxglove_msgs/TriangleListPrimitive[] triangles\nfoxglove_msgs/TextPrimitive[] texts\n"
    "foxglove_msgs/ModelPrimitive[] models",
    "foxglove_msgs/SceneEntityDeletion": "builtin_interfaces/Time timestamp\n"
    "uint8 MATCHING_ID=0\nuint8 ALL=1\nuint8 type\nstring id",
    "foxglove_msgs/SceneUpdate": "foxglove_msgs/SceneEntityDeletion[] deletions\n"
    "foxglove_msgs/SceneEntity[] entities",
    "foxglove_msgs/FrameTransform": "builtin_interfaces/Time timestamp\nstring parent_frame_id\n"
    "string child_frame_id\ngeometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation",
    "foxglove_msgs/FrameTransforms": "foxglove_msgs/FrameTransform[] transforms",
    "foxglove_msgs/PosesInFrame": "builtin_interfaces/Time timestamp\nstring frame_id\n"
    "geometry_msgs/Pose[] poses",
    "foxglove_msgs/Log": "builtin_interfaces/Time timestamp\nuint8 UNKNOWN=0\nuint8 DEBUG=1\n"
    "uint8 INFO=2\nuint8 WARNING=3\nuint8 ERROR=4\nuint8 FATAL=5\nuint8 level\nstring message\n"
    "string name\nstring file\nuint32 line",
}
"""The expected definitions: Foxglove's own ``.msg`` files, for checking the generated ones."""


def _sdk_descriptor(name: str) -> Any:
    from foxglove import messages as fm
    from google.protobuf import descriptor_pb2, descriptor_pool

    schema = getattr(fm, name).get_schema()
    pool = descriptor_pool.DescriptorPool()
    for proto in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.Add(proto)
    return pool.FindMessageTypeByName(schema.name)


def test_scene_definitions_are_foxglove_msgs(recording: dict[str, Any]) -> None:
    """The definitions made from the SDK's protobuf schemas are Foxglove's foxglove_msgs, for
    every type the export uses, and they are what the file holds."""
    made = scene_msgs.foxglove_msg_fields()
    assert made == FOXGLOVE_MSGS
    assert not any(name.startswith("foxglove_msgs/") for name in rec.MSG_FIELDS)  # one source
    used: set[str] = set()
    for schema in recording["summary"].schemas.values():
        text = schema.data.decode()
        assert text == rec.message_definition(schema.name)
        used |= set(re.findall(r"^MSG: (foxglove_msgs/\w+)$", text, flags=re.MULTILINE))
        if schema.name.startswith("foxglove_msgs/"):
            used.add(schema.name.replace("/msg/", "/"))
    assert used == set(FOXGLOVE_MSGS)


def test_fields_keep_the_schema_order_not_the_field_numbers() -> None:
    """Foxglove writes a type's .proto and .msg from one field list, numbering some fields out
    of order: the .msg keeps the list's order, which is the descriptor's, not the numbers'."""
    for name in scene_msgs.SCENE_MESSAGES:  # the exported types: both orders agree, so the
        stack = [_sdk_descriptor(name)]  # expected texts above cannot tell them apart...
        while stack:
            desc = stack.pop()
            numbers = [f.number for f in desc.fields]
            assert numbers == sorted(numbers), desc.full_name
            stack += [f.message_type for f in desc.fields if f.message_type is not None]
    calibration = _sdk_descriptor("CameraCalibration")  # ... but here they differ
    by_number = [f.name for f in sorted(calibration.fields, key=lambda f: f.number)]
    assert by_number[:2] == ["timestamp", "width"] and by_number[-1] == "frame_id"
    # Foxglove's CameraCalibration.msg, comments left out, but for its fixed lengths
    # (float64[9] k, float64[9] r, float64[12] p), which no protobuf schema holds
    assert scene_msgs.ros_fields(calibration) == (
        "builtin_interfaces/Time timestamp\nstring frame_id\nuint32 width\nuint32 height\n"
        "string distortion_model\nfloat64[] d\nfloat64[] k\nfloat64[] r\nfloat64[] p"
    )  # the ROS 2 names in lower case (D, K, R, P in the schema)
    assert [f.name for f in calibration.fields][-4:] == ["D", "K", "R", "P"]


def _synthetic_run(run_dir: Path, folder: Path, world_edit: Any, *, objects: bool) -> Path:
    """A copy of the run folder with an edited world (and a trajectory without objects)."""
    shutil.copytree(run_dir, folder)
    mission = _mission(folder)
    world_edit(mission["world"])
    (folder / "mission.yaml").write_text(yaml.safe_dump(mission), encoding="utf-8")
    if not objects:
        old = Trajectory.load(folder / "trajectory.npz")
        new = Trajectory(old.robot_ids, [], old.dt)
        for k in range(len(old)):
            new.append(float(old.times[k]), old.robots[k], old.headings[k], np.zeros((0, 2)))
        new.save(folder / "trajectory.npz")
    return folder


def test_a_run_without_objects_or_regions(run_dir: Path, tmp_path: Path) -> None:
    def bare(world: dict[str, Any]) -> None:
        world["objects"], world["regions"] = [], []
        world["obstacles"] = [{"id": 4, "polygon": [[6.0, 6.0], [7.0, 6.0], [7.0, 8.0]]}]

    folder = _synthetic_run(run_dir, tmp_path / "run", bare, objects=False)
    summary = rec.export_mcap(folder, tmp_path / "x.mcap", secrets=[])
    assert "/objects/poses" not in summary.messages and "/object0/pose" not in summary.messages
    traj = Trajectory.load(folder / "trajectory.npz")
    assert summary.messages["/tf"] == summary.messages["/robots/poses"] == len(traj)
    with (tmp_path / "x.mcap").open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        first = {}
        for _, channel, _, msg in reader.iter_decoded_messages(topics=["/world", "/bodies", "/tf"]):
            first.setdefault(channel.topic, msg)
    assert [e.id for e in first["/world"].entities] == ["arena", "obstacle4"]
    assert len(first["/world"].entities[1].triangles[0].points) == 3
    assert [e.id for e in first["/bodies"].entities] == [f"robot{i}" for i in traj.robot_ids]
    assert [t.child_frame_id for t in first["/tf"].transforms] == [
        f"robot{i}" for i in traj.robot_ids
    ]
    with AnyReader([tmp_path / "x.mcap"]) as bag:
        assert "/world" in {c.topic for c in bag.connections}


def test_scene_texts_are_redacted(run_dir: Path, tmp_path: Path) -> None:
    secret = "hunter2-very-secret-value"

    def leak(world: dict[str, Any]) -> None:
        world["regions"][0]["name"] = f"pen {secret}"

    folder = _synthetic_run(run_dir, tmp_path / "run", leak, objects=True)
    rec.export_mcap(folder, tmp_path / "x.mcap", secrets=[secret])
    data = (tmp_path / "x.mcap").read_bytes()
    assert secret.encode() not in data
    with (tmp_path / "x.mcap").open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        _, _, _, world = next(reader.iter_decoded_messages(topics=["/world"]))
    assert world.entities[1].texts[0].text == "pen [REDACTED]"


def test_a_world_that_is_not_the_trajectorys_is_one_line(run_dir: Path, tmp_path: Path) -> None:
    def fewer(world: dict[str, Any]) -> None:
        world["robots"] = world["robots"][:2]

    folder = _synthetic_run(run_dir, tmp_path / "run", fewer, objects=True)
    result = _invoke(str(folder), "--mcap", str(tmp_path / "x.mcap"))
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {folder / 'mission.yaml'}: ")
    assert not (tmp_path / "x.mcap").exists()
