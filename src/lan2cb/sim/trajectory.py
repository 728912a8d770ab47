"""Recorded simulation history: times, robot positions and headings, object positions.

Frames are written into preallocated buffers whose capacity doubles when full, so appending is
amortised O(1); the public arrays are read-only views of the filled part. Files are plain
``.npz`` archives (``np.savez_compressed``), read back with ``allow_pickle=False``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import Lan2cbError

_FIELDS = ("times", "robots", "headings", "objects", "robot_ids", "object_ids", "dt")


def _readonly(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.flags.writeable = False
    return v


class Trajectory:
    """The recorded frames of one simulation run.

    Args:
        robot_ids: Robot ids, the row order of ``robots`` and ``headings``.
        object_ids: Object ids, the row order of ``objects``.
        dt: Simulation time step in seconds (frames may be ``record_every`` ticks apart; see
            ``times``).
        capacity: Number of frames to preallocate.

    Example:
        traj = Trajectory([0, 1], [], 0.05)
    """

    def __init__(
        self, robot_ids: list[int], object_ids: list[int], dt: float, capacity: int = 256
    ) -> None:
        self.robot_ids = list(robot_ids)
        self.object_ids = list(object_ids)
        self.dt = float(dt)
        n, m = len(self.robot_ids), len(self.object_ids)
        cap = max(1, int(capacity))
        self._t = np.empty(cap)
        self._r = np.empty((cap, n, 2))
        self._h = np.empty((cap, n))
        self._o = np.empty((cap, m, 2))
        self._len = 0

    def __len__(self) -> int:
        return self._len

    def append(
        self, time: float, robots: np.ndarray, headings: np.ndarray, objects: np.ndarray
    ) -> None:
        """Adds one frame (the arrays are copied).

        Args:
            time: Simulation time of the frame in seconds.
            robots: (N, 2) robot positions in metres.
            headings: (N,) robot headings in radians.
            objects: (M, 2) object positions in metres.

        Example:
            traj.append(sim.time, sim.robot_positions, sim.robot_headings, sim.object_positions)
        """
        k = self._len
        if k == len(self._t):
            self._grow()
        self._t[k] = time
        self._r[k] = robots
        self._h[k] = headings
        if self._o.shape[1]:
            self._o[k] = objects
        self._len = k + 1

    def _grow(self) -> None:
        cap = 2 * len(self._t)
        for name in ("_t", "_r", "_h", "_o"):
            old = getattr(self, name)
            new = np.empty((cap, *old.shape[1:]))
            new[: self._len] = old[: self._len]
            setattr(self, name, new)

    @property
    def times(self) -> np.ndarray:
        """(T,) frame times in seconds (read-only)."""
        return _readonly(self._t[: self._len])

    @property
    def robots(self) -> np.ndarray:
        """(T, N, 2) robot positions in metres (read-only)."""
        return _readonly(self._r[: self._len])

    @property
    def headings(self) -> np.ndarray:
        """(T, N) robot headings in radians (read-only)."""
        return _readonly(self._h[: self._len])

    @property
    def objects(self) -> np.ndarray:
        """(T, M, 2) object positions in metres (read-only)."""
        return _readonly(self._o[: self._len])

    def save(self, path: str | Path) -> Path:
        """Writes the trajectory as a compressed ``.npz`` archive (no pickled objects).

        Args:
            path: File to write; numpy appends ``.npz`` when the name lacks it.

        Returns:
            The path actually written.

        Example:
            traj.save("out/trajectory.npz")
        """
        p = Path(path)
        if p.suffix != ".npz":
            p = p.with_name(p.name + ".npz")
        np.savez_compressed(
            p,
            times=self.times,
            robots=self.robots,
            headings=self.headings,
            objects=self.objects,
            robot_ids=np.array(self.robot_ids, dtype=np.int64),
            object_ids=np.array(self.object_ids, dtype=np.int64),
            dt=np.array(self.dt),
        )
        return p

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """Reads a trajectory written by :meth:`save`.

        Args:
            path: The ``.npz`` file.

        Returns:
            The trajectory, equal to the one saved.

        Raises:
            Lan2cbError: The file is missing or is not a trajectory archive.

        Example:
            traj = Trajectory.load("out/trajectory.npz")
        """
        try:
            with np.load(Path(path), allow_pickle=False) as data:
                missing = [f for f in _FIELDS if f not in data.files]
                if missing:
                    raise Lan2cbError(f"{path}: not a trajectory file (missing {missing})")
                arrays = {f: data[f] for f in _FIELDS}
        except (OSError, ValueError) as exc:
            raise Lan2cbError(f"{path}: cannot read trajectory: {exc}") from None
        n = len(arrays["times"])
        traj = cls(
            arrays["robot_ids"].tolist(),
            arrays["object_ids"].tolist(),
            float(arrays["dt"]),
            capacity=max(1, n),
        )
        try:
            traj._t[:n] = arrays["times"]
            traj._r[:n] = arrays["robots"]
            traj._h[:n] = arrays["headings"]
            traj._o[:n] = arrays["objects"]
        except ValueError as exc:
            raise Lan2cbError(f"{path}: inconsistent trajectory arrays: {exc}") from None
        traj._len = n
        return traj

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Trajectory):
            return NotImplemented
        return (
            self.robot_ids == other.robot_ids
            and self.object_ids == other.object_ids
            and self.dt == other.dt
            and all(
                np.array_equal(getattr(self, f), getattr(other, f))
                for f in ("times", "robots", "headings", "objects")
            )
        )

    __hash__ = None  # type: ignore[assignment]
