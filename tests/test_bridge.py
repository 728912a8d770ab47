"""The ROS 2 bridge (issue 11): ``run --fleet`` against ``fleet serve`` over DDS on 127.0.0.1.

Conventions (body-frame Twists realise the simulator's motion), the plant in-process against a
served fleet (first poses, stale poses held and reported, the start timeout), and end to end
through the command line in separate processes: a dataset mission succeeds on the fleet with the
trajectory of the in-process run; SIGINT sends zero Twists; a killed run's robots stop on the
fleet's command timeout; bad fleet files and a missing extra give one-line errors.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("cyclonedds")

from tests.dds_fixtures import fresh_domain, need_loopback_dds
from typer.testing import CliRunner

from lan2cb.cli import app
from lan2cb.errors import FleetError
from lan2cb.mission import load_mission
from lan2cb.ros2.bridge import FleetPlant, body_twist
from lan2cb.ros2.dds import DdsLink
from lan2cb.ros2.messages import Odometry, Twist
from lan2cb.ros2.serve import FleetServer, fleet_for_world, fleet_yaml
from lan2cb.sim import Simulator, Trajectory
from lan2cb.world import world_from_data
from lan2cb.world.model import World

ROOT = Path(__file__).resolve().parents[1]
A02 = ROOT / "data" / "missions" / "A02_charging_pads_return"
ENV = {**os.environ, "PYTHONUNBUFFERED": "1"}
runner = CliRunner()


@pytest.fixture
def domain() -> int:
    need_loopback_dds()
    return fresh_domain()


def two_robot_world(kind: str = "holonomic") -> World:
    return world_from_data(
        {
            "arena": {"xmin": 0, "xmax": 20, "ymin": 0, "ymax": 20},
            "robots": [
                {"id": 0, "position": [5.0, 5.0], "heading": 0.3, "kind": kind},
                {"id": 4, "position": [12.0, 9.0], "heading": -2.0, "kind": kind},
            ],
            "regions": [{"id": 0, "polygon": [[4, 4], [6, 4], [6, 6], [4, 6]]}],
        }
    )


# -- conventions ----------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["holonomic", "unicycle"])
def test_body_twist_gives_the_simulators_motion(kind: str) -> None:
    """A world velocity sent as the body Twist and applied as the fleet does moves the robot as
    the simulator moves it for the velocity itself (holonomic: exactly R(h) R(-h) u)."""
    rng = np.random.default_rng(3)
    world = two_robot_world(kind)
    direct, served = Simulator(world), Simulator(world)
    for _ in range(200):
        u = rng.uniform(-1.2, 1.2, size=(2, 2))
        twists = [
            body_twist(tuple(u[i]), float(direct.robot_headings[i]), kind, 1.0, 4.0, world.dt)
            for i in range(2)
        ]
        applied = np.zeros((2, 2))
        for i, tw in enumerate(twists):
            h = float(served.robot_headings[i])
            if kind == "holonomic":
                c, s = math.cos(h), math.sin(h)
                applied[i] = (c * tw.linear.x - s * tw.linear.y, s * tw.linear.x + c * tw.linear.y)
            elif abs(tw.linear.x) > 1e-9 or abs(tw.angular.z) > 1e-9:
                a = h + tw.angular.z * world.dt
                applied[i] = max(tw.linear.x, 1e-6) * np.array([math.cos(a), math.sin(a)])
        direct.step(u)
        served.step(applied)
        assert np.allclose(direct.robot_positions, served.robot_positions, atol=1e-5)


def test_body_twist_examples() -> None:
    t = body_twist((0.0, 1.0), math.pi / 2, "holonomic", 1.0, 4.0, 0.05)
    assert (round(t.linear.x, 12), round(t.linear.y, 12), t.angular.z) == (1.0, 0.0, 0.0)
    t = body_twist((1.0, 0.0), math.pi / 2, "unicycle", 1.0, 2.0, 0.05)
    assert t.angular.z == pytest.approx(-2.0) and 0.0 <= t.linear.x < 0.2
    assert body_twist((math.nan, 0.0), 0.0, "holonomic", 1.0, 2.0, 0.05) == Twist()
    assert body_twist((0.0, 0.0), 1.0, "unicycle", 1.0, 2.0, 0.05) == Twist()


# -- the plant against a served fleet, in-process ------------------------------------------------


@pytest.fixture
def served(domain: int) -> Iterator[FleetServer]:
    world = two_robot_world()
    server = FleetServer(world, fleet_for_world(world, domain), loopback=True)
    stop = threading.Event()
    thread = threading.Thread(target=server.serve, args=(stop,), daemon=True)
    thread.start()
    yield server
    stop.set()
    thread.join(5)
    server.close()


def test_plant_drives_the_fleet_and_holds_a_stale_robot(served: FleetServer) -> None:
    world = two_robot_world().model_copy()
    moved = world.model_copy(
        update={"robots": [r.model_copy(update={"position": (1.0, 1.0)}) for r in world.robots]}
    )
    fleet = served.fleet.model_copy(update={"stale_pose_s": 0.3})
    with FleetPlant(moved, fleet, loopback=True) as plant:
        measured = plant.wait_for_poses(5.0)
        assert [r.position for r in measured.robots] == [(5.0, 5.0), (12.0, 9.0)]
        assert measured.robots[1].heading == pytest.approx(-2.0)
        plant.start()
        assert len(plant.trajectory) == 1
        v = np.array([[0.5, 0.0], [0.0, 0.5]])
        for _ in range(20):  # 1 s at dt 0.05
            plant.step(v)
        assert plant.time == pytest.approx(1.0) and plant.tick == 20
        pos = plant.robot_positions
        assert pos[0][0] == pytest.approx(5.45, abs=0.06) and pos[0][1] == pytest.approx(5.0)
        assert pos[1][1] == pytest.approx(9.45, abs=0.06)
        assert plant.robot_velocities[0][0] == pytest.approx(0.5, abs=0.05)
        assert plant.coverages()[0] > 0
        assert plant.drain_faults() == []

        served.mute(4)
        for _ in range(12):  # 0.6 s: robot 4's pose goes stale after 0.3 s
            plant.step(v)
        faults = plant.drain_faults()
        assert [(f[0], f[1]) for f in faults] == [("robot", 4)], faults
        assert "robot 4: no pose on rt/robot4/odom" in faults[0][2] and "held" in faults[0][2]
        assert plant.stale == [("robot", 4)]
        held_at = served.sim.robot_positions[1].copy()
        for _ in range(6):
            plant.step(v)
        assert np.allclose(served.sim.robot_positions[1], held_at, atol=1e-9)  # zero Twists
        assert plant.drain_faults() == []  # reported once

        served.unmute(4)
        for _ in range(6):
            plant.step(v)
        assert plant.stale == []
        assert served.sim.robot_positions[1][1] > held_at[1] + 0.05  # driven again
        assert len(plant.trajectory) == 1 + plant.tick
    # closed: the last commands were zero Twists
    time.sleep(0.2)
    before = served.sim.robot_positions.copy()
    time.sleep(0.2)
    assert np.allclose(served.sim.robot_positions, before, atol=1e-9)


def test_start_timeout_names_what_is_missing(domain: int) -> None:
    world = two_robot_world()
    fleet = fleet_for_world(world, domain)
    with FleetPlant(world, fleet, loopback=True) as plant:
        t0 = time.monotonic()
        with pytest.raises(FleetError) as err:
            plant.wait_for_poses(0.6)
        assert 0.5 < time.monotonic() - t0 < 0.6 * 10  # the 0.6 s wait (x 10: a busy machine)
    text = str(err.value)
    assert "robot 0 (rt/robot0/odom), robot 4 (rt/robot4/odom)" in text
    assert f"after 0.6 s: is the fleet running on DDS domain {domain} (loopback)?" in text


def test_watchdog_holds_robots_when_the_loop_stalls(served: FleetServer) -> None:
    with FleetPlant(two_robot_world(), served.fleet, loopback=True, hold_after_s=0.2) as plant:
        plant.wait_for_poses(5.0)
        plant.start()
        for _ in range(4):
            plant.step(np.array([[0.5, 0.0], [0.5, 0.0]]))
        time.sleep(0.5)  # the loop stalls (a replan waiting for the LLM): robots are held
        assert plant.watchdog_holds == 1
        before = served.sim.robot_positions.copy()
        time.sleep(0.2)
        assert np.allclose(served.sim.robot_positions, before, atol=1e-9)


# -- end to end through the command line -----------------------------------------------------------


def serve(mission: Path, domain: int, fleet_file: Path) -> subprocess.Popen[str]:
    """``lan2cb fleet serve`` in its own process, once it is serving."""
    cmd = [sys.executable, "-m", "lan2cb.cli", "fleet", "serve", str(mission), "--loopback",
           "--domain", str(domain), "--write-fleet", str(fleet_file)]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    assert proc.stdout is not None
    for line in proc.stdout:
        if line.startswith("serving"):
            return proc
    proc.kill()
    raise AssertionError(f"fleet serve did not start: {proc.communicate()}")


def stop(proc: subprocess.Popen[str]) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()


def run_cmd(mission: Path, fleet_file: Path, out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "lan2cb.cli", "run", str(mission), "--fleet", str(fleet_file),
            "--loopback", "--out", str(out), "--no-gif", *extra]  # fmt: skip


def test_dataset_mission_on_the_fleet_matches_the_simulator(domain: int, tmp_path: Path) -> None:
    fleet_file = tmp_path / "fleet.yaml"
    fleet = serve(A02, domain, fleet_file)
    try:
        done = subprocess.run(run_cmd(A02, fleet_file, tmp_path / "fleet_run"), capture_output=True,
                              text=True, env=ENV, timeout=120)  # fmt: skip
    finally:
        stop(fleet)
    assert done.returncode == 0, (done.stdout, done.stderr)
    assert "Traceback" not in done.stderr
    assert "fleet connected: 2 robots" in done.stdout
    record = json.loads((tmp_path / "fleet_run" / "result.json").read_text(encoding="utf-8"))
    assert record["mission_finished"] and record["success"], record
    assert record["faults"] == 0
    local = runner.invoke(app, ["run", str(A02), "--out", str(tmp_path / "sim_run"), "--no-gif"])
    assert local.exit_code == 0, local.output
    a = Trajectory.load(tmp_path / "fleet_run" / "trajectory.npz")
    b = Trajectory.load(tmp_path / "sim_run" / "trajectory.npz")
    # real time on both sides: a loaded machine delays some commands by a tick or more (on a quiet
    # one the trajectories are identical), which shifts the fleet's frames in time. So the paths
    # are compared where they go, not when: every fleet position lies near the simulated path of
    # its robot, and both runs end in the same places.
    ends = np.linalg.norm(a.robots[-1] - b.robots[-1], axis=1)
    path = max(
        float(
            np.min(
                np.linalg.norm(a.robots[:, r, None] - b.robots[None, :, r], axis=2), axis=1
            ).max()
        )
        for r in range(a.robots.shape[1])
    )
    about = (
        f"frames {len(a)} vs {len(b)}, off the simulated path {path:.3f} m, ends {ends.max():.3f} m"
    )
    assert len(a) > 100 and len(b) > 100, about
    assert path < 0.25 and float(ends.max()) < 0.1, about
    # the run folder works as for simulated runs: report and validate
    assert (tmp_path / "fleet_run" / "report.html").is_file()
    checked = runner.invoke(app, ["validate", str(tmp_path / "fleet_run")])
    assert checked.exit_code == 0, checked.output
    session = (tmp_path / "fleet_run" / "session.jsonl").read_text(encoding="utf-8")
    assert "ROS 2 fleet on DDS domain" in session
    replayed = runner.invoke(app, ["replay", str(tmp_path / "fleet_run")])
    assert replayed.exit_code == 0, replayed.output
    assert "the recording drove a ROS 2 fleet on DDS domain" in replayed.output
    assert "replay ran on the simulator" in replayed.output


def commands_listener(domain: int, robots: list[int]) -> tuple[DdsLink, dict[int, object]]:
    from lan2cb.ros2.fleet import dds_topic

    link = DdsLink(domain, loopback=True)
    readers = {
        r: link.reader(dds_topic("cmd_vel", f"robot{r}"), Twist, "reliable", 100) for r in robots
    }
    return link, readers


def odom_reader(link: DdsLink, robot: int) -> object:
    from lan2cb.ros2.fleet import dds_topic

    return link.reader(dds_topic("odom", f"robot{robot}"), Odometry, "best_effort", 5)


def wait_for_motion(link: DdsLink, reader: object, timeout: float = 30.0) -> None:
    """Until the robot's odometry shows it moving."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        msg = DdsLink.latest(reader)  # type: ignore[arg-type]
        if msg is not None and math.hypot(msg.twist.twist.linear.x, msg.twist.twist.linear.y) > 0.1:
            return
        time.sleep(0.02)
    raise AssertionError("the robot never moved")


