"""The bridge: a ROS 2 fleet in the simulator's place in the executive (``run --fleet``).

:class:`FleetPlant` has the simulator's interface as the executive uses it (positions, headings,
velocities, coverage, ``step``, the recorded trajectory), but its state is the latest poses the
fleet published over DDS and ``step`` sends each robot's shielded velocity as a
``geometry_msgs/Twist`` in its body frame, then waits for the next tick: the loop is paced in real
time at the world's ``dt``.

Commands (world velocity ``u`` of a robot whose world heading is ``h``):

* holonomic: ``linear = R(-h) u`` (``linear.x`` forward, ``linear.y`` left), ``angular.z = 0``;
* unicycle: the turn ``w dt`` towards ``u``'s direction (at most ``max_turn_rate dt``) and the
  forward speed ``v = clamp(u . (cos(h + w dt), sin(h + w dt)), 0, max_speed)``, the same motion
  the simulator gives the command.

Watchdogs:

* a robot whose pose is older than ``stale_pose_s`` is *held* (sent zero) and reported once as a
  fault until a fresh pose arrives; a stale object keeps its last position and is reported too;
* when the control loop sends nothing for ``hold_after_s`` (a replan waiting for the LLM, a slow
  unit), a background thread sends every robot a zero Twist;
* :meth:`FleetPlant.close` (every way out of a run) sends every robot a zero Twist.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from lan2cb.errors import FleetError
from lan2cb.ros2.dds import DdsLink
from lan2cb.ros2.fleet import Fleet
from lan2cb.ros2.messages import Odometry, PoseStamped, Twist, Vector3, quaternion_to_yaw
from lan2cb.ros2.messages import stamp_to_seconds as _seconds
from lan2cb.sim.coverage import CoverageTracker
from lan2cb.sim.trajectory import Trajectory
from lan2cb.world.checks import check_world
from lan2cb.world.model import World

__all__ = ["FleetPlant", "PoseSample", "body_twist"]

_ZERO = Twist(Vector3(0.0, 0.0, 0.0), Vector3(0.0, 0.0, 0.0))
_STILL = 1e-9


@dataclass
class PoseSample:
    """One received pose in the world frame: position (m), heading (rad), its header stamp (s) and
    when it arrived (host monotonic seconds)."""

    x: float
    y: float
    heading: float
    stamp: float
    received: float


def body_twist(
    u: tuple[float, float], heading: float, kind: str, max_speed: float, max_turn: float, dt: float
) -> Twist:
    """The body-frame Twist that realises the world velocity ``u`` (m/s) for a robot whose world
    heading is ``heading`` (rad); see the module docstring for the conventions."""
    ux, uy = float(u[0]), float(u[1])
    if not (math.isfinite(ux) and math.isfinite(uy)):
        return _ZERO
    c, s = math.cos(heading), math.sin(heading)
    if kind == "holonomic":
        return Twist(Vector3(c * ux + s * uy, -s * ux + c * uy, 0.0), Vector3(0.0, 0.0, 0.0))
    if math.hypot(ux, uy) <= _STILL:
        return _ZERO
    err = (math.atan2(uy, ux) - heading + math.pi) % (2.0 * math.pi) - math.pi
    turn = max(-max_turn * dt, min(max_turn * dt, err))
    h = heading + turn
    forward = max(0.0, min(max_speed, ux * math.cos(h) + uy * math.sin(h)))
    return Twist(Vector3(forward, 0.0, 0.0), Vector3(0.0, 0.0, turn / dt))


class FleetPlant:
    """A fleet of ROS 2 robots as the executive's plant.

    Args:
        world: the mission's world (ids, kinds, limits, regions; positions come from the fleet).
        fleet: the fleet file (topics, transform, QoS, watchdog limits).
        loopback: DDS over 127.0.0.1 only (see :class:`~lan2cb.ros2.dds.DdsLink`).
        hold_after_s: the control-loop watchdog (default ``max(0.25, 5 dt)``).

    Call :meth:`wait_for_poses` (the first pose of every robot and mapped object), then
    :meth:`start`; :meth:`close` on every way out. ``world`` becomes the world with the measured
    positions and headings once :meth:`wait_for_poses` has returned.

    Raises:
        FleetError: DDS cannot start.
    """

    def __init__(
        self,
        world: World,
        fleet: Fleet,
        *,
        loopback: bool = False,
        hold_after_s: float | None = None,
    ) -> None:
        self.world = world
        self.fleet = fleet
        self.dt = float(world.dt)
        self.seed = world.seed
        self.tick = 0
        self.time = 0.0
        self.robot_ids = [r.id for r in world.robots]
        self.object_ids = [o.id for o in world.objects]
        self.description = f"ROS 2 fleet on DDS domain {fleet.domain}" + (
            " (loopback)" if loopback else ""
        )
        self.hold_after_s = max(0.25, 5 * self.dt) if hold_after_s is None else float(hold_after_s)
        self._robots = list(world.robots)
        self._link = DdsLink(fleet.domain, loopback=loopback)
        cq, pq = fleet.qos.commands, fleet.qos.poses
        self._cmd = [
            self._link.writer(fleet.command_topic(r.id), Twist, cq.reliability, cq.depth)
            for r in self._robots
        ]
        self._pose_topics = [fleet.pose_topic(r.id) for r in self._robots]
        self._object_topics = {o.id: fleet.object_topic(o.id) for o in world.objects
                               if o.id in fleet.objects}  # fmt: skip
        self._robot_in = [
            self._link.reader(topic, _pose_type(fleet.robots[r.id].pose.message),
                              pq.reliability, pq.depth)
            for r, topic in zip(self._robots, self._pose_topics, strict=True)
        ]  # fmt: skip
        self._object_in = {
            oid: self._link.reader(topic, _pose_type(fleet.objects[oid].message),
                                   pq.reliability, pq.depth)
            for oid, topic in self._object_topics.items()
        }  # fmt: skip
        self._robot_pose: list[PoseSample | None] = [None] * len(self._robots)
        self._robot_prev: list[PoseSample | None] = [None] * len(self._robots)
        self._object_pose: dict[int, PoseSample] = {}
        self._object_prev: dict[int, PoseSample] = {}
        self._stale: set[tuple[str, int]] = set()
        self._faults: list[tuple[str, int, str]] = []
        self.faults_total = 0
        self.watchdog_holds = 0
        self.zero_sends = 0
        self.zero_failures = 0
        self._last_send = time.monotonic()
        self._held = True
        self._next = 0.0
        self._closed = False
        self._watchdog: threading.Thread | None = None
        self._stop_watchdog = threading.Event()
        self.trajectory = Trajectory(self.robot_ids, self.object_ids, self.dt)
        self._tracker: CoverageTracker | None = None
        self._set_arrays()

    # -- poses --------------------------------------------------------------------------------
    def _sample(self, msg: Odometry | PoseStamped, now: float) -> PoseSample:
        pose = msg.pose.pose if isinstance(msg, Odometry) else msg.pose
        x, y, h = self.fleet.transform.to_world(
            pose.position.x, pose.position.y, quaternion_to_yaw(pose.orientation)
        )
        return PoseSample(x, y, h, _seconds(msg.header.stamp), now)

    def read_poses(self) -> None:
        """Take the newest waiting pose of every robot and object (none waiting: keep the last)."""
        now = time.monotonic()
        for i, reader in enumerate(self._robot_in):
            msg = DdsLink.latest(reader)
            if msg is not None:
                self._robot_prev[i], self._robot_pose[i] = (
                    self._robot_pose[i],
                    self._sample(msg, now),
                )
        for oid, reader in self._object_in.items():
            msg = DdsLink.latest(reader)
            if msg is not None:
                prev = self._object_pose.get(oid)
                if prev is not None:
                    self._object_prev[oid] = prev
                self._object_pose[oid] = self._sample(msg, now)

    def missing(self) -> list[str]:
        """The robots and objects with no pose yet, as ``robot 1 (rt/robot1/odom)`` texts."""
        out = [
            f"robot {r.id} ({topic})"
            for r, p, topic in zip(self._robots, self._robot_pose, self._pose_topics, strict=True)
            if p is None
        ]
        out += [
            f"object {oid} ({topic})"
            for oid, topic in self._object_topics.items()
            if oid not in self._object_pose
        ]
        return out

    def wait_for_poses(
        self,
        timeout_s: float | None = None,
        *,
        stop: Callable[[], bool] | None = None,
        on_wait: Callable[[list[str]], None] | None = None,
    ) -> World:
        """Wait until every robot and mapped object has sent a pose; returns (and keeps as
        ``world``) the world with the measured positions and headings.

        Args:
            timeout_s: the limit (default: the fleet's ``start_timeout_s``).
            stop: polled while waiting; True ends the wait with :class:`FleetError`.
            on_wait: called about once a second with what is still missing.

        Raises:
            FleetError: the limit passed (or ``stop``) with poses missing (the message lists them),
                or the measured poses do not fit the world (a robot outside the arena, in an
                obstacle or overlapping another: a wrong transform, say).
        """
        limit = self.fleet.start_timeout_s if timeout_s is None else float(timeout_s)
        end = time.monotonic() + limit
        told = time.monotonic()
        while True:
            self.read_poses()
            missing = self.missing()
            if not missing:
                break
            now = time.monotonic()
            if now >= end or (stop is not None and stop()):
                shown = ", ".join(missing[:8]) + (
                    f" and {len(missing) - 8} more" if len(missing) > 8 else ""
                )
                why = "stopped" if now < end else f"after {limit:g} s"
                raise FleetError(
                    f"no pose from {shown} {why}: is the fleet running on DDS domain "
                    f"{self.fleet.domain}{' (loopback)' if self._link.loopback else ''}?"
                )
            if on_wait is not None and now - told >= 1.0:
                told = now
                on_wait(missing)
            time.sleep(0.01)
        measured = self._measured_world()
        problems = [p.reason for p in check_world(measured)]
        if problems:
            shown = "; ".join(problems[:3]) + (
                f"; and {len(problems) - 3} more" if len(problems) > 3 else ""
            )
            raise FleetError(
                f"the fleet's measured poses do not fit the world: {shown} (check the fleet file's "
                "transform and the world's arena and robot radii)"
            )
        self.world = measured
        self._set_arrays()
        return self.world

    def _measured_world(self) -> World:
        robots = [
            r.model_copy(update={"position": (p.x, p.y), "heading": _wrap(p.heading)})
            for r, p in zip(self._robots, self._robot_pose, strict=True)
            if p is not None
        ]
        objects = [
            o.model_copy(
                update={"position": (self._object_pose[o.id].x, self._object_pose[o.id].y)}
            )
            if o.id in self._object_pose
            else o
            for o in self.world.objects
        ]
        return self.world.model_copy(update={"robots": robots, "objects": objects})

    def _set_arrays(self) -> None:
        """The state arrays from the latest poses (the world's values where none came yet)."""
        n = len(self._robots)
        pos = np.array([r.position for r in self._robots], dtype=float).reshape(n, 2)
        head = np.array([r.heading for r in self._robots], dtype=float)
        vel = np.zeros((n, 2))
        for i, p in enumerate(self._robot_pose):
            if p is not None:
                pos[i], head[i] = (p.x, p.y), p.heading
                vel[i] = _velocity(self._robot_prev[i], p)
        objs = self.world.objects
        opos = np.array([o.position for o in objs], dtype=float).reshape(len(objs), 2)
        ovel = np.zeros((len(objs), 2))
        for j, o in enumerate(objs):
            p = self._object_pose.get(o.id)
            if p is not None:
                opos[j] = (p.x, p.y)
                ovel[j] = _velocity(self._object_prev.get(o.id), p)
        for a in (pos, head, vel, opos, ovel):
            a.flags.writeable = False
        self.robot_positions, self.robot_headings, self.robot_velocities = pos, head, vel
        self.object_positions, self.object_velocities = opos, ovel

    # -- the plant interface --------------------------------------------------------------------
    def start(self) -> None:
        """Hold every robot (zero Twist), record the first frame and start the watchdog."""
        self.stop_all()
        sensing = np.array([r.sensing_radius for r in self._robots], dtype=float)
        self._tracker = CoverageTracker(self.world.regions, self.world.coverage_cell, sensing)
        self._tracker.update(self.robot_positions)
        self.trajectory.append(self.time, self.robot_positions, self.robot_headings,
                               self.object_positions)  # fmt: skip
        self._next = time.monotonic() + self.dt
        self._watchdog = threading.Thread(
            target=self._watch, name="lan2cb-fleet-watchdog", daemon=True
        )
        self._watchdog.start()

    def send(self, velocities: np.ndarray) -> None:
        """Send each robot the Twist of its world velocity (a held robot gets zero)."""
        v = np.asarray(velocities, dtype=float)
        for i, r in enumerate(self._robots):
            if ("robot", r.id) in self._stale:
                twist = _ZERO
            else:
                twist = body_twist((v[i, 0], v[i, 1]), float(self.robot_headings[i]), r.kind,
                                   r.max_speed, r.max_turn_rate, self.dt)  # fmt: skip
            self._link.write(self._cmd[i], twist)
        self._last_send = time.monotonic()
        self._held = False

    def step(self, velocities: np.ndarray) -> None:
        """Send the commands, wait for the next tick (real time, ``dt``), then :meth:`sense`."""
        self.send(velocities)
        now = time.monotonic()
        if self._next > now:
            time.sleep(self._next - now)
            self._next += self.dt
        else:  # behind: start the schedule again rather than rush to catch up
            self._next = now + self.dt
        self.sense()

    def sense(self) -> None:
        """End of a tick: the newest poses, stale checks, state arrays, clock, coverage, frame."""
        self.read_poses()
        self._check_stale()
        self._set_arrays()
        self.tick += 1
        self.time = self.tick * self.dt
        if self._tracker is not None:
            self._tracker.update(self.robot_positions)
        self.trajectory.append(self.time, self.robot_positions, self.robot_headings,
                               self.object_positions)  # fmt: skip

    @property
    def pose_stamps(self) -> list[float | None]:
        """The header stamp (s) of each robot's newest pose, in ``world.robots`` order."""
        return [None if p is None else p.stamp for p in self._robot_pose]

    def _check_stale(self) -> None:
        now, limit = time.monotonic(), self.fleet.stale_pose_s
        entities = [("robot", r.id, p, topic) for r, p, topic
                    in zip(self._robots, self._robot_pose, self._pose_topics, strict=True)]  # fmt: skip
        entities += [("object", oid, self._object_pose.get(oid), topic)
                     for oid, topic in self._object_topics.items()]  # fmt: skip
        for what, eid, pose, topic in entities:
            age = math.inf if pose is None else now - pose.received
            key = (what, eid)
            if age > limit and key not in self._stale:
                self._stale.add(key)
                held = "held (zero Twist)" if what == "robot" else "its last position is used"
                self._faults.append((what, eid, f"{what} {eid}: no pose on {topic} for {age:.2f} s "
                                                f"(limit {limit:g} s): {held}"))  # fmt: skip
                self.faults_total += 1
            elif age <= limit and key in self._stale:
                self._stale.discard(key)

    def drain_faults(self) -> list[tuple[str, int, str]]:
        """The faults since the last call: ``(robot|object, id, message)``."""
        out, self._faults = self._faults, []
        return out

    @property
    def stale(self) -> list[tuple[str, int]]:
        """The robots and objects whose pose is stale now, as ``(robot|object, id)``."""
        return sorted(self._stale)

    @property
    def coverage_tracker(self) -> CoverageTracker | None:
        """The coverage of the world's regions by the robots' measured positions."""
        return self._tracker

    def coverages(self) -> dict[int, float]:
        """Coverage of every region (nothing covered before :meth:`start`)."""
        return self._tracker.fractions() if self._tracker is not None else {}

    # -- stopping -------------------------------------------------------------------------------
    def stop_all(self, repeats: int = 3) -> None:
        """Send every robot a zero Twist (``repeats`` times, 10 ms apart); best effort: a write
        DDS refuses is skipped (the next repeat, the watchdog or the robot's own command timeout
        stops that robot), never an error on the way out."""
        for k in range(repeats):
            for writer in self._cmd:
                try:
                    self._link.write(writer, _ZERO)
                except FleetError:
                    self.zero_failures += 1
            if k + 1 < repeats:
                time.sleep(0.01)
        self.zero_sends += 1
        self._held = True

    def _watch(self) -> None:
        while not self._stop_watchdog.wait(0.05):
            if not self._held and time.monotonic() - self._last_send > self.hold_after_s:
                self.stop_all(repeats=1)
                self.watchdog_holds += 1

    def close(self) -> None:
        """Stop every robot (zero Twists), stop the watchdog and leave DDS; safe to call twice."""
        if self._closed:
            return
        self._closed = True
        self._stop_watchdog.set()
        if self._watchdog is not None:
            self._watchdog.join(timeout=1.0)
        try:
            self.stop_all()
            for writer in self._cmd:
                DdsLink.wait_for_acks(writer, _DURATION_200MS)
        finally:
            self._link.close()

    def __enter__(self) -> FleetPlant:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _pose_type(message: str) -> type:
    return Odometry if message == "odometry" else PoseStamped


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _velocity(prev: PoseSample | None, cur: PoseSample) -> tuple[float, float]:
    """World velocity between two samples by their stamps (zero without an earlier sample)."""
    if prev is None or not cur.stamp > prev.stamp:
        return (0.0, 0.0)
    span = cur.stamp - prev.stamp
    return ((cur.x - prev.x) / span, (cur.y - prev.y) / span)


_DURATION_200MS = 200_000_000
"""Nanoseconds to wait for the last zero Twists to be acknowledged at :meth:`FleetPlant.close`."""
