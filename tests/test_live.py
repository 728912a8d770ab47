"""The live view (:mod:`lan2cb.viz.live`) watched by clients that are not ours: Foxglove's own
``@foxglove/ws-protocol`` client under Node (``tests/node/live_client.mjs``) and a plain
``websockets`` client speaking the protocol, both against a real run of an example plan; and the
run never waiting for a viewer (none, or one that stops reading).

The Node test needs ``node`` and ``tests/node/node_modules`` (``npm ci --prefix tests/node``); it
is skipped without them unless ``LAN2CB_REQUIRE_NODE=1`` (CI), where it fails instead.
"""

from __future__ import annotations

import asyncio
import base64
import json
import math
import os
import shutil
import socket
import struct
import subprocess
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("foxglove", reason="the live view needs foxglove-sdk (the live extra)")
websockets = pytest.importorskip("websockets")
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory  # noqa: E402

from lan2cb.bt import tree_from_data  # noqa: E402
from lan2cb.mission import Mission, load_mission, mission_path  # noqa: E402
from lan2cb.runtime.plan import Plan, Unit  # noqa: E402
from lan2cb.runtime.runfolder import execute, run_plan_folder  # noqa: E402
from lan2cb.runtime.stopping import StopRequest  # noqa: E402
from lan2cb.viz import live as live_module  # noqa: E402
from lan2cb.viz.live import LiveView  # noqa: E402
from lan2cb.viz.scene import (  # noqa: E402
    BODIES_TOPIC,
    GOALS_TOPIC,
    LOG_TOPIC,
    OBJECT_POSES_TOPIC,
    ROBOT_POSES_TOPIC,
    TF_TOPIC,
    TREE_TOPIC,
    WORLD_TOPIC,
)
from lan2cb.world import world_from_data  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples" / "plans"
NODE_DIR = ROOT / "tests" / "node"
TOPICS = {WORLD_TOPIC, BODIES_TOPIC, TF_TOPIC, ROBOT_POSES_TOPIC, OBJECT_POSES_TOPIC, GOALS_TOPIC,
          TREE_TOPIC, LOG_TOPIC}  # fmt: skip
SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
"""What current Foxglove clients offer; foxglove-sdk's server takes the first only."""
WAIT_S = 40.0
"""Most wall seconds a client waits for what it expects (generous: a loaded 2-core machine)."""


def region_names(mission: Mission) -> set[str]:
    return {r.name or f"region {r.id}" for r in mission.world.regions}


def strip_forbidden(text: str) -> str:
    return text.removesuffix(" (forbidden)")


# -- a run with a live view, in a background thread -----------------------------------------------


@dataclass
class LiveRun:
    """A run of an example plan into ``out`` with ``view``, in a thread; ``stop`` ends it."""

    mission: Mission
    view: LiveView
    stop: StopRequest
    thread: threading.Thread
    result: dict[str, Any] = field(default_factory=dict)

    def wait(self, timeout: float) -> dict[str, Any]:
        """The run's result record, once it ended (within ``timeout`` wall seconds)."""
        self.thread.join(timeout)
        assert not self.thread.is_alive(), f"the run did not end within {timeout:g} s"
        if "error" in self.result:
            raise self.result["error"]
        return self.result["record"]

    def wait_ticking(self, timeout: float = WAIT_S) -> None:
        """Until the run sent its first poses (the sandbox is up and the steps go)."""
        end = time.monotonic() + timeout
        while self.view.sent == 0:
            assert self.thread.is_alive(), f"the run ended without a step: {self.result}"
            assert time.monotonic() < end, f"no step within {timeout:g} s"
            time.sleep(0.05)


