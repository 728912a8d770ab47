"""The low-level controller: turns each robot's current command into a desired velocity.

It keeps per-robot progress (the waypoint being approached), so a command returned again unchanged
continues where it was. Its output goes through the safety shield before it reaches the simulator.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..world.model import World
from .commands import FollowPath, GoTo, Hold, Velocity

AnyCommand = GoTo | FollowPath | Velocity | Hold

BRAKING = 0.8
"""Fraction of the robot's acceleration limit used to plan stops."""


@dataclass
class _Track:
    command: AnyCommand
    index: int = 0
    reached: bool = False


class Controller:
    """Tracks one command per robot and produces desired velocities (m/s), world frame.

    Args:
        world: the scene (robot order, max speeds, acceleration limits, dt).
    """

    def __init__(self, world: World) -> None:
        self.world = world
        self.dt = world.dt
        self.robot_ids = [r.id for r in world.robots]
        self._index = {rid: i for i, rid in enumerate(self.robot_ids)}
        self._max_speed = np.array([r.max_speed for r in world.robots])
        self._max_accel = np.array([r.max_accel for r in world.robots])
        self._tracks: dict[int, _Track] = {rid: _Track(Hold()) for rid in self.robot_ids}

    def set_command(self, robot_id: int, command: AnyCommand) -> None:
        """Give ``robot_id`` a command; the same command again keeps its progress."""
        if robot_id not in self._index:
            raise KeyError(f"no robot with id {robot_id}")
        track = self._tracks[robot_id]
        if track.command is not command and track.command != command:
            self._tracks[robot_id] = _Track(command)

    def command(self, robot_id: int) -> AnyCommand:
        """The command ``robot_id`` is following."""
        return self._tracks[robot_id].command

    def reached(self, robot_id: int) -> bool:
        """True once a go-to or (non-looping) path command has arrived at its final point."""
        return self._tracks[robot_id].reached

    def done_flags(self, positions: Sequence[Sequence[float]]) -> list[bool]:
        """Per robot (world order): is its current command complete at ``positions`` (N, 2)?

        A go-to within its tolerance of the goal, a non-looping path on its last waypoint within
        its tolerance, a hold: True. Still driving, a looping path, a velocity: False.
        """
        return [self.is_done(rid, positions[self._index[rid]]) for rid in self.robot_ids]

    def is_done(self, robot_id: int, position: Sequence[float]) -> bool:
        """Is ``robot_id``'s current command complete with the robot at ``position``?"""
        track = self._tracks[robot_id]
        cmd = track.command
        if isinstance(cmd, Hold):
            return True
        if isinstance(cmd, GoTo):
            return track.reached or math.dist(position, (cmd.x, cmd.y)) <= cmd.tolerance
        if isinstance(cmd, FollowPath) and not cmd.loop:
            last = cmd.waypoints[-1]
            return track.index == len(cmd.waypoints) - 1 and (
                track.reached or math.dist(position, (last.x, last.y)) <= cmd.tolerance
            )
        return False

    def stop(self, robot_id: int, positions: np.ndarray) -> None:
        """Stop ``robot_id`` (robots at ``positions`` (N, 2), world order): a robot whose go-to or
        path is complete (within its tolerance) settles on its final point; any other robot holds
        where it is."""
        track = self._tracks[robot_id]
        cmd = track.command
        done = self.is_done(robot_id, positions[self._index[robot_id]])
        if isinstance(cmd, GoTo | FollowPath) and done:
            last = cmd if isinstance(cmd, GoTo) else cmd.waypoints[-1]
            goal = GoTo(x=last.x, y=last.y, speed=cmd.speed, tolerance=cmd.tolerance)
            if goal != cmd:
                self._tracks[robot_id] = _Track(goal, reached=True)
            return
        self.set_command(robot_id, Hold())

    def velocities(self, positions: np.ndarray) -> np.ndarray:
        """Desired velocities (N, 2), m/s, for robots at ``positions`` (N, 2) metres."""
        out = np.zeros((len(self.robot_ids), 2))
        for rid, track in self._tracks.items():
            i = self._index[rid]
            out[i] = self._velocity(i, track, positions[i])
        return out

    def _cap(self, i: int, speed: float | None) -> float:
        cap = float(self._max_speed[i])
        return cap if speed is None else min(cap, speed)

    def _approach(self, i: int, pos: np.ndarray, goal: np.ndarray, cap: float) -> np.ndarray:
        """Velocity towards ``goal`` that stops there: min(cap, braking profile, no overshoot)."""
        delta = goal - pos
        d = math.hypot(delta[0], delta[1])
        if d < 1e-9:
            return np.zeros(2)
        v = min(cap, math.sqrt(2 * BRAKING * self._max_accel[i] * d), d / self.dt)
        return delta / d * v

    def _velocity(self, i: int, track: _Track, pos: np.ndarray) -> np.ndarray:
        cmd = track.command
        if isinstance(cmd, Hold):
            return np.zeros(2)
        if isinstance(cmd, Velocity):
            return np.array([cmd.vx, cmd.vy])
        if isinstance(cmd, GoTo):
            goal = np.array([cmd.x, cmd.y])
            if math.dist(pos, goal) <= cmd.tolerance:
                track.reached = True
            return self._approach(i, pos, goal, self._cap(i, cmd.speed))
        return self._follow(i, track, cmd, pos)

    def _follow(self, i: int, track: _Track, cmd: FollowPath, pos: np.ndarray) -> np.ndarray:
        wps = cmd.waypoints
        base = self._cap(i, cmd.speed)
        for _ in range(len(wps)):
            wp = wps[track.index]
            cap = base if wp.max_speed is None else min(base, wp.max_speed)
            goal = np.array([wp.x, wp.y])
            d = math.dist(pos, goal)
            if track.index == len(wps) - 1 and not cmd.loop:
                if d <= cmd.tolerance:
                    track.reached = True
                return self._approach(i, pos, goal, cap)
            if d > max(cmd.tolerance, cap * self.dt * 1.5):
                return (goal - pos) / d * cap
            # Passed an intermediate waypoint without stopping: aim at the next one.
            track.index = (track.index + 1) % len(wps)
        return np.zeros(2)  # a looping path whose points all lie under the robot
