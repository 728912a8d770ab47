"""The built-in simulator as a ROS 2 fleet over DDS (``lan2cb fleet serve``, issue 11).

:class:`FleetServer` runs a :class:`~lan2cb.sim.Simulator` of a world in real time and speaks the
fleet file's topics, the way real robots would: it reads each robot's ``geometry_msgs/Twist``
commands and publishes each robot's ``nav_msgs/Odometry`` (or ``geometry_msgs/PoseStamped`` for a
motion-capture pose source) and each mapped object's pose. The bridge (:mod:`lan2cb.ros2.bridge`)
can then drive it exactly as it drives real robots; :func:`fleet_for_world` writes the matching
fleet file.

Body-frame conventions (the bridge uses the inverse):

* **Holonomic robots**: the server keeps a body yaw per robot, starting at the world robot's
  ``heading`` and changed only by ``angular.z * dt``. The world velocity is
  ``R(yaw) * (linear.x, linear.y)`` with the yaw at the start of the tick; that yaw is published as
  the orientation (not the Simulator's holonomic heading, which follows the direction of motion).
* **Unicycle robots**: ``v = linear.x``, ``w = angular.z``; with the Simulator's heading ``h`` the
  Simulator gets ``u = max(v, 1e-6) * (cos(h + w dt), sin(h + w dt))`` (zero when both are below
  1e-9): it turns by ``w dt`` and drives forward at ``v``, both within the robot's limits. A
  negative ``v`` drives at 0: unicycles do not reverse here. The Simulator's heading is published.

A robot whose last command is older than ``command_timeout_s`` (or that never got one) is given
zero velocity; a Twist with a non-finite field counts as a zero command. Poses are published in
the fleet frame (``fleet.transform.to_fleet`` of the world pose), ``header.frame_id`` ``odom``,
stamped with the simulated time; an Odometry's ``child_frame_id`` is ``<namespace>/base_link`` and
its twist is the body-frame velocity actually realised in the last tick. There is no safety shield
here (the bridge's shield filtered the commands); the Simulator still does herding and targets.

Importing this module needs the ``ros2`` extra (it raises
:class:`lan2cb.ros2.MissingExtraError` otherwise).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pydantic
import yaml

from ..errors import FleetError, ValidationError
from ..sim import Simulator
from ..wording import plural
from ..world.io import problems_from_pydantic
from ..world.model import World
from . import messages as m
from .dds import DdsLink
from .fleet import Fleet, ObjectMap, PoseSource, RobotMap, check_fleet

__all__ = ["FRAME_ID", "FleetServer", "fleet_for_world", "fleet_yaml"]

FRAME_ID = "odom"
"""``header.frame_id`` of every published pose: the fleet frame."""

_TINY = 1e-9
"""Twist components below this (m/s, rad/s) count as zero for a unicycle."""
_CREEP = 1e-6
"""The speed of a unicycle's turn-in-place command (m/s): enough for the Simulator to turn."""


def fleet_for_world(world: World, domain: int = 0) -> Fleet:
    """The fleet file that serves ``world`` with :class:`FleetServer`.

    Robot ``i`` is namespace ``robot<i>`` with ``cmd_vel`` and ``odom`` (DDS ``rt/robot<i>/cmd_vel``
    and ``rt/robot<i>/odom``); every herdable or target object ``j`` is a PoseStamped on
    ``/lan2cb/object<j>/pose``; identity transform and default QoS.

    Args:
        world: the world.
        domain: the DDS domain id (0-232).

    Returns:
        The fleet (``check_fleet(fleet, world) == []``).

    Raises:
        ValidationError: ``domain`` is out of range.
    """
    robots = {
        r.id: RobotMap(namespace=f"robot{r.id}", kind=r.kind, pose=PoseSource(topic="odom"))
        for r in world.robots
    }
    objects = {
        o.id: ObjectMap(topic=f"/lan2cb/object{o.id}/pose", message="pose_stamped")
        for o in world.objects
        if o.kind != "static"
    }
    try:
        return Fleet(domain=domain, robots=robots, objects=objects)
    except pydantic.ValidationError as err:
        raise ValidationError(problems_from_pydantic(err)) from None


def fleet_yaml(fleet: Fleet) -> str:
    """``fleet`` as fleet-file YAML text (every field, ids as integer keys).

    Args:
        fleet: the fleet.

    Returns:
        YAML text that :func:`lan2cb.ros2.fleet.load_fleet` reads back to an equal fleet.
    """
    data = fleet.model_dump(mode="json")
    for key in ("robots", "objects"):  # integer keys, as a hand-written fleet file has them
        data[key] = {int(k): v for k, v in data[key].items()}
    head = "# lan2cb fleet file: the world's robots and objects on ROS 2 topics (DDS domain "
    head += f"{fleet.domain})\n"
    return head + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)


