"""The 2D multi-robot simulator: robots, herdable and target objects, obstacles, coverage.

One :meth:`Simulator.step` advances the world by ``world.dt`` seconds:

1. robots take the commanded velocities (speed-clamped; unicycles turn at a limited rate);
2. herdable objects move by the Strombom model (:mod:`.herding`) from the state at the start of
   the tick, targets move along their path or velocity, or react to the robots' positions at
   the start of the tick (:mod:`.targets`, :mod:`.reactive`), static objects stay;
3. every moving disc is pushed out of obstacles and kept inside the arena (:mod:`.collisions`);
4. coverage of regions is updated (:mod:`.coverage`) and a frame is recorded (:mod:`.trajectory`).

The simulator does NOT limit acceleration and does NOT separate robots from each other or from
objects: the safety shield, applied to the commands before :meth:`Simulator.step`, does that.
A few holonomic robots in a world without objects are stepped in plain Python floats
(:mod:`.few`), with the same results.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import CommandError, CoverageDisabledError, SimulatorSetupError, UnknownIdError
from ..world.model import World
from .collisions import Collider
from .coverage import CoverageTracker
from .few import MAX_ROBOTS, FewRobots
from .herding import Herd
from .targets import Targets
from .trajectory import Trajectory

_STILL = 1e-9
"""Commanded speeds below this (m/s) leave a robot's heading unchanged."""


def _index(rows: np.ndarray) -> slice | np.ndarray:
    """A slice when ``rows`` is a contiguous ascending range (views, no copies), else ``rows``."""
    if len(rows) and np.array_equal(rows, np.arange(rows[0], rows[0] + len(rows))):
        return slice(int(rows[0]), int(rows[0]) + len(rows))
    return rows


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def _finite_rows(v: np.ndarray) -> np.ndarray:
    """``v`` (N, 2) with its rows that are not all finite replaced by zeros."""
    finite = np.isfinite(v)
    if np.count_nonzero(finite) != finite.size:
        v = np.where(finite.all(axis=1, keepdims=True), v, 0.0)
    return v


