"""The low-level controller: turns each robot's current command into a desired velocity.

It keeps per-robot progress (the waypoint being approached), so a command returned again unchanged
continues where it was. Its output goes through the safety shield before it reaches the simulator.

Go-to, velocity and hold commands live in arrays (one row per robot, world order), so a team
command (:class:`~.commands.GoToEach`, :class:`~.commands.HoldEach`) is stored and tracked
without any per-robot Python object, and go-to velocities are computed for all robots at once with
the same floating-point operations as one robot's (the results are identical bit for bit). Paths
are followed robot by robot.

The controller also knows, per robot, which node gave its current command (the *issuer*) and which
running node drives it now (the *driver*), both as the executive's node tokens (one per start of a
node; -1: none). A robot that a running node drives counts as done only once that node has given it
a command (:meth:`done_flags`): a hold left from before the node started, or one the executive
imposed (a faulted unit, a node without an execute unit), is not the node's command.

Parking (:mod:`.parking`): a unicycle whose go-to or path is complete gets zero velocity; a robot
with a heading to face (a turn_to, or a go-to or path with ``heading``) turns in place once it has
arrived, then gets zero. Holonomic robots without a heading behave exactly as before.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..world.model import World
from .commands import (
    HEADING_TOLERANCE,
    FollowPath,
    GoTo,
    GoToEach,
    Hold,
    HoldEach,
    TurnTo,
    Velocity,
)
from .parking import park
from .together import in_step

AnyCommand = GoTo | FollowPath | Velocity | Hold | TurnTo
TeamCommand = GoToEach | HoldEach

BRAKING = 0.8
"""Fraction of the robot's acceleration limit used to plan stops."""