def _pose(x: float, y: float, yaw: float | None = None) -> m.Pose:
    q = m.Quaternion() if yaw is None else m.yaw_to_quaternion(yaw)
    return m.Pose(m.Point(x, y, 0.0), q)


def _odometry(t: Any, child: str, pose: m.Pose, vx: float, vy: float, wz: float) -> m.Odometry:
    """An Odometry in the fleet frame with the twist ``(vx, vy, wz)`` in ``child``'s frame."""
    twist = m.Twist(m.Vector3(vx, vy, 0.0), m.Vector3(0.0, 0.0, wz))
    return m.Odometry(
        m.Header(t, FRAME_ID), child, m.PoseWithCovariance(pose), m.TwistWithCovariance(twist)
    )


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _twist_values(msg: Any) -> tuple[float, float, float] | None:
    """(linear.x, linear.y, angular.z) of a Twist, or None when a field is not finite."""
    try:
        vals = (float(msg.linear.x), float(msg.linear.y), float(msg.angular.z))
        extra = (float(msg.linear.z), float(msg.angular.x), float(msg.angular.y))
    except (AttributeError, TypeError, ValueError):
        return None
    if not all(math.isfinite(v) for v in vals + extra):
        return None
    return vals


def _served_world(world: World, rate_hz: float | None) -> World:
    """``world`` with ``dt = 1 / rate_hz`` (validated), or ``world`` itself at its own rate."""
    if rate_hz is None:
        return world
    rate = float(rate_hz)
    if not (math.isfinite(rate) and rate >= 1.0):  # World.dt is at most 1 s
        raise FleetError(f"the serving rate must be at least 1 Hz, got {rate_hz!r}")
    if 1.0 / rate == world.dt:
        return world
    data = world.model_copy(update={"dt": 1.0 / rate}).model_dump()
    try:
        return World.model_validate(data)
    except pydantic.ValidationError as err:
        raise ValidationError(problems_from_pydantic(err)) from None


