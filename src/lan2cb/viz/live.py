"""The live view: a run served over the Foxglove WebSocket protocol (``foxglove-sdk``) while it runs.

``lan2cb run --live``, ``replay --live`` and ``fleet serve --live`` start a :class:`LiveView`;
open the printed address in Foxglove (Open connection -> Foxglove WebSocket). The topics and
what each shows are in :mod:`.scene`.

Pacing: with a ``speed`` above 0 the run is held to ``speed`` times real time (1: real time); 0
runs as fast as it goes. The view never waits for a viewer: messages go out whether anyone
listens or not, and a slow viewer loses old messages (the server's backlog), never slows the run.
Poses, transforms and goals are sent at most ``rate_hz`` times a wall-clock second, and less often
when sending takes long (at most about 5% of the wall time goes to it: a 1,000-robot team is
sent about 6 times a second, a 10,000-robot one less than once). The world and the robots'
bodies (built once) go out again every 2 s and, from a thread of their own, as soon as a viewer
subscribes, even while the model plans; the tree when it changes; every run event as it
happens. A failure to send stops the view (said once on stderr), never the run.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..world.model import World
from .scene import (
    BODIES_TOPIC,
    GOALS_TOPIC,
    LOG_TOPIC,
    OBJECT_POSES_TOPIC,
    ROBOT_POSES_TOPIC,
    TF_TOPIC,
    TREE_SCHEMA,
    TREE_TOPIC,
    WORLD_TOPIC,
    bodies_scene,
    event_level,
    goals_scene,
    log_message,
    poses,
    require_sdk,
    transforms,
    tree_message,
    world_scene,
)

DEFAULT_HOST, DEFAULT_PORT = "127.0.0.1", 8765
SCENE_EVERY_S = 2.0
"""Wall-clock seconds between two sendings of the world and the bodies."""
BUDGET = 0.05
"""Sending poses, transforms and goals takes at most this share of the time it takes plus the
time until the next sending (at most about 5% of the wall time)."""
BACKLOG = 128
"""Messages kept for a viewer that does not read fast enough (older ones are dropped): a stalled
viewer costs the server at most this many messages of memory."""
_QUIET = frozenset({"shield", "tree", "llm_request", "llm_response", "config"})
"""Events not sent as log lines (the tree has its own topic; the rest are bulky records)."""


def parse_address(text: str) -> tuple[str, int]:
    """``HOST:PORT``, ``[IPv6]:PORT``, ``PORT`` or ``HOST`` -> (host, port).

    Raises:
        ValueError: a port that is no number from 0 to 65535 (the message says which).
    """
    text = text.strip()
    if text.isdigit():
        host, port_text = DEFAULT_HOST, text
    elif text.startswith("[") and "]" in text:
        host, _, rest = text[1:].partition("]")
        port_text = rest[1:] if rest.startswith(":") else str(DEFAULT_PORT)
    elif text.count(":") == 1:
        host, port_text = text.split(":")
    else:
        host, port_text = text, str(DEFAULT_PORT)
    if not port_text.isdigit() or not 0 <= int(port_text) <= 65535:
        raise ValueError(f"{text!r}: the port must be a number from 0 to 65535 (HOST:PORT)")
    return host or DEFAULT_HOST, int(port_text)


def _listener(subscribed: threading.Event) -> Any:
    """A ``foxglove.websocket.ServerListener`` that sets ``subscribed`` when a viewer subscribes
    (the SDK calls it from its own thread)."""
    from foxglove.websocket import ServerListener

    class Listener(ServerListener):
        def on_subscribe(self, client: Any, channel: Any) -> None:
            subscribed.set()

    return Listener()


class LiveView:
    """Serves one run live; call :meth:`tick` after every control step and :meth:`event` with
    every session event; :meth:`close` at the end.

    Args:
        world: the scene (its robots' and objects' order is the state's).
        host, port: where to listen (port 0: any free port; :attr:`port` says which).
        speed: times real time (0: as fast as the run goes).
        rate_hz: most sendings of poses per wall-clock second.
        describe: a session event -> its log line (None: not sent).
        on_error: told once, in one line, if sending ever fails (the run goes on without the
            view); default: printed on stderr.

    Raises:
        MissingLiveExtra: ``foxglove-sdk`` is not installed.
        OSError: the address cannot be listened on.
    """

    def __init__(
        self,
        world: World,
        host: str = DEFAULT_HOST,
        port: int = DEFAULT_PORT,
        *,
        speed: float = 1.0,
        rate_hz: float = 20.0,
        describe: Callable[[dict[str, Any]], str | None] | None = None,
        on_error: Callable[[str], None] | None = None,
    ) -> None:
        require_sdk()
        import foxglove
        from foxglove.channels import (
            FrameTransformsChannel,
            LogChannel,
            PosesInFrameChannel,
            SceneUpdateChannel,
        )

        if speed < 0:
            raise ValueError(f"speed must be 0 (as fast as it goes) or more, got {speed:g}")
        self.world = world
        self.speed = float(speed)
        self.period = 1.0 / float(rate_hz)
        self.describe = describe or _plain_line
        self.on_error = on_error or _to_stderr
        self.failed: str | None = None
        """Why sending stopped (None: it did not)."""
        self.context = foxglove.Context()
        ctx = self.context
        self.world_ch = SceneUpdateChannel(WORLD_TOPIC, context=ctx)
        self.bodies_ch = SceneUpdateChannel(BODIES_TOPIC, context=ctx)
        self.goals_ch = SceneUpdateChannel(GOALS_TOPIC, context=ctx)
        self.tf_ch = FrameTransformsChannel(TF_TOPIC, context=ctx)
        self.robots_ch = PosesInFrameChannel(ROBOT_POSES_TOPIC, context=ctx)
        self.objects_ch = PosesInFrameChannel(OBJECT_POSES_TOPIC, context=ctx)
        self.tree_ch = foxglove.Channel(TREE_TOPIC, schema=TREE_SCHEMA, context=ctx)
        self.log_ch = LogChannel(LOG_TOPIC, context=ctx)
        self._subscribed = threading.Event()
        try:
            self.server = foxglove.start_server(
                name="lan2cb",
                host=host,
                port=port,
                context=ctx,
                server_listener=_listener(self._subscribed),
                message_backlog_size=BACKLOG,
            )
        except RuntimeError as exc:  # the SDK's error for an address in use or refused
            raise OSError(f"cannot listen on {host}:{port}: {exc}") from None
        self.host = host
        self.port = int(self.server.port)
        self._ids = [r.id for r in world.robots]
        self._object_ids = [o.id for o in world.objects]
        self._origin: float | None = None  # wall clock at simulated time 0 (pacing)
        self._next_pose = 0.0
        self._next_scene = 0.0
        self._tree_key: Any = None
        self._routes: Any = None  # the routes last sent
        self._static: tuple[Any, Any] | None = None  # /world and /bodies, built once
        self._lock = threading.Lock()  # one sender at a time (the step, the resender)
        self._closed = threading.Event()
        self._resender = threading.Thread(target=self._resend, name="live-resend", daemon=True)
        self._resender.start()
        self.sent = 0
        """Pose sendings so far."""
        self.send_s = 0.0
        """Wall seconds spent building and sending poses, transforms and goals."""

    @property
    def url(self) -> str:
        """The WebSocket address to open in Foxglove."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"ws://{host}:{self.port}"

    def app_url(self) -> str:
        """A Foxglove app link that opens this connection."""
        try:
            return str(self.server.app_url())
        except Exception:  # an SDK without app links: the plain address is enough
            return self.url

    # -- sending ------------------------------------------------------------------------------
    def scene(self, t: float = 0.0) -> None:
        """Send the world and the bodies now (and the goals and the tree at the next step).
        Both are built once: the world does not change and the bodies move with their frames."""
        self._guarded(self._send_scene, t)

    def _send_scene(self, t: float) -> None:
        with self._lock:
            if self._static is None:
                self._static = (world_scene(self.world, t), bodies_scene(self.world, t))
            self._tree_key = self._routes = None
            self.world_ch.log(self._static[0])
            self.bodies_ch.log(self._static[1])
            self._next_scene = time.monotonic() + SCENE_EVERY_S

    def _resend(self) -> None:
        """The resender thread: the world and the bodies to every viewer that subscribes, at
        once, even while the model plans and no step runs."""
        while not self._closed.is_set():
            if self._subscribed.wait(0.2) and not self._closed.is_set():
                self._subscribed.clear()
                self.scene()

    def _guarded(self, send: Callable[..., None], *args: Any) -> None:
        """``send(*args)``; a failure stops the view (told once), never the run."""
        if self.failed is not None:
            return
        try:
            send(*args)
        except Exception as exc:  # the view is a convenience: the run must go on
            self.failed = f"{type(exc).__name__}: {exc}"
            self.on_error(f"live view stopped sending ({self.failed}); the run goes on")

    def tick(
        self,
        t: float,
        robots: np.ndarray,
        headings: np.ndarray,
        objects: np.ndarray,
        *,
        routes: Callable[[], list[list[tuple[float, float]]]] | None = None,
        tree_key: Callable[[], Any] | None = None,
        tree: Callable[[], tuple[dict[str, Any], str]] | None = None,
    ) -> None:
        """After a control step at simulated time ``t``: send what is due, then hold the run to
        its speed. ``routes`` gives each robot's points to go (``Controller.routes``);
        ``tree_key`` something that changes with the tree's statuses, ``tree`` the tree's data
        and text (asked for only when the key changed)."""
        self._guarded(self._send, t, robots, headings, objects, routes, tree_key, tree)
        self._pace(t)

    def _send(self, t: float, robots: np.ndarray, headings: np.ndarray, objects: np.ndarray,
              routes: Callable[[], list[list[tuple[float, float]]]] | None,
              tree_key: Callable[[], Any] | None,
              tree: Callable[[], tuple[dict[str, Any], str]] | None) -> None:  # fmt: skip
        """What :meth:`tick` sends."""
        now = time.monotonic()
        if now >= self._next_scene:
            self._send_scene(t)
        if tree_key is not None and tree is not None:
            key = tree_key()
            if key != self._tree_key:
                self._tree_key = key
                self.tree_ch.log(tree_message(*tree(), t))
        if now >= self._next_pose:
            with self._lock:
                self._send_poses(t, robots, headings, objects, routes)
            cost = time.monotonic() - now
            # sending takes at most BUDGET of the time between two sendings and itself
            self._next_pose = now + max(self.period, cost * (1.0 + 1.0 / BUDGET))

    def follow(self, executive: Any) -> Callable[[float], None]:
        """The ``on_tick`` that sends an :class:`~lan2cb.runtime.executive.Executive`'s run."""
        from ..bt import render_text

        def statuses() -> Any:
            return tuple((n.idx, n.status) for n in executive.tree.iter_nodes())

        def tree() -> tuple[dict[str, Any], str]:
            return executive.tree.to_data(), render_text(executive.tree)

        def on_tick(_: float) -> None:
            sim = executive.sim
            self.tick(sim.time, sim.robot_positions, sim.robot_headings, sim.object_positions,
                      routes=executive.controller.routes, tree_key=statuses, tree=tree)  # fmt: skip

        return on_tick

    def _send_poses(self, t: float, robots: np.ndarray, headings: np.ndarray, objects: np.ndarray,
                    routes: Callable[[], list[list[tuple[float, float]]]] | None) -> None:  # fmt: skip
        start = time.perf_counter()
        self.tf_ch.log(transforms(self._ids, robots, headings, self._object_ids, objects, t))
        self.robots_ch.log(poses(robots, headings, t))
        if self._object_ids:
            self.objects_ch.log(poses(objects, None, t))
        if routes is not None:
            points = routes()
            if points != self._routes:  # the goals change rarely: sent when they do
                self._routes = points
                self.goals_ch.log(goals_scene(robots, points, t))
        self.sent += 1
        self.send_s += time.perf_counter() - start

    def event(self, record: dict[str, Any]) -> None:
        """Send a session event as a log line (not the bulky or per-step ones)."""
        kind = str(record.get("event", ""))
        if kind in _QUIET:
            return
        self._guarded(self._log_event, kind, record)

    def _log_event(self, kind: str, record: dict[str, Any]) -> None:
        line = self.describe(record)
        if line:
            t = record.get("t")
            self.log_ch.log(log_message(event_level(kind), line,
                                        float(t) if isinstance(t, int | float) else 0.0))  # fmt: skip

    def _pace(self, t: float) -> None:
        """Sleep until simulated time ``t`` is due at :attr:`speed` times real time."""
        if self.speed <= 0:
            return
        now = time.monotonic()
        if self._origin is None:
            self._origin = now - t / self.speed
        due = self._origin + t / self.speed
        if due > now:
            time.sleep(due - now)
        elif now - due > 1.0:  # far behind (a slow machine, planning): do not rush to catch up
            self._origin = now - t / self.speed

    def close(self) -> None:
        """Stop serving (the resender first)."""
        self._closed.set()
        self._resender.join(timeout=2.0)
        self.server.stop()


def _to_stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _plain_line(record: dict[str, Any]) -> str | None:
    """A run event's line as report.html shows it."""
    from .report import event_text

    return event_text(record)
