"""``lan2cb fleet serve``: the built-in simulator as a ROS 2 fleet over DDS (issue 11).

Every DDS test talks over 127.0.0.1 only (``loopback=True``) on a domain of its own, and is skipped
when UDP on the loopback interface is unavailable.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("cyclonedds")

from tests.dds_fixtures import fresh_domain, need_loopback_dds
from typer.testing import CliRunner

from lan2cb.cli import app
from lan2cb.ros2.dds import DdsLink
from lan2cb.ros2.fleet import check_fleet, fleet_from_data, load_fleet
from lan2cb.ros2.messages import (
    Odometry,
    PoseStamped,
    Twist,
    Vector3,
    quaternion_to_yaw,
    stamp_to_seconds,
)
from lan2cb.ros2.serve import FleetServer, fleet_for_world, fleet_yaml
from lan2cb.world import load_world, world_from_data
from lan2cb.world.model import World

HERD_PEN = Path(__file__).parents[1] / "src" / "lan2cb" / "examples" / "herd_pen.yaml"
runner = CliRunner()


@pytest.fixture
def domain() -> int:
    return fresh_domain()


@pytest.fixture
def dds() -> None:
    need_loopback_dds()


def mixed_world() -> World:
    """A holonomic robot with a non-zero heading, a unicycle, a herdable, a target, a static."""
    return world_from_data(
        {
            "arena": {"xmin": 0, "xmax": 20, "ymin": 0, "ymax": 20},
            "dt": 0.05,
            "robots": [
                {"id": 0, "position": [5.0, 5.0], "heading": 0.7, "max_speed": 1.0},
                {
                    "id": 3,
                    "kind": "unicycle",
                    "position": [12.0, 10.0],
                    "heading": -0.4,
                    "max_speed": 1.0,
                    "max_turn_rate": 2.0,
                },
            ],
            "objects": [
                {"id": 0, "kind": "herdable", "position": [18.0, 18.0]},
                {"id": 1, "kind": "static", "position": [1.0, 18.0]},
                {"id": 2, "kind": "target", "position": [2, 2], "motion": {"velocity": [0.1, 0]}},
            ],
        }
    )


def rot(yaw: float, x: float, y: float) -> tuple[float, float]:
    return (math.cos(yaw) * x - math.sin(yaw) * y, math.sin(yaw) * x + math.cos(yaw) * y)


class Peer:
    """The other end (the bridge's side): Twist writers and pose readers on the fleet topics.

    A second participant in this process joins the loopback domain the server's link configured
    (so it is a plain ``DdsLink(domain)``: Cyclone allows one domain configuration per process).
    """

    def __init__(self, server: FleetServer) -> None:
        fleet = server.fleet
        self.link = DdsLink(fleet.domain)
        self.cmd = {r: self.link.writer(fleet.command_topic(r), Twist, "reliable", 10)
                    for r in fleet.robots}  # fmt: skip
        self.odom = {r: self.link.reader(fleet.pose_topic(r), Odometry, "best_effort", 50)
                     for r in fleet.robots}  # fmt: skip
        self.objects = {o: self.link.reader(fleet.object_topic(o), PoseStamped, "best_effort", 5)
                        for o in fleet.objects}  # fmt: skip

    def send(self, rid: int, vx: float = 0.0, vy: float = 0.0, wz: float = 0.0) -> None:
        self.link.write(self.cmd[rid], Twist(Vector3(vx, vy, 0.0), Vector3(0.0, 0.0, wz)))

    def wait(self, reader: Any, timeout: float = 5.0) -> Any:
        """The newest sample that arrives within ``timeout`` seconds."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            got = DdsLink.latest(reader)
            if got is not None:
                return got
            time.sleep(0.01)
        raise AssertionError("no sample arrived")

    def drive(self, rid: int, seconds: float, **twist: float) -> tuple[Odometry, Odometry]:
        """Send ``twist`` at 50 Hz for ``seconds``; the first and last odometry meanwhile."""
        first = last = None
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.send(rid, **twist)
            got = DdsLink.latest(self.odom[rid])
            if got is not None:
                first, last = first or got, got
            time.sleep(0.02)
        assert first is not None and last is not None
        return first, last


@pytest.fixture
def serving(dds: None, domain: int) -> Iterator[Callable[..., tuple[FleetServer, Peer]]]:
    """Start a server of a world in a background thread; a peer on its domain."""
    started: list[tuple[FleetServer, threading.Event, threading.Thread, Peer]] = []

    def start(world: World, **kwargs: Any) -> tuple[FleetServer, Peer]:
        server = FleetServer(world, fleet_for_world(world, domain), loopback=True, **kwargs)
        stop = threading.Event()
        peer = Peer(server)
        thread = threading.Thread(target=server.serve, args=(stop,), daemon=True)
        thread.start()
        started.append((server, stop, thread, peer))
        return server, peer

    yield start
    for server, stop, thread, peer in started:
        stop.set()
        thread.join(5)
        peer.link.close()
        server.close()


def pose_of(msg: Odometry) -> tuple[float, float, float, float]:
    p = msg.pose.pose
    return (p.position.x, p.position.y, quaternion_to_yaw(p.orientation),
            stamp_to_seconds(msg.header.stamp))  # fmt: skip


# -- fleet files --------------------------------------------------------------------------------


@pytest.mark.parametrize("world", [load_world(HERD_PEN), mixed_world()], ids=["herd_pen", "mixed"])
def test_fleet_for_world(world: World, tmp_path: Path) -> None:
    fleet = fleet_for_world(world, domain=17)
    assert check_fleet(fleet, world) == []
    assert fleet.domain == 17 and set(fleet.robots) == {r.id for r in world.robots}
    for robot in world.robots:
        assert fleet.robots[robot.id].kind == robot.kind
        assert fleet.command_topic(robot.id) == f"rt/robot{robot.id}/cmd_vel"
        assert fleet.pose_topic(robot.id) == f"rt/robot{robot.id}/odom"
    moving = {o.id for o in world.objects if o.kind != "static"}
    assert set(fleet.objects) == moving
    for oid in moving:
        assert fleet.object_topic(oid) == f"rt/lan2cb/object{oid}/pose"
    path = tmp_path / "fleet.yaml"
    path.write_text(fleet_yaml(fleet), encoding="utf-8")
    assert load_fleet(path, world=world) == fleet


# -- the server, in this process ------------------------------------------------------------------


def test_first_poses_and_holonomic_body_frame(serving: Callable[..., Any]) -> None:
    world = mixed_world()
    server, peer = serving(world, command_timeout_s=0.3)
    for robot in world.robots:
        x, y, yaw, _t = pose_of(peer.wait(peer.odom[robot.id]))
        assert (x, y) == pytest.approx(robot.position, abs=0.05)  # maybe a tick or two in
        assert yaw == pytest.approx(robot.heading, abs=1e-9)
    first = peer.wait(peer.odom[0])
    assert first.header.frame_id == "odom" and first.child_frame_id == "robot0/base_link"
    target = peer.wait(peer.objects[2])
    assert target.pose.position.x == pytest.approx(2.0, abs=0.2)

    a, b = peer.drive(0, 1.0, vx=0.5, vy=0.2)
    ax, ay, ayaw, at = pose_of(a)
    bx, by, byaw, bt = pose_of(b)
    assert bt - at > 0.5
    want = rot(0.7, 0.5, 0.2)  # R(yaw) * body velocity, the yaw stays 0.7
    assert ((bx - ax) / (bt - at), (by - ay) / (bt - at)) == pytest.approx(want, abs=0.03)
    assert ayaw == pytest.approx(0.7) and byaw == pytest.approx(0.7)
    body = b.twist.twist.linear
    assert (body.x, body.y) == pytest.approx((0.5, 0.2), abs=1e-6)
    assert server.commands[0] > 10 and server.commands[3] == 0

    # no more commands: the robot stops within the command timeout (and a tick or two)
    stopped_at = time.monotonic()
    while True:
        msg = peer.wait(peer.odom[0])
        if math.hypot(msg.twist.twist.linear.x, msg.twist.twist.linear.y) < 1e-9:
            break
        # within the 0.3 s command timeout and a tick or two (x 10 for a busy machine)
        assert time.monotonic() - stopped_at < (0.3 + 0.4) * 10, "the robot did not stop"
    assert server.timeouts[0] == 1

    # a muted robot's odometry stops; the others' goes on; unmuted it comes back
    server.mute(0)
    time.sleep(0.2)
    DdsLink.latest(peer.odom[0])
    time.sleep(0.3)
    assert DdsLink.latest(peer.odom[0]) is None
    assert peer.wait(peer.odom[3], 1.0) is not None
    server.unmute(0)
    assert peer.wait(peer.odom[0], 1.0) is not None


def test_unicycle_turns_and_drives(serving: Callable[..., Any]) -> None:
    world = mixed_world()
    server, peer = serving(world)
    peer.wait(peer.odom[3])
    a, b = peer.drive(3, 1.0, vx=0.4, wz=0.5)
    ax, ay, ayaw, at = pose_of(a)
    bx, by, byaw, bt = pose_of(b)
    span = bt - at
    assert span > 0.5
    assert math.remainder(byaw - ayaw, math.tau) / span == pytest.approx(0.5, abs=0.02)
    assert math.hypot(bx - ax, by - ay) / span == pytest.approx(0.4, abs=0.02)
    # it drives along its heading: the chord points at the mean heading
    assert math.atan2(by - ay, bx - ax) == pytest.approx((ayaw + byaw) / 2, abs=0.05)
    assert b.twist.twist.linear.x == pytest.approx(0.4, abs=1e-6)
    assert b.twist.twist.angular.z == pytest.approx(0.5, abs=1e-6)
    # reverse is not available: a negative speed only turns (in place)
    a, b = peer.drive(3, 0.6, vx=-0.4, wz=-1.0)
    (ax, ay, ayaw, at), (bx, by, byaw, bt) = pose_of(a), pose_of(b)
    assert math.hypot(bx - ax, by - ay) < 1e-4
    assert math.remainder(byaw - ayaw, math.tau) / (bt - at) == pytest.approx(-1.0, abs=0.02)
    assert server.commands[3] > 10


def test_step_conventions_exactly(dds: None, domain: int) -> None:
    """Stepped by hand: the held command moves each robot exactly per the conventions."""
    world = mixed_world()
    with FleetServer(world, fleet_for_world(world, domain), loopback=True, rate_hz=50) as server:
        assert server.dt == pytest.approx(0.02) and server.rate_hz == pytest.approx(50)
        peer = Peer(server)
        try:
            end = time.monotonic() + 5
            while not (server.commands[0] and server.commands[3]) and time.monotonic() < end:
                peer.send(0, 0.3, -0.4, 1.0)
                peer.send(3, 0.5, 0.0, 1.5)
                time.sleep(0.02)
                server.step()
            assert server.commands[0] and server.commands[3]
            time.sleep(0.05)  # let the last writes arrive, so no newer command comes in below
            server.step()
            p0, yaw0 = server.sim.robot_positions.copy(), server.headings().copy()
            server.step()
            p1, yaw1 = server.sim.robot_positions, server.headings()
            dt = server.dt
            assert tuple(p1[0] - p0[0]) == pytest.approx(rot(yaw0[0], 0.3 * dt, -0.4 * dt))
            assert yaw1[0] == pytest.approx(yaw0[0] + 1.0 * dt)
            assert yaw1[1] == pytest.approx(yaw0[1] + 1.5 * dt)
            assert tuple(p1[1] - p0[1]) == pytest.approx(rot(yaw1[1], 0.5 * dt, 0.0))

            # a non-finite command is counted and is a zero command
            peer.send(0, math.nan, 0.0, 0.0)
            time.sleep(0.05)
            server.step()
            before = server.sim.robot_positions[0].copy()
            server.step()
            assert server.invalid[0] == 1
            assert tuple(server.sim.robot_positions[0]) == tuple(before)
        finally:
            peer.link.close()


def test_mocap_robot_odometry_object_and_transform(dds: None, domain: int) -> None:
    """Another fleet file: a mocap robot (PoseStamped), an Odometry object, a shifted frame."""
    world = mixed_world()
    data = fleet_for_world(world, domain).model_dump()
    data["robots"][0]["pose"] = {"source": "mocap", "topic": "/vrpn/robot0/pose"}
    data["objects"][2] = {"topic": "target/odom", "message": "odometry"}
    data["transform"] = {"x": 10.0, "y": 0.0, "yaw": math.pi / 2}
    fleet = fleet_from_data(data)
    with FleetServer(world, fleet, loopback=True) as server:
        peer = DdsLink(domain)
        try:
            mocap = peer.reader("rt/vrpn/robot0/pose", PoseStamped, "best_effort", 5)
            target = peer.reader("rt/target/odom", Odometry, "best_effort", 5)
            got: dict[str, Any] = {}
            end = time.monotonic() + 5
            while len(got) < 2 and time.monotonic() < end:
                server.step()
                for key, reader in (("mocap", mocap), ("target", target)):
                    sample = DdsLink.latest(reader)
                    if sample is not None:
                        got[key] = sample
                time.sleep(0.02)
            pose = got["mocap"].pose
            # world (5, 5) heading 0.7 in a frame at (10, 0) turned by +90 degrees
            x, y, yaw = fleet.transform.to_fleet(5.0, 5.0, 0.7)
            assert (pose.position.x, pose.position.y) == pytest.approx((x, y))
            assert (x, y) == pytest.approx((5.0, 5.0))
            assert quaternion_to_yaw(pose.orientation) == pytest.approx(yaw) == 0.7 - math.pi / 2
            odom = got["target"]
            assert odom.child_frame_id == "object2"
            # the target moves at +0.1 m/s along world x: -0.1 along the fleet frame's y
            vel = odom.twist.twist.linear
            assert (vel.x, vel.y) == pytest.approx((0.0, -0.1), abs=1e-6)
        finally:
            peer.close()


# -- the command line ---------------------------------------------------------------------------


def test_cli_bad_input(tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    result = runner.invoke(app, ["fleet", "serve", str(missing)])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in result.output
    for flags, reason in [
        (["--rate", "0"], "--rate must be more than 0 Hz"),
        (["--domain", "233"], "--domain must be a DDS domain id from 0 to 232"),
        (["--command-timeout", "-1"], "--command-timeout must be more than 0 seconds"),
    ]:
        result = runner.invoke(app, ["fleet", "serve", str(HERD_PEN), *flags])
        assert result.exit_code == 2, flags
        assert result.stderr.strip().splitlines() == [f"error: {reason}, got {flags[1]}"]
    bad = tmp_path / "bad.yaml"
    bad.write_text("arena: {xmin: 0, xmax: 1, ymin: 0, ymax: 1}\nrobots: []\n", encoding="utf-8")
    result = runner.invoke(app, ["fleet", "serve", str(bad)])
    assert result.exit_code == 2 and result.stderr.startswith(f"error: {bad}: robots")


def test_cli_write_fleet_and_max_time(dds: None, domain: int, tmp_path: Path) -> None:
    out = tmp_path / "fleet.yaml"
    args = ["fleet", "serve", str(HERD_PEN), "--write-fleet", str(out), "--max-time", "0.5"]
    result = runner.invoke(app, [*args, "--loopback", "--domain", str(domain), "--rate", "40"])
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert lines[0] == "robot 0 (holonomic): rt/robot0/cmd_vel -> rt/robot0/odom"
    assert lines[9] == "... and 5 more"  # 4 robots + 10 objects, capped at 10 lines
    assert f"fleet file written to {out}" in lines
    assert f"serving herd_pen: 4 robots, 10 objects on DDS domain {domain} at 40 Hz" in lines[11]
    assert lines[-1].startswith("max time reached: stopped after 20 ticks, 0.50 s simulated")
    world = load_world(HERD_PEN)
    assert load_fleet(out, world=world) == fleet_for_world(world, domain)


@pytest.mark.parametrize(
    ("signum", "name"), [(signal.SIGINT, "SIGINT (Ctrl-C)"), (signal.SIGTERM, "SIGTERM")]
)
def test_cli_stops_on_signal(dds: None, domain: int, signum: int, name: str) -> None:
    cmd = [sys.executable, "-m", "lan2cb.cli", "fleet", "serve", str(HERD_PEN), "--loopback"]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([*cmd, "--domain", str(domain)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)  # fmt: skip
    try:
        assert proc.stdout is not None
        seen = []
        for line in proc.stdout:
            seen.append(line)
            if line.startswith("serving herd_pen"):
                break
        assert seen and seen[-1].startswith("serving"), seen
        time.sleep(0.3)
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=10)
    finally:
        proc.kill()
    assert proc.returncode == 130, (out, err)
    assert "Traceback" not in err and "Traceback" not in out
    last = out.strip().splitlines()[-1]
    assert last.startswith(f"interrupted by {name}: stopped after "), last
    assert "s simulated, 0 commands received" in last


def test_cli_missing_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    import lan2cb.ros2

    monkeypatch.setitem(sys.modules, "cyclonedds", None)
    for name in ("serve", "dds", "messages"):
        monkeypatch.delitem(sys.modules, f"lan2cb.ros2.{name}", raising=False)
        monkeypatch.delattr(lan2cb.ros2, name, raising=False)
    result = runner.invoke(app, ["fleet", "serve", str(HERD_PEN)])
    assert result.exit_code == 2
    assert result.stderr.strip() == (
        "error: ROS 2 support needs the ros2 extra: pip install 'lan2cb[ros2]'"
    )