@contextmanager
def live_run(example: str, out: Path, *, speed: float,
             max_time: float | None = None) -> Iterator[LiveRun]:  # fmt: skip
    """Start the example plan ``example`` with a live view on a free port (its default log
    lines); on leaving, stop the run (if still going), wait for it, close the view, and raise
    what the run raised, if anything."""
    folder = EXAMPLES / example
    mission = load_mission(mission_path(folder))
    view = LiveView(mission.world, port=0, speed=speed)
    stop = StopRequest()
    result: dict[str, Any] = {}

    def go() -> None:
        try:
            result["record"] = run_plan_folder(folder, out / "run", gif=False, live=view,
                                               stop=stop, max_time=max_time)[1]  # fmt: skip
        except BaseException as exc:  # handed to the test's thread by LiveRun.wait
            result["error"] = exc

    thread = threading.Thread(target=go, name=f"live run {example}", daemon=True)
    run = LiveRun(mission, view, stop, thread, result)
    thread.start()
    try:
        yield run
    finally:
        stop.request()
        thread.join(60.0)
        closing = threading.Thread(target=view.close, daemon=True)
        closing.start()
        closing.join(30.0)
        assert not closing.is_alive(), "LiveView.close() did not return within 30 s"
        if "error" in result:
            raise result["error"]


# -- a plain Python client of the Foxglove WebSocket protocol -------------------------------------


def protobuf_decoder(channel: dict[str, Any]) -> Callable[[bytes], Any]:
    """The message class of an advertised protobuf channel, built from its FileDescriptorSet."""
    files = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"])).file
    pool = descriptor_pool.DescriptorPool()
    added: set[str] = set()
    pending = list(files)
    while pending:  # dependencies first, whatever order the set lists them in
        ready = [f for f in pending if set(f.dependency) <= added]
        assert ready, f"{channel['topic']}: the schema lacks a dependency of {pending[0].name}"
        for f in ready:
            pool.Add(f)
            added.add(f.name)
            pending.remove(f)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))
    return cls.FromString


def decoder(channel: dict[str, Any]) -> Callable[[bytes], Any]:
    if channel["encoding"] == "json":
        return json.loads
    assert channel["encoding"] == "protobuf", channel
    assert channel.get("schemaEncoding") == "protobuf", channel
    return protobuf_decoder(channel)


@dataclass
class Seen:
    """What a client saw: the advertised channels and, per topic, (wall seconds since it
    subscribed, decoded message) in arrival order."""

    subprotocol: str | None = None
    channels: dict[int, dict[str, Any]] = field(default_factory=dict)
    messages: dict[str, list[tuple[float, Any]]] = field(default_factory=dict)
    subscribed_at: float | None = None

    def of(self, topic: str) -> list[Any]:
        return [m for _, m in self.messages.get(topic, [])]

    def first_after(self, topic: str) -> float | None:
        got = self.messages.get(topic)
        return got[0][0] if got else None


async def _watch(url: str, done: Callable[[Seen], bool], seconds: float) -> Seen:
    seen = Seen()
    decoders: dict[int, Callable[[bytes], Any]] = {}
    topics: dict[int, str] = {}
    async with websockets.connect(url, subprotocols=SUBPROTOCOLS, max_size=None) as ws:
        seen.subprotocol = ws.subprotocol
        end = time.monotonic() + seconds
        while time.monotonic() < end and not done(seen):
            try:
                frame = await asyncio.wait_for(
                    ws.recv(), min(0.5, max(0.01, end - time.monotonic()))
                )
            except TimeoutError:
                continue
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg.get("op") == "advertise":
                    subs = []
                    for channel in msg["channels"]:
                        cid = int(channel["id"])
                        seen.channels[cid] = channel
                        decoders[cid] = decoder(channel)
                        topics[cid] = channel["topic"]
                        subs.append({"id": cid, "channelId": cid})  # subscription id = channel id
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                    if seen.subscribed_at is None:
                        seen.subscribed_at = time.monotonic()
                continue
            if frame[0] != 1:  # only message data (opcode 1) is expected
                continue
            sid = struct.unpack_from("<I", frame, 1)[0]
            payload = bytes(frame[13:])
            since = time.monotonic() - (seen.subscribed_at or time.monotonic())
            seen.messages.setdefault(topics[sid], []).append((since, decoders[sid](payload)))
    return seen


def watch(url: str, done: Callable[[Seen], bool], seconds: float = WAIT_S) -> Seen:
    """Connect, subscribe to every advertised channel, and collect until ``done`` or
    ``seconds``."""
    return asyncio.run(_watch(url, done, seconds))