def test_ctrl_c_sends_zero_twists(domain: int, tmp_path: Path) -> None:
    fleet_file = tmp_path / "fleet.yaml"
    fleet = serve(A02, domain, fleet_file)
    link, readers = commands_listener(domain, [0, 1])
    try:
        run = subprocess.Popen(run_cmd(A02, fleet_file, tmp_path / "run"), stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, env=ENV)  # fmt: skip
        wait_for_motion(link, odom_reader(link, 0))
        last: dict[int, Twist] = {}
        for r, reader in readers.items():
            last[r] = DdsLink.latest(reader)  # type: ignore[arg-type]
        assert any(abs(t.linear.x) + abs(t.linear.y) > 0.05 for t in last.values() if t), last
        run.send_signal(signal.SIGINT)
        out, err = run.communicate(timeout=20)
        time.sleep(0.2)
        for r, reader in readers.items():
            final = DdsLink.latest(reader)  # type: ignore[arg-type]
            assert final == Twist(), (r, final)
    finally:
        link.close()
        stop(fleet)
    assert run.returncode == 130, (out, err)
    assert "Traceback" not in err
    record = json.loads((tmp_path / "run" / "result.json").read_text(encoding="utf-8"))
    assert record["stop_reason"] == "interrupted"


def test_killed_run_stops_on_the_fleets_command_timeout(domain: int, tmp_path: Path) -> None:
    fleet_file = tmp_path / "fleet.yaml"
    fleet = serve(A02, domain, fleet_file)
    link = DdsLink(domain, loopback=True)
    odom = odom_reader(link, 0)
    try:
        run = subprocess.Popen(run_cmd(A02, fleet_file, tmp_path / "run"), stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, env=ENV)  # fmt: skip
        wait_for_motion(link, odom)
        run.kill()  # SIGKILL: no zero Twist; the fleet's 0.5 s command timeout stops the robots
        run.communicate(timeout=10)
        time.sleep(0.8)
        DdsLink.latest(odom)  # type: ignore[arg-type]
        time.sleep(0.2)
        msg = DdsLink.latest(odom)  # type: ignore[arg-type]
        assert msg is not None
        assert math.hypot(msg.twist.twist.linear.x, msg.twist.twist.linear.y) < 1e-9
    finally:
        link.close()
        stop(fleet)