HOLD, VELOCITY, GOTO, PATH, TURN = 0, 1, 2, 3, 4
"""Row modes: what kind of command a robot follows."""
_HOLD = Hold()
NO_NODE = -1
"""The issuer or driver of a robot that no node commands or drives."""
NO_TEAM = -1
"""The team label of a row that arrives on its own (see :mod:`.together`)."""
_TEAM_CACHE = 8
"""Team commands whose robot rows are kept (the same command returned every step is looked up
once)."""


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
        n = len(self.robot_ids)
        self._max_speed = np.array([r.max_speed for r in world.robots], dtype=np.float64)
        self._max_accel = np.array([r.max_accel for r in world.robots], dtype=np.float64)
        ids = np.array(self.robot_ids, dtype=np.int64)
        self._order = np.argsort(ids, kind="stable")
        self._sorted_ids = ids[self._order]
        self._mode = np.zeros(n, dtype=np.int8)  # HOLD
        self._goal = np.zeros((n, 2))
        self._speed = np.full(n, np.nan)  # the command's speed (NaN: None)
        self._cap = self._max_speed.copy()  # min(max_speed, speed)
        self._tol = np.full(n, 0.05)
        self._reached = np.zeros(n, dtype=bool)
        self._vel = np.zeros((n, 2))
        self._team = np.full(n, NO_TEAM, dtype=np.int64)  # GOTO rows arriving together: a label
        self._next_team = 0
        self._issuer = np.full(n, NO_NODE, dtype=np.int64)  # node token of the current command
        self._driver = np.full(n, NO_NODE, dtype=np.int64)  # node token of the running node
        self._commands: list[AnyCommand | None] = [_HOLD] * n
        """Each robot's command object (None: a row of a team command, rebuilt on demand)."""
        self._paths: dict[int, _Track] = {}  # row -> track, PATH rows only
        self._teams: dict[int, tuple[TeamCommand, np.ndarray]] = {}
        self._team_goals: dict[int, tuple[GoToEach, np.ndarray]] = {}
        self._uni = np.array([r.kind == "unicycle" for r in world.robots], dtype=bool)
        self._headings = np.array([r.heading for r in world.robots], dtype=np.float64)
        self._face = np.full(n, np.nan)  # heading to face (GOTO, PATH, TURN rows; NaN: none)
        self._face_tol = np.zeros(n)
        self._turned = np.zeros(n, dtype=bool)
        self._parking = bool(self._uni.any())  # any unicycle, or a heading ever given

    # -- commands ----------------------------------------------------------------------------
    def set_command(self, robot_id: int, command: AnyCommand, issuer: int = NO_NODE) -> None:
        """Give ``robot_id`` a command; the same command again keeps its progress.

        Args:
            robot_id: the robot.
            command: its command.
            issuer: the token of the node whose execute gave it (:data:`NO_NODE`: none).
        """
        i = self._index.get(robot_id)
        if i is None:
            raise KeyError(f"no robot with id {robot_id}")
        self._issuer[i] = issuer
        current = self._commands[i]
        if current is command:
            return
        if current is None and self._team[i] == NO_TEAM:
            current = self._rebuilt(i)
        if current == command:
            return
        self._assign(i, command)

    def set_team(self, team: TeamCommand, issuer: int = NO_NODE) -> None:
        """Give every robot of a team command its part; a robot whose go-to is unchanged (the
        same point, speed and tolerance, whether it came from a team command or its own) keeps
        its progress. ``issuer``: as for :meth:`set_command`.

        Raises:
            KeyError: an id that is no robot.
        """
        rows = self.rows(team)
        self._issuer[rows] = issuer
        paths = self._paths
        if paths:
            for i in rows.tolist():
                paths.pop(i, None)
        commands = self._commands
        if isinstance(team, HoldEach):
            self._hold_rows(rows)
            return
        goal = self._goals(team)
        speed = np.nan if team.speed is None else float(team.speed)
        tol = float(team.tolerance)
        g = self._goal[rows]
        same = (
            (self._mode[rows] == GOTO)
            & (g[:, 0] == goal[:, 0])
            & (g[:, 1] == goal[:, 1])
            & (self._tol[rows] == tol)
        )
        old_speed = self._speed[rows]
        same &= np.isnan(old_speed) if team.speed is None else old_speed == speed
        same &= (self._team[rows] != NO_TEAM) == team.together
        if team.together:
            self._team[rows] = self._next_team
            self._next_team += 1
        else:
            self._team[rows] = NO_TEAM
        if self._parking:
            same &= np.isnan(self._face[rows])
            self._face[rows] = np.nan
        self._reached[rows] &= same
        self._mode[rows] = GOTO
        self._goal[rows] = goal
        self._speed[rows] = speed
        self._cap[rows] = (
            self._max_speed[rows]
            if team.speed is None
            else np.minimum(self._max_speed[rows], speed)
        )
        self._tol[rows] = tol
        for i in rows.tolist():
            commands[i] = None

    def hold_all(self, robot_ids: Iterable[int], issuer: int = NO_NODE) -> None:
        """Give every robot of ``robot_ids`` a hold (as ``set_command(rid, hold(), issuer)`` for
        each; by default nobody's command: the executive's own hold)."""
        rows = self._rows_of(list(robot_ids))
        self._hold_rows(rows)
        self._issuer[rows] = issuer

    # -- who drives whom ---------------------------------------------------------------------
    def drive(self, robot_ids: Iterable[int], node: int) -> None:
        """The node with token ``node`` (>= 0) drives ``robot_ids`` from now on: until it gives
        one of them a command, that robot's command does not count as done (:meth:`done_flags`).
        """
        self._driver[self._rows_of(list(robot_ids))] = node

    def release(self, robot_ids: Iterable[int], node: int) -> None:
        """The node with token ``node`` no longer drives ``robot_ids`` (robots another node
        drives now are left alone); their commands count as done by themselves again."""
        rows = self._rows_of(list(robot_ids))
        rows = rows[self._driver[rows] == node]
        self._driver[rows] = NO_NODE

    def issuer(self, robot_id: int) -> int:
        """The token of the node that gave ``robot_id``'s current command (:data:`NO_NODE`)."""
        return int(self._issuer[self._index[robot_id]])

    def driver(self, robot_id: int) -> int:
        """The token of the node driving ``robot_id`` now (:data:`NO_NODE`: none)."""
        return int(self._driver[self._index[robot_id]])

    def rows(self, team: TeamCommand) -> np.ndarray:
        """The rows (world order) of a team command's robots (kept for the last few commands).

        Raises:
            KeyError: an id that is no robot.
        """
        key = id(team)
        hit = self._teams.get(key)
        if hit is not None and hit[0] is team:
            return hit[1]
        rows = self._rows_of(team.ids)
        rows.flags.writeable = False
        while len(self._teams) >= _TEAM_CACHE:
            del self._teams[next(iter(self._teams))]
        self._teams[key] = (team, rows)
        return rows

    def _goals(self, team: GoToEach) -> np.ndarray:
        """The (K, 2) goals of a go_to_each command (kept with its rows)."""
        key = id(team)
        hit = self._team_goals.get(key)
        if hit is not None and hit[0] is team:
            return hit[1]
        goal = np.asarray(team.coordinates, dtype=np.float64).reshape(-1, 2)
        goal.flags.writeable = False
        while len(self._team_goals) >= _TEAM_CACHE:
            del self._team_goals[next(iter(self._team_goals))]
        self._team_goals[key] = (team, goal)
        return goal

    def _rows_of(self, ids: Sequence[int]) -> np.ndarray:
        wanted = np.asarray(ids, dtype=np.int64).reshape(-1)
        at = np.searchsorted(self._sorted_ids, wanted)
        at = np.minimum(at, len(self._sorted_ids) - 1)
        found = self._sorted_ids[at] == wanted
        if not found.all():
            raise KeyError(f"no robot with id {int(wanted[~found][0])}")
        return self._order[at]

    def _assign(self, i: int, command: AnyCommand) -> None:
        self._commands[i] = command
        self._team[i] = NO_TEAM
        self._paths.pop(i, None)
        self._reached[i] = False
        self._turned[i] = False
        face = getattr(command, "heading", None)
        self._face[i] = np.nan if face is None else face
        if face is not None:
            self._parking = True
            turn = isinstance(command, TurnTo)
            self._face_tol[i] = command.tolerance if turn else HEADING_TOLERANCE
        if isinstance(command, GoTo):
            self._mode[i] = GOTO
            self._goal[i] = (command.x, command.y)
            speed = command.speed
            self._speed[i] = np.nan if speed is None else speed
            cap = float(self._max_speed[i])
            self._cap[i] = cap if speed is None else min(cap, speed)
            self._tol[i] = command.tolerance
        elif isinstance(command, FollowPath):
            self._mode[i] = PATH
            self._paths[i] = _Track(command)
        elif isinstance(command, Velocity):
            self._mode[i] = VELOCITY
            self._vel[i] = (command.vx, command.vy)
        elif isinstance(command, TurnTo):
            self._mode[i] = TURN
        else:
            self._mode[i] = HOLD

    def _rebuilt(self, i: int) -> GoTo:
        """The GoTo a team command gave row ``i``."""
        speed = float(self._speed[i])
        return GoTo(
            x=float(self._goal[i, 0]),
            y=float(self._goal[i, 1]),
            speed=None if math.isnan(speed) else speed,
            tolerance=float(self._tol[i]),
        )

    def command(self, robot_id: int) -> AnyCommand:
        """The command ``robot_id`` is following (a team command's part as a GoTo)."""
        i = self._index[robot_id]
        cmd = self._commands[i]
        return self._rebuilt(i) if cmd is None else cmd

    def reached(self, robot_id: int) -> bool:
        """True once a go-to or (non-looping) path command has arrived at its final point."""
        i = self._index[robot_id]
        track = self._paths.get(i)
        return track.reached if track is not None else bool(self._reached[i])

    # -- completion --------------------------------------------------------------------------
    def done_flags(self, positions: Sequence[Sequence[float]] | np.ndarray) -> list[bool]:
        """Per robot (world order): is its current command complete at ``positions`` (N, 2)?

        A go-to within its tolerance of the goal, a non-looping path on its last waypoint within
        its tolerance, a hold: True (with a heading to face: once also faced). A turn_to once
        faced within its tolerance: True. Still driving or turning, a looping path, a velocity:
        False. A robot
        that a node drives (:meth:`drive`) whose current command that node did not give is never
        done: its node has not commanded it yet.
        """
        pos = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
        mode = self._mode
        done = mode == HOLD
        rows = np.flatnonzero(mode == GOTO)
        if len(rows):
            dist = _distances(self._goal[rows] - pos[rows])
            done[rows] = self._reached[rows] | (dist <= self._tol[rows])
            if self._parking:
                done[rows] &= np.isnan(self._face[rows]) | self._turned[rows]
        turn = mode == TURN
        done[turn] = self._turned[turn]
        for i in self._paths:
            done[i] = self._path_done(i, pos[i])
        driver = self._driver
        done &= (driver == NO_NODE) | (self._issuer == driver)
        return done.tolist()

    def targets(self) -> tuple[np.ndarray, np.ndarray]:
        """Where each robot (world order) is driving now: (N, 2) points, metres (NaN rows: no
        point, as for a hold, a velocity or a turn in place), and (N,) tolerances, metres. A
        go-to's goal; a path's waypoint being approached (its last one once there)."""
        point = np.full((len(self.robot_ids), 2), np.nan)
        tol = self._tol.copy()
        rows = np.flatnonzero(self._mode == GOTO)
        point[rows] = self._goal[rows]
        for i, track in self._paths.items():
            cmd = track.command
            assert isinstance(cmd, FollowPath)
            wp = cmd.waypoints[track.index]
            point[i] = (wp.x, wp.y)
            tol[i] = cmd.tolerance
        return point, tol

    def routes(self) -> list[list[tuple[float, float]]]:
        """Each robot's points still to drive to (world order): a go-to's goal; a path's
        waypoints from the one being approached on; ``[]`` for a hold, a velocity or a turn."""
        out: list[list[tuple[float, float]]] = [[] for _ in self.robot_ids]
        goal = self._goal.tolist()
        for i in np.flatnonzero(self._mode == GOTO).tolist():
            out[i] = [(goal[i][0], goal[i][1])]
        for i, track in self._paths.items():
            cmd = track.command
            assert isinstance(cmd, FollowPath)
            out[i] = [(w.x, w.y) for w in cmd.waypoints[track.index :]]
        return out

    def is_done(self, robot_id: int, position: Sequence[float]) -> bool:
        """Is ``robot_id``'s current command complete with the robot at ``position``? (As in
        :meth:`done_flags`: never while its driving node has not commanded it.)"""
        i = self._index[robot_id]
        if self._driver[i] != NO_NODE and self._issuer[i] != self._driver[i]:
            return False
        mode = self._mode[i]
        if mode == HOLD:
            return True
        if mode == GOTO:
            goal = (float(self._goal[i, 0]), float(self._goal[i, 1]))
            faced = math.isnan(self._face[i]) or bool(self._turned[i])
            return faced and (bool(self._reached[i]) or math.dist(position, goal) <= self._tol[i])
        if mode == TURN:
            return bool(self._turned[i])
        if mode == PATH:
            return self._path_done(i, position)
        return False

    def _path_done(self, i: int, position: Sequence[float]) -> bool:
        track = self._paths[i]
        cmd = track.command
        assert isinstance(cmd, FollowPath)
        if cmd.loop:
            return False
        last = cmd.waypoints[-1]
        return (
            track.index == len(cmd.waypoints) - 1
            and (track.reached or math.dist(position, (last.x, last.y)) <= cmd.tolerance)
            and (cmd.heading is None or bool(self._turned[i]))
        )

    def stop(self, robot_id: int, positions: np.ndarray) -> None:
        """Stop ``robot_id`` (robots at ``positions`` (N, 2), world order): a robot whose go-to or
        path is complete (within its tolerance) settles on its final point (a unicycle stays
        still; one with a heading to face turns to it first), a turn_to goes on; any other robot
        holds where it is."""
        self.stop_all([robot_id], positions)

    def stop_all(self, robot_ids: Iterable[int], positions: np.ndarray) -> None:
        """:meth:`stop` for each robot of ``robot_ids``."""
        rows = self._rows_of(list(robot_ids))
        if not len(rows):
            return
        pos = np.asarray(positions, dtype=np.float64)
        mode = self._mode[rows]
        go = rows[mode == GOTO]
        if len(go):  # a complete go-to is already its own final point: it stays
            dist = _distances(self._goal[go] - pos[go])
            idle = go[~(self._reached[go] | (dist <= self._tol[go]))]
            self._hold_rows(idle)
        for i in rows[mode == PATH].tolist():
            track = self._paths[i]
            cmd = track.command
            assert isinstance(cmd, FollowPath)
            last = cmd.waypoints[-1]
            arrived = track.index == len(cmd.waypoints) - 1 and (
                track.reached or math.dist(pos[i], (last.x, last.y)) <= cmd.tolerance
            )
            if not cmd.loop and arrived:
                turned = bool(self._turned[i])
                self._assign(i, GoTo(x=last.x, y=last.y, speed=cmd.speed, tolerance=cmd.tolerance,
                                     heading=cmd.heading))  # fmt: skip
                self._reached[i] = True
                self._turned[i] = turned
            else:
                self._hold_rows(np.array([i]))
        self._hold_rows(rows[mode == VELOCITY])

    def _hold_rows(self, rows: np.ndarray) -> None:
        """Rows now hold (a row that held already is unchanged: its ``reached`` is False)."""
        self._mode[rows] = HOLD
        self._reached[rows] = False
        self._team[rows] = NO_TEAM
        paths = self._paths
        for i in rows.tolist():
            self._commands[i] = _HOLD
            if paths:
                paths.pop(i, None)

    # -- velocities --------------------------------------------------------------------------
    def velocities(self, positions: np.ndarray, headings: np.ndarray | None = None) -> np.ndarray:
        """Desired velocities (N, 2), m/s, for robots at ``positions`` (N, 2) metres with
        ``headings`` (N,) radians (None: the last ones given; at first the world's)."""
        pos = np.asarray(positions, dtype=np.float64)
        if headings is not None:
            self._headings = np.asarray(headings, dtype=np.float64)
        out = np.zeros((len(self.robot_ids), 2))
        mode = self._mode
        rows = np.flatnonzero(mode == GOTO)
        if len(rows):
            self._go_to(rows, pos, out)
        vel = np.flatnonzero(mode == VELOCITY)
        if len(vel):
            out[vel] = self._vel[vel]
        for i, track in self._paths.items():
            out[i] = self._follow(i, track, track.command, pos[i])  # type: ignore[arg-type]
        if self._parking:
            turn = np.flatnonzero(mode == TURN)
            if len(turn):
                out[turn] = self._park(turn)
        return out

    def _park(self, rows: np.ndarray) -> np.ndarray:
        """Velocities (K, 2) of arrived or turning ``rows`` (:func:`.parking.park`)."""
        vel, self._turned[rows] = park(
            self._face[rows],
            self._headings[rows],
            self._face_tol[rows],
            self._uni[rows],
            self._turned[rows],
        )
        return vel

    def _go_to(self, rows: np.ndarray, pos: np.ndarray, out: np.ndarray) -> None:
        """Go-to velocities of ``rows`` into ``out``: :meth:`_approach` for each, vectorised."""
        delta = self._goal[rows] - pos[rows]
        d = _distances(delta)
        self._reached[rows] |= d <= self._tol[rows]
        parked = None
        if self._parking:
            parked = rows[self._reached[rows] & (self._uni[rows] | ~np.isnan(self._face[rows]))]
        moving = d >= 1e-9
        if not moving.all():
            rows, delta, d = rows[moving], delta[moving], d[moving]
        brake = np.sqrt(2 * BRAKING * self._max_accel[rows] * d)
        v = np.minimum(np.minimum(self._cap[rows], brake), d / self.dt)
        team = self._team[rows]
        together = team != NO_TEAM
        if together.any():
            v[together] = in_step(d[together], v[together], team[together])
        out[rows, 0] = delta[:, 0] / d * v
        out[rows, 1] = delta[:, 1] / d * v
        if parked is not None and len(parked):
            out[parked] = self._park(parked)

    def _cap_of(self, i: int, speed: float | None) -> float:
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

    def _follow(self, i: int, track: _Track, cmd: FollowPath, pos: np.ndarray) -> np.ndarray:
        wps = cmd.waypoints
        base = self._cap_of(i, cmd.speed)
        for _ in range(len(wps)):
            wp = wps[track.index]
            cap = base if wp.max_speed is None else min(base, wp.max_speed)
            goal = np.array([wp.x, wp.y])
            d = math.dist(pos, goal)
            if track.index == len(wps) - 1 and not cmd.loop:
                if d <= cmd.tolerance:
                    track.reached = True
                if track.reached and (self._uni[i] or cmd.heading is not None):
                    return self._park(np.array([i]))[0]
                return self._approach(i, pos, goal, cap)
            if d > max(cmd.tolerance, cap * self.dt * 1.5):
                return (goal - pos) / d * cap
            # Passed an intermediate waypoint without stopping: aim at the next one.
            track.index = (track.index + 1) % len(wps)
        return np.zeros(2)  # a looping path whose points all lie under the robot


def _distances(delta: np.ndarray) -> np.ndarray:
    """Row lengths of ``delta`` (K, 2) exactly as ``math.hypot`` gives them (numpy's ``hypot``
    may differ in the last bit, and one robot's go-to uses ``math.hypot``)."""
    return np.fromiter(
        map(math.hypot, delta[:, 0].tolist(), delta[:, 1].tolist()), np.float64, len(delta)
    )