def xy_of_poses(msg: Any) -> list[tuple[float, float]]:
    return [(p.position.x, p.position.y) for p in msg.poses]


def robot_frames(msg: Any) -> dict[str, tuple[float, float]]:
    return {tf.child_frame_id: (tf.translation.x, tf.translation.y) for tf in msg.transforms
            if tf.child_frame_id.startswith("robot")}  # fmt: skip


def moved(messages: list[Any], xy: Callable[[Any], Any]) -> bool:
    return len(messages) >= 2 and any(xy(m) != xy(messages[0]) for m in messages[1:])


def robot_entities(msg: Any) -> list[str]:
    return [e.id for e in msg.entities if e.id.startswith("robot")]


def region_texts(msg: Any) -> set[str]:
    return {t.text for e in msg.entities if e.id.startswith("region") for t in e.texts}


# -- Foxglove's own client, under Node ------------------------------------------------------------


def node_or_skip() -> str:
    """The ``node`` executable, with ``tests/node/node_modules`` installed; skips (or fails, with
    ``LAN2CB_REQUIRE_NODE=1``) when either is missing."""
    node = shutil.which("node")
    if node is None:
        missing = "node is not on PATH"
    elif not (NODE_DIR / "node_modules" / "@foxglove" / "ws-protocol").is_dir():
        missing = "tests/node/node_modules is missing: run npm ci --prefix tests/node"
    else:
        return node
    if os.environ.get("LAN2CB_REQUIRE_NODE") == "1":
        pytest.fail(f"{missing} (LAN2CB_REQUIRE_NODE=1: the Node client test must run)")
    pytest.skip(missing)


def test_foxglove_ws_protocol_client_sees_the_scene_and_the_robots_move(tmp_path: Path) -> None:
    node = node_or_skip()
    with live_run("herd_switch_pen", tmp_path, speed=1.0, max_time=40.0) as run:
        done = subprocess.run(
            [node, str(NODE_DIR / "live_client.mjs"), run.view.url, "--seconds", str(WAIT_S)],
            capture_output=True, text=True, timeout=WAIT_S + 20, cwd=NODE_DIR,
        )  # fmt: skip
    assert done.returncode == 0, done.stderr
    lines = [line for line in done.stdout.splitlines() if line.strip()]
    assert len(lines) == 1, done.stdout
    got = json.loads(lines[0])
    world = run.mission.world
    assert got["errors"] == [] and got["decode_errors"] == [], got
    assert got["subprotocol"] == "foxglove.sdk.v1"
    assert {c["topic"] for c in got["channels"]} == TOPICS
    for c in got["channels"]:
        expected = ("json", "jsonschema") if c["topic"] == TREE_TOPIC else ("protobuf", "protobuf")
        assert (c["encoding"], c["schemaEncoding"]) == expected, c
        assert c["schemaName"].startswith("foxglove.") or c["topic"] == TREE_TOPIC, c
    assert got["robot_entities"] == len(world.robots), got
    assert got["robot_ids"] == sorted(r.id for r in world.robots), got
    assert got["object_entities"] == len(world.objects), got
    assert {strip_forbidden(t) for t in got["regions"]} == region_names(run.mission), got
    assert "lake (forbidden)" in got["regions"], got
    assert got["robot_frames"] == sorted(f"robot{r.id}" for r in world.robots), got
    assert got["robot_poses"] == len(world.robots), got
    assert got["poses_moved"] and got["tf_moved"], got


# -- the protocol, spoken by a plain Python client ------------------------------------------------