def test_bad_fleet_file_one_line_errors(tmp_path: Path) -> None:
    world = load_mission(A02 / "mission.yaml").world
    bad = tmp_path / "fleet.yaml"
    text = fleet_yaml(fleet_for_world(world)).replace("kind: holonomic", "kind: unicycle", 1)
    bad.write_text(text.replace("domain: 0", "domain: 999"), encoding="utf-8")
    result = runner.invoke(
        app, ["run", str(A02), "--fleet", str(bad), "--out", str(tmp_path / "r")]
    )
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert lines and all(line.startswith(f"error: {bad}: ") for line in lines), lines
    assert any("domain" in line for line in lines)
    assert not (tmp_path / "r").exists()
    missing = runner.invoke(app, ["run", str(A02), "--fleet", str(tmp_path / "none.yaml")])
    assert missing.exit_code == 2 and "none.yaml" in missing.stderr
    stray = runner.invoke(app, ["run", str(A02), "--loopback", "--out", str(tmp_path / "r")])
    assert stray.exit_code == 2 and "--loopback is only for --fleet" in stray.stderr


def test_no_fleet_answering_is_a_clear_failure(domain: int, tmp_path: Path) -> None:
    world = load_mission(A02 / "mission.yaml").world
    fleet_file = tmp_path / "fleet.yaml"
    fleet = fleet_for_world(world, domain).model_copy(update={"start_timeout_s": 0.5})
    fleet_file.write_text(fleet_yaml(fleet), encoding="utf-8")
    result = runner.invoke(
        app,
        ["run", str(A02), "--fleet", str(fleet_file), "--loopback", "--out", str(tmp_path / "r")],
    )
    assert result.exit_code == 1, result.output
    assert "error: no pose from robot 0 (rt/robot0/odom), robot 1 (rt/robot1/odom)" in result.stderr
    assert "Traceback" not in result.output