class Simulator:
    """A running simulation of one world.

    Robot arrays are in the order of ``world.robots``, object arrays in the order of
    ``world.objects``. State arrays are replaced (never mutated) at each step and are read-only,
    so a reference kept from an earlier tick stays valid.

    Args:
        world: The scene to simulate.
        seed: Seed of the random generator (herd noise and grazing); default ``world.seed``.
            The same seed and commands give identical runs.
        record: Record a :class:`Trajectory` (initial state at t=0 included).
        record_every: Record one frame every this many ticks.
        coverage: Track region coverage (``coverage`` / ``coverages``).

    Raises:
        SimulatorSetupError: ``record_every`` is smaller than 1.

    Example:
        sim = Simulator(world_from_data(data), seed=1)
    """

    def __init__(
        self,
        world: World,
        seed: int | None = None,
        *,
        record: bool = True,
        record_every: int = 1,
        coverage: bool = True,
    ) -> None:
        if int(record_every) < 1:
            raise SimulatorSetupError(f"record_every must be at least 1 (got {record_every})")
        self.world = world
        self.dt = float(world.dt)
        self.seed = world.seed if seed is None else int(seed)
        self.tick = 0
        self.time = 0.0
        self.robot_ids = [r.id for r in world.robots]
        self.object_ids = [o.id for o in world.objects]
        self._robot_rows = {rid: i for i, rid in enumerate(self.robot_ids)}
        self._object_rows = {oid: i for i, oid in enumerate(self.object_ids)}
        self._rng = np.random.default_rng(self.seed)
        self._record = bool(record)
        self._record_every = int(record_every)
        robots, objects = world.robots, world.objects
        n, m = len(robots), len(objects)
        self._n = n

        self._max_speed = np.array([r.max_speed for r in robots], dtype=np.float64)
        self.robot_radii = _frozen(np.array([r.radius for r in robots], dtype=np.float64))
        """(N,) robot radii in metres."""
        self.object_radii = _frozen(np.array([o.radius for o in objects], dtype=np.float64))
        """(M,) object radii in metres."""
        uni = np.array([r.kind == "unicycle" for r in robots], dtype=bool)
        self._uni = np.flatnonzero(uni)
        self._holo = _index(np.flatnonzero(~uni))
        self._all_holo = not uni.any()
        self._turn = np.array([r.max_turn_rate for r in robots], dtype=np.float64)[self._uni]

        kinds = [o.kind for o in objects]
        herd_rows = np.array([i for i, k in enumerate(kinds) if k == "herdable"], dtype=int)
        target_rows = np.array([i for i, k in enumerate(kinds) if k == "target"], dtype=int)
        self._herd_rows = _index(herd_rows + n)
        self._herd = (
            Herd(world.herding, len(herd_rows), n, self.dt, self._rng, world.forbidden_regions)
            if len(herd_rows)
            else None
        )
        self._target_rows = _index(target_rows + n)
        self._targets = (
            Targets([objects[i] for i in target_rows], world.arena, world.regions)
            if len(target_rows)
            else None
        )

        pos = np.zeros((n + m, 2))
        pos[:n] = [r.position for r in robots]
        if m:
            pos[n:] = [o.position for o in objects]
        if self._targets is not None:
            pos[self._target_rows] = self._targets.initial_positions(pos[self._target_rows])

        movable = np.array([True] * n + [k != "static" for k in kinds], dtype=bool)
        self._movable = _index(np.flatnonzero(movable))
        radii = np.concatenate([self.robot_radii, self.object_radii])
        self._collider = Collider(world.arena, world.obstacles, radii[movable])
        if self._targets is not None and len(self._targets.velocity_rows):
            # Rows of velocity targets inside the movable subset, for bouncing off obstacles.
            mov_rows = np.flatnonzero(movable)
            tv = target_rows[self._targets.velocity_rows] + n
            self._bounce_rows: np.ndarray | None = np.searchsorted(mov_rows, tv)
        else:
            self._bounce_rows = None

        self._few = (
            FewRobots(self._max_speed, self._collider, self.dt)
            if n <= MAX_ROBOTS and self._all_holo and not m
            else None
        )
        # Objects only need their centre inside the arena: settle every moving disc at t=0.
        self._collide(pos, pos.copy())
        self._set_state(pos, np.zeros((n + m, 2)), np.array([r.heading for r in robots], float))
        self._pts = pos.tolist()  # the positions as lists, for the few-robot step
        self._tracker: CoverageTracker | None = None
        if coverage:
            sensing = np.array([r.sensing_radius for r in robots], dtype=np.float64)
            self._tracker = CoverageTracker(world.regions, world.coverage_cell, sensing)
            self._tracker.update(self._robot_pos)
        self.trajectory = Trajectory(self.robot_ids, self.object_ids, self.dt)
        """Recorded frames (empty when ``record=False``)."""
        if self._record:
            self._record_frame()

    # -- state -------------------------------------------------------------------------------

    def _set_state(self, pos: np.ndarray, vel: np.ndarray, headings: np.ndarray) -> None:
        n = self._n
        self._pos = _frozen(pos)
        self._vel = _frozen(vel)
        self._robot_pos, self._object_pos = pos[:n], pos[n:]
        self._robot_vel, self._object_vel = vel[:n], vel[n:]
        self._headings = _frozen(headings)

    @property
    def robot_positions(self) -> np.ndarray:
        """(N, 2) robot centres in metres (read-only)."""
        return self._robot_pos

    @property
    def robot_velocities(self) -> np.ndarray:
        """(N, 2) velocities actually realised in the last step (displacement / dt), m/s."""
        return self._robot_vel

    @property
    def robot_headings(self) -> np.ndarray:
        """(N,) robot headings in radians: the unicycle's orientation, or for a holonomic robot
        the direction of its last non-zero commanded velocity."""
        return self._headings

    @property
    def object_positions(self) -> np.ndarray:
        """(M, 2) object centres in metres (read-only)."""
        return self._object_pos

    @property
    def object_velocities(self) -> np.ndarray:
        """(M, 2) object velocities realised in the last step (displacement / dt), m/s."""
        return self._object_vel

    @property
    def herd_alarmed(self) -> np.ndarray:
        """(H,) True for each herdable object (in object order) alarmed by a robot last step."""
        if self._herd is None:
            return np.zeros(0, dtype=bool)
        return self._herd.alarmed.copy()

    def robot_index(self, robot_id: int) -> int:
        """Row of a robot in the (N, ...) arrays.

        Args:
            robot_id: The robot's id.

        Returns:
            Its row index (its position in ``world.robots``).

        Raises:
            UnknownIdError: No robot has this id (also a ``KeyError``).

        Example:
            x, y = sim.robot_positions[sim.robot_index(3)]
        """
        try:
            return self._robot_rows[robot_id]
        except KeyError:
            raise UnknownIdError(
                f"no robot with id {robot_id} (robots: {self.robot_ids})"
            ) from None

    def object_index(self, object_id: int) -> int:
        """Row of an object in the (M, ...) arrays.

        Args:
            object_id: The object's id.

        Returns:
            Its row index (its position in ``world.objects``).

        Raises:
            UnknownIdError: No object has this id (also a ``KeyError``).

        Example:
            x, y = sim.object_positions[sim.object_index(10)]
        """
        try:
            return self._object_rows[object_id]
        except KeyError:
            raise UnknownIdError(
                f"no object with id {object_id} (objects: {self.object_ids})"
            ) from None

    # -- stepping ----------------------------------------------------------------------------

    def _command(self, velocities: object) -> np.ndarray:
        """Validated (N, 2) commands with non-finite rows replaced by zero."""
        return _finite_rows(self._shaped(velocities))

    def _shaped(self, velocities: object) -> np.ndarray:
        """The commands as an (N, 2) float array (maybe not finite)."""
        try:
            v = np.asarray(velocities, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise CommandError(
                f"velocities must be numbers, an (N, 2) array in m/s: {exc}"
            ) from None
        if v.shape != (self._n, 2):
            raise CommandError(
                f"velocities must have shape ({self._n}, 2): one (vx, vy) row in m/s per robot, "
                f"in world.robots order; got shape {v.shape}"
            )
        return v

    def _holonomic(self, v: np.ndarray, headings: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Speed-clamped velocities of the holonomic robots and their new headings (a new array,
        or ``headings`` itself when none moves)."""
        sp = np.sqrt(np.einsum("ij,ij->i", v, v))
        max_sp = self._max_speed if self._all_holo else self._max_speed[self._holo]
        cmd = v * np.minimum(1.0, max_sp / np.maximum(sp, _STILL))[:, None]
        moving = sp > _STILL
        count = np.count_nonzero(moving)
        if count == len(v):
            headings = np.arctan2(v[:, 1], v[:, 0])
        elif count:
            headings = np.where(moving, np.arctan2(v[:, 1], v[:, 0]), headings)
        return cmd, headings

    def _unicycle(self, u: np.ndarray, headings: np.ndarray) -> np.ndarray:
        """Velocities of the unicycle robots; updates their rows of ``headings`` in place."""
        rows = self._uni
        th = headings[rows]
        speed = np.hypot(u[:, 0], u[:, 1])
        want = np.arctan2(u[:, 1], u[:, 0])
        err = (want - th + math.pi) % (2.0 * math.pi) - math.pi
        turn = np.clip(err, -self._turn * self.dt, self._turn * self.dt)
        th = th + np.where(speed > _STILL, turn, 0.0)
        th = (th + math.pi) % (2.0 * math.pi) - math.pi
        c, s = np.cos(th), np.sin(th)
        fwd = np.clip(u[:, 0] * c + u[:, 1] * s, 0.0, self._max_speed[rows])
        headings[rows] = th
        return np.column_stack((fwd * c, fwd * s))

    def step(self, velocities: np.ndarray) -> None:
        """Advances the world by one time step ``dt``.

        Holonomic robots move with the commanded velocity, its speed clamped to ``max_speed``.
        Unicycle robots turn towards the commanded direction at most ``max_turn_rate * dt``
        radians, then drive forward at ``max(0, u . heading)`` clamped to ``max_speed``. No
        acceleration limit is applied here: the safety shield, the last filter before this call,
        enforces ``max_accel`` and robot-robot separation. A row containing NaN or inf is treated
        as a zero command for that robot. Robots and objects are then pushed out of obstacles
        and kept inside the arena, so ``robot_velocities`` may differ from the command.

        Args:
            velocities: (N, 2) desired world-frame velocities in m/s, one row per robot in the
                order of ``world.robots``.

        Raises:
            CommandError: ``velocities`` is not numeric or not of shape (N, 2) (a ``ValueError``).

        Example:
            sim.step(np.tile([0.5, 0.0], (len(sim.robot_ids), 1)))
        """
        if self._few is not None:
            self._step_few(self._few, self._shaped(velocities))
            return
        v = self._command(velocities)
        n, dt = self._n, self.dt
        old = self._pos
        if self._all_holo:
            cmd, headings = self._holonomic(v, self._headings)
        else:
            headings = self._headings.copy()
            cmd = np.empty_like(v)
            cmd[self._holo], headings[self._holo] = self._holonomic(
                v[self._holo], headings[self._holo]
            )
            cmd[self._uni] = self._unicycle(v[self._uni], headings)
        if len(old) == n:
            new = old + cmd * dt
        else:
            new = old.copy()
            new[:n] += cmd * dt
        if self._herd is not None:
            new[self._herd_rows] = self._herd.step(old[self._herd_rows], old[:n])
        if self._targets is not None:
            new[self._target_rows] = self._targets.step(old[self._target_rows], dt, old[:n])
        self._collide(new, old)
        self._set_state(new, (new - old) / dt, headings)
        self._advance(None)

    def _step_few(self, few: FewRobots, v: np.ndarray) -> None:
        """:meth:`step` of a few holonomic robots and no objects (see :mod:`.few`)."""
        out = few.step(v, self._pos, self._pts, self._headings)
        if out is None:
            out = few.step(_finite_rows(v), self._pos, self._pts, self._headings)
            assert out is not None
        pos, vel, headings = out
        pos.flags.writeable = vel.flags.writeable = False
        self._pos = self._robot_pos = pos
        self._vel = self._robot_vel = vel
        if headings is not self._headings:
            self._headings = _frozen(headings)
        self._pts = pos.tolist()
        self._advance(self._pts)

    def _advance(self, pts: list[list[float]] | None) -> None:
        """End of a step: clock, coverage (``pts``: robot centres as lists, if at hand), frame."""
        self.tick += 1
        self.time = self.tick * self.dt
        if self._tracker is not None:
            if pts is None:
                self._tracker.update(self._robot_pos)
            else:
                self._tracker._update_few(self._robot_pos, pts)
        if self._record and self.tick % self._record_every == 0:
            self._record_frame()

    def _collide(self, new: np.ndarray, old: np.ndarray) -> None:
        mov = self._movable
        sub = new[mov]  # a view when mov is a slice
        before = sub[self._bounce_rows] if self._bounce_rows is not None else None
        self._collider.resolve(sub, old[mov])
        if isinstance(mov, np.ndarray):
            new[mov] = sub
        if before is not None and self._targets is not None:
            self._targets.bounce(sub[self._bounce_rows] - before)

    def _record_frame(self) -> None:
        self.trajectory.append(self.time, self._robot_pos, self._headings, self._object_pos)

    # -- coverage ----------------------------------------------------------------------------

    def _coverage_tracker(self) -> CoverageTracker:
        if self._tracker is None:
            raise CoverageDisabledError("coverage tracking is off (Simulator(..., coverage=False))")
        return self._tracker

    def coverage(self, region_id: int) -> float:
        """Fraction of a region's cells that some robot has sensed so far (t=0 included).

        A cell (side ``world.coverage_cell``) is seen when its centre is within a robot's
        ``sensing_radius``; coverage never decreases.

        Args:
            region_id: Id of a region of the world.

        Returns:
            Coverage between 0.0 and 1.0.

        Raises:
            UnknownIdError: No region has this id.
            CoverageDisabledError: The simulator was built with ``coverage=False``.

        Example:
            if sim.coverage(2) >= 0.95: print("region 2 explored")
        """
        return self._coverage_tracker().fraction(region_id)

    def coverages(self) -> dict[int, float]:
        """Coverage of every region.

        Returns:
            Mapping region id -> fraction of its cells seen so far (0.0 to 1.0).

        Raises:
            CoverageDisabledError: The simulator was built with ``coverage=False``.

        Example:
            mean = sum(sim.coverages().values()) / len(sim.world.regions)
        """
        return self._coverage_tracker().fractions()

    @property
    def coverage_tracker(self) -> CoverageTracker | None:
        """The coverage tracker (cell centres and seen flags per region), None when disabled."""
        return self._tracker