def test_python_client_sees_world_bodies_frames_tree_and_log(tmp_path: Path) -> None:
    with live_run("visit_gather_enclose", tmp_path, speed=1.0, max_time=40.0) as run:
        world = run.mission.world
        ids = sorted(r.id for r in world.robots)
        frames = {f"robot{i}" for i in ids}
        tree_nodes = {0, 1, 2, 3, 4}  # examples/plans/visit_gather_enclose/plan/bt.json

        def complete(seen: Seen) -> bool:
            return (
                bool(seen.of(WORLD_TOPIC)) and bool(seen.of(BODIES_TOPIC))
                and moved(seen.of(ROBOT_POSES_TOPIC), xy_of_poses)
                and moved(seen.of(TF_TOPIC), robot_frames)
                and any(n["status"] == "Running" for m in seen.of(TREE_TOPIC) for n in m["nodes"])
                and any("node 3 started" in m.message for m in seen.of(LOG_TOPIC))
            )  # fmt: skip

        seen = watch(run.view.url, complete)
    assert seen.subprotocol == "foxglove.sdk.v1"
    assert {c["topic"] for c in seen.channels.values()} == TOPICS
    assert seen.of(WORLD_TOPIC), "no /world message"
    for msg in seen.of(WORLD_TOPIC):
        assert {strip_forbidden(t) for t in region_texts(msg)} == region_names(run.mission)
        assert {e.id for e in msg.entities} >= {
            "arena",
            *(f"obstacle{o.id}" for o in world.obstacles),
        }
    assert seen.of(BODIES_TOPIC), "no /bodies message"
    for msg in seen.of(BODIES_TOPIC):
        assert sorted(robot_entities(msg)) == sorted(f"robot{i}" for i in ids)
        for e in msg.entities:
            assert e.frame_id == e.id and e.frame_locked, e.id  # each locked to its own frame
    tfs = seen.of(TF_TOPIC)
    assert tfs, "no /tf message"
    for msg in tfs:
        assert set(robot_frames(msg)) == frames
        assert {tf.parent_frame_id for tf in msg.transforms} == {"world"}
    assert moved(tfs, robot_frames), "the /tf robot frames never moved"
    poses = seen.of(ROBOT_POSES_TOPIC)
    assert poses and all(len(m.poses) == len(ids) and m.frame_id == "world" for m in poses)
    assert moved(poses, xy_of_poses), "the /robots/poses never moved"
    # /tf and /robots/poses agree (the same step's positions, in world order)
    last_tf = robot_frames(tfs[-1])
    assert any(xy_of_poses(p) == [last_tf[f"robot{i}"] for i in ids] for p in poses)
    trees = seen.of(TREE_TOPIC)
    assert trees, "no /tree message"
    for msg in trees:
        assert {n["idx"] for n in msg["nodes"]} == tree_nodes
        assert all(n["status"] in ("Idle", "Running", "Success", "Failure") for n in msg["nodes"])
        assert msg["nodes"][0]["idx"] == 0 and msg["text"]
    assert any(n["status"] == "Running" for m in trees for n in m["nodes"])
    logs = [m.message for m in seen.of(LOG_TOPIC)]
    # report.html's lines (viz.report.event_text): both actions of the Parallel start at once
    for node in (2, 3):
        assert any(line.startswith(f"node {node} started: ") for line in logs), logs
    assert all(m.name == "lan2cb" for m in seen.of(LOG_TOPIC))


def test_a_late_viewer_gets_the_world_and_bodies_on_subscribing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # no periodic resending: the only way a late viewer sees the scene is the resend on subscribe
    monkeypatch.setattr(live_module, "SCENE_EVERY_S", 1e6)
    with live_run("visit_gather_enclose", tmp_path, speed=1.0, max_time=40.0) as run:
        run.wait_ticking()
        time.sleep(1.0)  # well after the scene went out before planning and at the first step
        assert run.thread.is_alive(), "the run ended before the late viewer came"
        seen = watch(run.view.url, lambda s: bool(s.of(WORLD_TOPIC) and s.of(BODIES_TOPIC)))
    for topic in (WORLD_TOPIC, BODIES_TOPIC):
        assert seen.of(topic), f"a viewer that connected late got no {topic}"
        # promptly: the next step after subscribing (20 steps a second at speed 1), not the
        # next periodic resend; the bound is generous for a loaded machine
        after = seen.first_after(topic)
        assert after is not None and after < 20.0, (topic, after)
    assert sorted(robot_entities(seen.of(BODIES_TOPIC)[0])) == sorted(
        f"robot{r.id}" for r in run.mission.world.robots
    )
    assert {strip_forbidden(t) for t in region_texts(seen.of(WORLD_TOPIC)[0])} == region_names(
        run.mission
    )