class FleetServer:
    """A :class:`~lan2cb.sim.Simulator` of ``world`` serving ``fleet``'s topics over DDS.

    Args:
        world: the world to simulate.
        fleet: its fleet file (:func:`fleet_for_world`; must pass :func:`check_fleet`).
        seed: the Simulator's seed (default ``world.seed``).
        rate_hz: ticks per second, real time (default ``1 / world.dt``); the Simulator's ``dt``
            is ``1 / rate_hz``.
        command_timeout_s: a robot whose last command is older than this gets zero velocity.
        loopback: DDS over 127.0.0.1 only (see :class:`~lan2cb.ros2.dds.DdsLink`).

    Raises:
        ValidationError: the fleet does not fit the world, or the world at this rate is invalid.
        FleetError: a bad rate or timeout, or DDS would not start.

    Attributes:
        sim: the Simulator.
        rate_hz: ticks per second.
        link: the DDS participant and its readers and writers.
        ticks: ticks stepped so far.
        commands: commands received per robot id.
        invalid: commands with a non-finite field per robot id (applied as zero).
        timeouts: per robot id, how often it went from commanded to timed out.

    Example:
        server = FleetServer(world, fleet_for_world(world, 7), loopback=True)
        server.serve(threading.Event())
    """

    def __init__(
        self,
        world: World,
        fleet: Fleet,
        *,
        seed: int | None = None,
        rate_hz: float | None = None,
        command_timeout_s: float = 0.5,
        loopback: bool = False,
    ) -> None:
        problems = check_fleet(fleet, world)
        if problems:
            raise ValidationError(problems)
        timeout = float(command_timeout_s)
        if not (math.isfinite(timeout) and timeout > 0):
            raise FleetError(
                f"the command timeout must be more than 0 s, got {command_timeout_s!r}"
            )
        self.world = _served_world(world, rate_hz)
        self.fleet = fleet
        self.sim = Simulator(self.world, seed=seed, record=False, coverage=False)
        self.dt = self.sim.dt
        self.rate_hz = 1.0 / self.dt
        self.command_timeout_s = timeout
        self.ticks = 0
        ids = self.sim.robot_ids
        self.commands: dict[int, int] = dict.fromkeys(ids, 0)
        self.invalid: dict[int, int] = dict.fromkeys(ids, 0)
        self.timeouts: dict[int, int] = dict.fromkeys(ids, 0)
        self._kinds = [r.kind for r in self.world.robots]
        self._yaw = np.array([r.heading for r in self.world.robots], dtype=np.float64)
        self._rate = np.zeros(len(ids))  # body yaw rate realised in the last tick (rad/s)
        self._held: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0)] * len(ids)
        self._received: list[float | None] = [None] * len(ids)
        self._active = [False] * len(ids)
        self._muted: set[int] = set()
        self.link = DdsLink(fleet.domain, loopback=loopback)
        try:
            self._open()
        except BaseException:
            self.link.close()
            raise

    def _open(self) -> None:
        cq, pq = self.fleet.qos.commands, self.fleet.qos.poses
        self._readers: list[Any] = []
        self._writers: list[Any] = []
        for rid in self.sim.robot_ids:
            odom = self.fleet.robots[rid].pose.message == "odometry"
            topic = self.fleet.command_topic(rid)
            self._readers.append(self.link.reader(topic, m.Twist, cq.reliability, cq.depth))
            topic, kind = self.fleet.pose_topic(rid), m.Odometry if odom else m.PoseStamped
            self._writers.append(self.link.writer(topic, kind, pq.reliability, pq.depth))
        self._objects: list[tuple[int, int, Any, bool]] = []  # id, row, writer, is odometry
        for oid, obj in self.fleet.objects.items():
            odom = obj.message == "odometry"
            topic, kind = self.fleet.object_topic(oid), m.Odometry if odom else m.PoseStamped
            writer = self.link.writer(topic, kind, pq.reliability, pq.depth)
            self._objects.append((oid, self.sim.object_index(oid), writer, odom))

    # -- state -------------------------------------------------------------------------------

    @property
    def time(self) -> float:
        """Simulated seconds so far."""
        return self.sim.time

    def headings(self) -> np.ndarray:
        """(N,) the published world-frame headings: body yaw (holonomic), Simulator heading
        (unicycle), in radians."""
        h = np.array(self.sim.robot_headings, dtype=np.float64)
        for row, kind in enumerate(self._kinds):
            if kind == "holonomic":
                h[row] = self._yaw[row]
        return h

    def mute(self, robot_id: int) -> None:
        """Stop publishing robot ``robot_id``'s pose (its pose goes stale on the other side).

        Raises:
            UnknownIdError: no such robot.
        """
        self.sim.robot_index(robot_id)
        self._muted.add(robot_id)

    def unmute(self, robot_id: int) -> None:
        """Resume publishing robot ``robot_id``'s pose.

        Raises:
            UnknownIdError: no such robot.
        """
        self.sim.robot_index(robot_id)
        self._muted.discard(robot_id)

    # -- ticking -----------------------------------------------------------------------------

    def _read_commands(self, now: float) -> list[tuple[float, float, float]]:
        """The command of each robot now: its held Twist, or zero once it timed out."""
        out = []
        for row, rid in enumerate(self.sim.robot_ids):
            msg = DdsLink.latest(self._readers[row])
            if msg is not None:
                self.commands[rid] += 1
                vals = _twist_values(msg)
                if vals is None:
                    self.invalid[rid] += 1
                    vals = (0.0, 0.0, 0.0)
                self._held[row] = vals
                self._received[row] = now
                self._active[row] = True
            got = self._received[row]
            if got is None or now - got > self.command_timeout_s:
                if self._active[row]:
                    self._active[row] = False
                    self.timeouts[rid] += 1
                out.append((0.0, 0.0, 0.0))
            else:
                out.append(self._held[row])
        return out

    def step(self) -> None:
        """One tick: read the newest commands, step the Simulator, publish the poses.

        Raises:
            FleetError: writing to DDS failed.
        """
        cmds = self._read_commands(time.monotonic())
        dt = self.dt
        before = np.array(self.sim.robot_headings, dtype=np.float64)
        v = np.zeros((len(cmds), 2))
        spin = np.zeros(len(cmds))
        for row, (vx, vy, wz) in enumerate(cmds):
            if self._kinds[row] == "holonomic":
                c, s = math.cos(self._yaw[row]), math.sin(self._yaw[row])
                v[row] = (c * vx - s * vy, s * vx + c * vy)
                spin[row] = wz
            elif abs(vx) > _TINY or abs(wz) > _TINY:
                aim = before[row] + wz * dt
                speed = max(vx, _CREEP)
                v[row] = (speed * math.cos(aim), speed * math.sin(aim))
        self.sim.step(v)
        self.ticks += 1
        after = self.sim.robot_headings
        for row, kind in enumerate(self._kinds):
            if kind == "holonomic":
                self._yaw[row] = _wrap(self._yaw[row] + spin[row] * dt)
                self._rate[row] = spin[row]
            else:
                self._rate[row] = _wrap(float(after[row]) - float(before[row])) / dt
        self.publish()

    def publish(self) -> None:
        """Publish every (unmuted) robot's pose and every mapped object's pose, now.

        Raises:
            FleetError: writing to DDS failed.
        """
        tr, t, headings = self.fleet.transform, m.stamp(self.sim.time), self.headings()
        try:
            pos, vel = self.sim.robot_positions, self.sim.robot_velocities
            for row, rid in enumerate(self.sim.robot_ids):
                if rid in self._muted:
                    continue
                h = float(headings[row])
                pose = _pose(*tr.to_fleet(float(pos[row, 0]), float(pos[row, 1]), h))
                robot = self.fleet.robots[rid]
                if robot.pose.message == "pose_stamped":
                    self.link.write(self._writers[row], m.PoseStamped(m.Header(t, FRAME_ID), pose))
                    continue
                c, s = math.cos(h), math.sin(h)  # world velocity -> body frame
                vx, vy = float(vel[row, 0]), float(vel[row, 1])
                child = f"{robot.namespace}/base_link"
                msg = _odometry(t, child, pose, c * vx + s * vy, -s * vx + c * vy, self._rate[row])
                self.link.write(self._writers[row], msg)
            c, s = math.cos(tr.yaw), math.sin(tr.yaw)  # world velocity -> fleet frame
            pos, vel = self.sim.object_positions, self.sim.object_velocities
            for oid, row, writer, odom in self._objects:
                pose = _pose(*tr.to_fleet(float(pos[row, 0]), float(pos[row, 1]))[:2])
                if odom:
                    vx, vy = float(vel[row, 0]), float(vel[row, 1])
                    msg = _odometry(t, f"object{oid}", pose, c * vx + s * vy, -s * vx + c * vy, 0.0)
                else:
                    msg = m.PoseStamped(m.Header(t, FRAME_ID), pose)
                self.link.write(writer, msg)
        except Exception as exc:  # a DDS write error
            raise FleetError(
                f"cannot publish poses on DDS domain {self.fleet.domain}: {exc}"
            ) from None

    def serve(
        self,
        stop: Callable[[], bool] | threading.Event,
        on_tick: Callable[[FleetServer], None] | None = None,
    ) -> None:
        """Publish, then tick in real time at ``rate_hz`` until ``stop``.

        Ticks are paced to the deadlines ``t0 + k / rate_hz``; when a tick ends more than one
        period late the schedule restarts from now (no burst of catch-up ticks).

        Args:
            stop: checked before every tick (and while waiting); a ``threading.Event`` or a
                function returning True to stop.
            on_tick: called after every tick with the server.

        Raises:
            FleetError: writing to DDS failed.
        """
        is_set = stop.is_set if isinstance(stop, threading.Event) else stop
        period = self.dt
        self.publish()
        t0, k = time.monotonic(), 0
        while not is_set():
            self.step()
            if on_tick is not None:
                on_tick(self)
            k += 1
            deadline = t0 + k * period
            now = time.monotonic()
            if now > deadline + period:
                t0, k = now, 0
                continue
            while now < deadline and not is_set():
                wait = min(deadline - now, 0.05)
                if isinstance(stop, threading.Event):
                    stop.wait(wait)
                else:
                    time.sleep(wait)
                now = time.monotonic()

    def summary(self) -> str:
        """One line: ticks, simulated seconds and commands received (per robot when few)."""
        total = sum(self.commands.values())
        text = (
            f"{plural(self.ticks, 'tick')}, {self.sim.time:.2f} s simulated, "
            f"{plural(total, 'command')} received"
        )
        if 1 < len(self.commands) <= 8 and total:
            text += " (" + ", ".join(f"robot {r}: {n}" for r, n in self.commands.items()) + ")"
        timeouts, invalid = sum(self.timeouts.values()), sum(self.invalid.values())
        if timeouts:
            text += f", {timeouts} command timeouts"
        if invalid:
            text += f", {invalid} non-finite commands"
        return text

    def close(self) -> None:
        """Close the DDS participant (and every reader and writer)."""
        self.link.close()

    def __enter__(self) -> FleetServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
