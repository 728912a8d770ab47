"""The three hand-written example plans run to mission finish through ``lan2cb run``, and an
independent check of the recorded run (trajectory and events, never the plans' own conditions)
confirms each one did what its mission says."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from lan2cb.cli import app
from lan2cb.mission import load_mission
from lan2cb.runtime.session import read_session
from lan2cb.sim import Trajectory

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "plans"
runner = CliRunner()


def run_example(name: str, out: Path, *extra: str) -> tuple[dict, list[dict], Trajectory]:
    result = runner.invoke(app, ["run", str(EXAMPLES / name), "--out", str(out), *extra])
    assert result.exit_code == 0, result.output
    assert "mission finished" in result.output
    record = json.loads((out / "result.json").read_text())
    events = list(read_session(out / "session.jsonl"))
    return record, events, Trajectory.load(out / "trajectory.npz")


def event_time(events: list[dict], kind: str, node: int | None = None) -> float:
    for e in events:
        if e["event"] == kind and (node is None or e.get("node") == node):
            return float(e["t"])
    raise AssertionError(f"no {kind} event for node {node}")


def frame_at(traj: Trajectory, t: float) -> int:
    return int(np.searchsorted(traj.times, t - 1e-9))


def test_visit_gather_enclose(tmp_path: Path) -> None:
    record, events, traj = run_example("visit_gather_enclose", tmp_path, "--no-gif")
    assert record["mission_finished"] and record["faults"] == 0
    world = load_mission(EXAMPLES / "visit_gather_enclose").world
    enclose_start = frame_at(traj, event_time(events, "start", node=4))
    before = traj.robots[: enclose_start + 1]
    # robots 0-2 each reached a different one of regions 0-2, before the enclosure started
    visited = {}
    for r in (0, 1, 2):
        c = np.array(world.region(r).centroid)
        dists = np.linalg.norm(before[:, :3, :] - c, axis=-1).min(axis=0)
        assert dists.min() < 0.2, f"nobody of robots 0-2 reached region {r}"
        visited[r] = int(np.argmin(dists))
    assert sorted(visited.values()) == [0, 1, 2]
    # robots 3-5 gathered inside region 3, before the enclosure started
    yard = world.region(3)
    assert all(yard.contains(tuple(p)) for p in before[-1, 3:6])
    # the end: six robots evenly around region 3, 0.5 m outside it
    final = traj.robots[-1]
    c = np.array(yard.centroid)
    radii = np.linalg.norm(final - c, axis=1)
    assert np.all(np.abs(radii - 1.5) < 0.15)
    angles = np.sort(np.arctan2(final[:, 1] - c[1], final[:, 0] - c[0]))
    gaps = np.diff(np.append(angles, angles[0] + 2 * math.pi))
    assert gaps.max() < math.radians(80)


def h_slots() -> np.ndarray:
    grid = np.array([(0, 0), (0, 1), (0, 2), (1, 1), (2, 0), (2, 1), (2, 2)], dtype=float)
    return (grid - grid.mean(axis=0)) * 1.2 + np.array([7.0, 5.0])


def test_letter_h_then_spiral(tmp_path: Path) -> None:
    record, events, traj = run_example("letter_h_spiral", tmp_path, "--no-gif")
    assert record["mission_finished"]
    spiral_start = frame_at(traj, event_time(events, "start", node=2))
    # at the hand-over every slot of the H was occupied
    formed = traj.robots[spiral_start]
    d = np.linalg.norm(formed[:, None, :] - h_slots()[None, :, :], axis=-1)
    assert d.min(axis=0).max() < 0.15
    # afterwards robot 0 travelled an outward spiral around (2.5, 5): three turns, radius to 1.5 m
    path = traj.robots[spiral_start:, 0, :] - np.array([2.5, 5.0])
    near = np.flatnonzero(np.linalg.norm(path, axis=1) < 0.1)
    assert len(near), "robot 0 never reached the spiral's centre"
    spiral = path[near[0] :]
    radius = np.linalg.norm(spiral, axis=1)
    angle = np.unwrap(np.arctan2(spiral[:, 1], spiral[:, 0]))
    assert angle[-1] - angle[0] > 2 * math.pi * 2.7
    assert abs(radius[-1] - 1.5) < 0.15
    # the radius grows with the angle (Archimedean), up to the tracking error
    expected = 1.5 * (angle - angle[0]) / (6 * math.pi)
    assert np.abs(radius - np.clip(expected, 0, 1.5)).max() < 0.3
    # the other robots stayed in the H
    others = traj.robots[-1, 1:]
    d = np.linalg.norm(others[:, None, :] - h_slots()[None, :, :], axis=-1)
    assert d.min(axis=1).max() < 0.15


def test_herd_switches_pen_when_near_the_lake(tmp_path: Path) -> None:
    record, events, traj = run_example("herd_switch_pen", tmp_path)
    assert record["mission_finished"] and record["replans"] == 1
    world = load_mission(EXAMPLES / "herd_switch_pen").world
    lake, south = world.region(1), world.region(2)
    t_trigger = event_time(events, "trigger", node=1)
    k = frame_at(traj, t_trigger)
    # at the trigger some robot was within 1 m of the lake, and none was before
    dist = np.array([[lake.distance(tuple(p)) for p in frame] for frame in traj.robots])
    assert dist[k].min() < 1.0
    assert dist[: max(k - 1, 0)].min() >= 1.0 - 1e-9
    # nobody ever entered the lake (radius 0.15 m)
    assert dist.min() > 0.15 - 1e-6
    # every sheep ended in the south pen
    assert all(south.contains(tuple(p)) for p in traj.objects[-1])
    gif = tmp_path / "replay.gif"
    assert gif.read_bytes()[:6] == b"GIF89a"


@pytest.mark.parametrize("name", sorted(p.name for p in EXAMPLES.iterdir()))
def test_examples_validate(name: str) -> None:
    result = runner.invoke(app, ["validate", str(EXAMPLES / name)])
    assert result.exit_code == 0, result.output