# -- the run never waits for a viewer -------------------------------------------------------------


def _plain_record(example: str, out: Path) -> dict[str, Any]:
    return run_plan_folder(EXAMPLES / example, out, gif=False)[1]


def test_a_live_view_without_viewer_does_not_change_the_run(tmp_path: Path) -> None:
    plain = _plain_record("visit_gather_enclose", tmp_path / "plain")
    with live_run("visit_gather_enclose", tmp_path, speed=0.0) as run:
        record = run.wait(120.0)
    assert record["stop_reason"] == plain["stop_reason"] == "mission_finished"
    assert record["ticks"] == plain["ticks"]
    assert record["sim_time_s"] == plain["sim_time_s"]
    assert run.view.sent > 0  # it did send, to nobody


class StalledViewer:
    """A viewer over a bare socket with a small receive buffer: it does the handshake, reads the
    advertisements, subscribes to every channel and then never reads again."""

    def __init__(self, host: str, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        self.sock.settimeout(WAIT_S)
        self.sock.connect((host, port))
        self.buffer = b""
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall(
            (f"GET / HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n"
             f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
             f"Sec-WebSocket-Protocol: {SUBPROTOCOLS[0]}\r\n\r\n").encode()
        )  # fmt: skip
        head = self._until(b"\r\n\r\n")
        assert head.split(b"\r\n", 1)[0].split()[1] == b"101", head
        channels: dict[int, str] = {}
        while set(channels.values()) != TOPICS:
            opcode, payload = self._frame()
            if opcode == 1 and json.loads(payload).get("op") == "advertise":
                channels |= {int(c["id"]): c["topic"] for c in json.loads(payload)["channels"]}
        subs = [{"id": cid, "channelId": cid} for cid in channels]
        self._send_text(json.dumps({"op": "subscribe", "subscriptions": subs}))

    def _until(self, end: bytes) -> bytes:
        while end not in self.buffer:
            chunk = self.sock.recv(65536)
            assert chunk, "the server closed the connection"
            self.buffer += chunk
        head, _, self.buffer = self.buffer.partition(end)
        return head

    def _take(self, n: int) -> bytes:
        while len(self.buffer) < n:
            chunk = self.sock.recv(65536)
            assert chunk, "the server closed the connection"
            self.buffer += chunk
        out, self.buffer = self.buffer[:n], self.buffer[n:]
        return out

    def _frame(self) -> tuple[int, bytes]:
        b0, b1 = self._take(2)
        n = b1 & 0x7F
        if n == 126:
            n = struct.unpack(">H", self._take(2))[0]
        elif n == 127:
            n = struct.unpack(">Q", self._take(8))[0]
        return b0 & 0x0F, self._take(n)

    def _send_text(self, text: str) -> None:
        data = text.encode()
        mask = os.urandom(4)
        n = len(data)
        head = bytes([0x81]) + (
            bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + struct.pack(">H", n)
        )
        self.sock.sendall(head + mask + bytes(b ^ mask[k % 4] for k, b in enumerate(data)))

    def drain(self) -> int:
        """Read until nothing comes for the socket's timeout; returns the payload bytes read."""
        total = 0
        try:
            while True:
                total += len(self._frame()[1])
        except (TimeoutError, AssertionError, OSError):
            return total

    def close(self) -> None:
        self.sock.close()


def crowd(n: int) -> tuple[Mission, Plan]:
    """``n`` robots on a grid 2 m apart, one action driving each 1 m east (``go_to_each``) and
    conditions that never fire: a run that sends big messages every step."""
    cols = math.ceil(math.sqrt(n))
    side = 2.0 * cols + 4.0
    robots = [{"id": i, "position": [2.0 + (i % cols) * 2.0, 2.0 + (i // cols) * 2.0]}
              for i in range(n)]  # fmt: skip
    world = world_from_data(
        {"arena": {"xmin": 0, "xmax": side, "ymin": 0, "ymax": side}, "dt": 0.05, "robots": robots}
    )
    ids = [r.id for r in world.robots]
    tree = {"idx": 0, "node_type": "Sequence", "task_name": "mission",
            "children": [{"idx": 1, "node_type": "Action", "task_name": "step east",
                          "action_type": "visit_points", "robot_ids": ids}]}  # fmt: skip
    execute = (
        "def execute(state, lib, memory):\n"
        "    if 'ids' not in memory:\n"
        "        memory['ids'] = [r.id for r in state.robots]\n"
        "        memory['points'] = [(r.position[0] + 1.0, r.position[1]) for r in state.robots]\n"
        "    return lib.commands.go_to_each(memory['ids'], memory['points'], speed=0.5)\n"
    )
    plan = Plan(tree_from_data(tree))
    plan.add(Unit("node1.execute", "execute", execute, 1))
    plan.add(
        Unit("node1.finished", "finished", "def finished(state, memory):\n    return False\n", 1)
    )
    plan.add(Unit("mission_finished", "mission_finished",
                  "def mission_finished(state, memory):\n    return False\n"))  # fmt: skip
    return Mission(id=f"crowd-{n}", description="step east", world=world), plan


def kernel_buffers() -> int:
    """Bytes the kernel may buffer on a localhost connection: the largest send buffer of the
    server's socket (TCP autotuning) and the stalled viewer's small receive buffer."""
    try:
        wmem = int(Path("/proc/sys/net/ipv4/tcp_wmem").read_text().split()[2])
    except (OSError, ValueError, IndexError):
        wmem = 4 << 20
    return wmem + (64 << 10)


def test_a_stalled_viewer_does_not_block_the_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # 400 robots, poses sent every step (no rate limit, no budget): megabytes a second for a
    # viewer that reads nothing; the run must go on regardless
    monkeypatch.setattr(live_module, "BUDGET", 1e9)
    mission, plan = crowd(400)
    # about 45 kB a step: 200 steps (9 MB) outgrow the kernel's usual 4 MB twice, more steps a
    # larger one
    ticks = min(1000, 200 * math.ceil(2 * kernel_buffers() / (9 << 20)))
    view = LiveView(mission.world, port=0, speed=0.0, rate_hz=1e6)
    stalled = StalledViewer(view.host, view.port)  # subscribed before the run starts
    result: dict[str, Any] = {}

    def go() -> None:
        try:
            result["record"] = execute(mission, plan, tmp_path / "run", gif=False, live=view,
                                       max_time=ticks * 0.05)[1]  # fmt: skip
        except BaseException as exc:
            result["error"] = exc

    thread = threading.Thread(target=go, name="stalled viewer run", daemon=True)
    try:
        thread.start()
        thread.join(120.0)  # generous: what is checked is that it ends at all
        assert not thread.is_alive(), "the run did not end within 120 s beside a stalled viewer"
        if "error" in result:
            raise result["error"]
        record = result["record"]
        assert record["stop_reason"] == "max_time" and record["ticks"] == ticks, record
        assert view.sent == ticks
        # the viewer was really left behind: the server held more for it than the kernel can
        # buffer (what it reads now, after the run, was queued while the run went on)
        stalled.sock.settimeout(5.0)
        backlog = stalled.drain()
        assert backlog > kernel_buffers(), (backlog, kernel_buffers())
    finally:
        stalled.close()
        closing = threading.Thread(target=view.close, daemon=True)
        closing.start()
        closing.join(30.0)
    assert not closing.is_alive(), "LiveView.close() did not return within 30 s"


def test_the_default_log_line_is_the_reports() -> None:
    """Without ``describe`` the log lines are report.html's event texts."""
    line = live_module._plain_line({"event": "start", "t": 0.5, "node": 2, "task": "visit",
                                    "robots": [0, 1, 2]})  # fmt: skip
    assert line is not None and "node 2 started: visit" in line
    assert live_module._plain_line({"event": "run_end", "reason": "mission_finished"})