def test_fleet_without_the_extra_names_the_install(monkeypatch: pytest.MonkeyPatch) -> None:
    import lan2cb.ros2

    monkeypatch.setitem(sys.modules, "cyclonedds", None)
    for name in ("bridge", "dds", "messages", "serve"):
        monkeypatch.delitem(sys.modules, f"lan2cb.ros2.{name}", raising=False)
        monkeypatch.delattr(lan2cb.ros2, name, raising=False)
    fleet = ROOT / "examples" / "fleets" / "herd_pen_fleet.yaml"
    result = runner.invoke(app, ["run", str(A02), "--fleet", str(fleet)])
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        "error: ROS 2 support needs the ros2 extra: pip install 'lan2cb[ros2]'"
    )


def test_measured_poses_outside_the_arena_are_refused(served: FleetServer) -> None:
    shifted = served.fleet.model_copy(
        update={"transform": served.fleet.transform.model_copy(update={"x": 30.0})}
    )
    with (
        FleetPlant(two_robot_world(), shifted, loopback=True) as plant,
        pytest.raises(FleetError) as err,
    ):
        plant.wait_for_poses(5.0)
    text = str(err.value)
    assert text.startswith("the fleet's measured poses do not fit the world: robot 0 at (35, 5)")
    assert "check the fleet file's transform" in text
