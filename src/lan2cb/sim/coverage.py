"""Coverage of regions: which square cells of each region some robot has sensed so far.

Each region is rasterised once (with shapely) into square cells of side ``world.coverage_cell``:
the cells of a lattice whose centres lie inside the region geometry (boundary included). A region
too small to hold any cell centre gets its centroid as its single cell. A cell is *seen* at a tick
when its centre is within ``sensing_radius`` of a robot; seen flags only ever go from False to
True.

All regions normally share one lattice over their joint bounding box (one seen flag per lattice
cell, so overlapping regions share cells); when that box would be huge, each region gets its own.
Per tick and per lattice, only robots near the lattice are considered, and for each of them the
cells of a precomputed square stencil around it: a handful of numpy operations, no shapely. A
robot standing where it was at the last update is skipped (it would mark the same cells), and
fractions are cached until a cell may have changed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely

from ..errors import UnknownIdError
from ..world.model import Region

MAX_SHARED_CELLS = 4_000_000
"""Largest shared lattice (cells); beyond it every region is rasterised on its own lattice."""

_FEW = 16
"""Up to this many robots are handled one by one: only those that moved, and each only when the
lattice window of its stencil still holds an unseen cell."""


@dataclass
class _Lattice:
    """Square cells of side ``cell`` from (x0, y0); ``seen`` has one extra dump slot at the end,
    and ``grid`` is the (nx, ny) view of the others. Cells of no region are flagged seen from the
    start (nothing reads them), so a window of ``grid`` that is all True has nothing to mark."""

    x0: float
    y0: float
    nx: int
    ny: int
    cell: float
    seen: np.ndarray = field(init=False)
    grid: np.ndarray = field(init=False)
    xc: np.ndarray = field(init=False)
    yc: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.seen = np.zeros(self.nx * self.ny + 1, dtype=bool)
        self.grid = self.seen[:-1].reshape(self.nx, self.ny)
        # Cell centres along each axis, computed as in CoverageTracker._mark.
        self.xc = (np.arange(self.nx) + 0.5) * self.cell + self.x0
        self.yc = (np.arange(self.ny) + 0.5) * self.cell + self.y0

    @property
    def box(self) -> tuple[float, float, float, float]:
        return (self.x0, self.x0 + self.nx * self.cell, self.y0, self.y0 + self.ny * self.cell)


@dataclass
class _Cells:
    """One region's cells: indices into its lattice's ``seen`` (or into the point flags)."""

    lattice: int  # -1: a single centroid cell, ``flat`` indexes the point flags
    flat: np.ndarray
    centres: np.ndarray


def _lattice_for(bounds: Sequence[tuple[float, float, float, float]], cell: float) -> _Lattice:
    xmin = min(b[0] for b in bounds)
    ymin = min(b[1] for b in bounds)
    nx = max(1, math.ceil((max(b[2] for b in bounds) - xmin) / cell - 1e-9))
    ny = max(1, math.ceil((max(b[3] for b in bounds) - ymin) / cell - 1e-9))
    return _Lattice(xmin, ymin, nx, ny, cell)


def _rasterise(region: Region, lat: _Lattice) -> tuple[np.ndarray, np.ndarray]:
    """Flat lattice indices (K,) and centres (K, 2) of the cells whose centres are in ``region``."""
    c = lat.cell
    xmin, ymin, xmax, ymax = region.bounds
    i0, i1 = max(0, math.floor((xmin - lat.x0) / c)), min(lat.nx, math.ceil((xmax - lat.x0) / c))
    j0, j1 = max(0, math.floor((ymin - lat.y0) / c)), min(lat.ny, math.ceil((ymax - lat.y0) / c))
    i, j = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1), indexing="ij")
    i, j = i.ravel(), j.ravel()
    cx, cy = lat.x0 + (i + 0.5) * c, lat.y0 + (j + 0.5) * c
    inside = shapely.intersects_xy(region.geometry, cx, cy)
    return i[inside] * lat.ny + j[inside], np.column_stack((cx[inside], cy[inside]))


class CoverageTracker:
    """Accumulates, per region, the fraction of its cells that robots have sensed.

    Args:
        regions: The regions to track (usually ``world.regions``).
        cell: Side of a square coverage cell in metres (``world.coverage_cell``).
        sensing_radii: (N,) sensing radius of each robot in metres (row order of positions).

    Example:
        tracker = CoverageTracker(world.regions, world.coverage_cell, np.full(4, 0.6))
    """

    def __init__(self, regions: Sequence[Region], cell: float, sensing_radii: np.ndarray) -> None:
        self.cell = c = float(cell)
        self.region_ids = [r.id for r in regions]
        self._index = {rid: i for i, rid in enumerate(self.region_ids)}
        s = np.asarray(sensing_radii, dtype=np.float64).reshape(-1)
        self._s = s
        self._s2 = s * s
        k = math.ceil(float(s.max(initial=0.0)) / c) + 1
        self._offsets = np.arange(-k, k + 1)

        self._lattices: list[_Lattice] = []
        if regions:
            shared = _lattice_for([r.bounds for r in regions], c)
            if shared.nx * shared.ny <= MAX_SHARED_CELLS:
                self._lattices = [shared]
            else:
                self._lattices = [_lattice_for([r.bounds], c) for r in regions]
        self._cells: list[_Cells] = []
        points: list[tuple[float, float]] = []
        for n, region in enumerate(regions):
            li = 0 if len(self._lattices) == 1 else n
            flat, centres = _rasterise(region, self._lattices[li])
            if not len(flat):  # too small for any cell centre: its centroid is the one cell
                centres = np.asarray([region.centroid], dtype=np.float64)
                flat, li = np.array([len(points)]), -1
                points.append(region.centroid)
            self._cells.append(_Cells(li, flat, centres))
        self._points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        self._point_seen = np.zeros(len(points), dtype=bool)
        # Per region and robot: the region's bounding box grown by the robot's sensing radius.
        b = np.array([r.bounds for r in regions], dtype=np.float64).reshape(-1, 4)
        sc = s[:, None]
        self._box = (b[:, 0] - sc, b[:, 2] + sc, b[:, 1] - sc, b[:, 3] + sc)  # each (N, R)
        self._region_lattice = np.array([c.lattice for c in self._cells], dtype=int)
        for li, lat in enumerate(self._lattices):
            lat.seen[:] = True
            for cells in self._cells:
                if cells.lattice == li:
                    lat.seen[cells.flat] = False
        self._last: np.ndarray | None = None  # robot positions of the previous update
        self._last_pts: list[list[float]] | None = None  # the same, few robots
        self._clear: list[list[tuple[int, int] | None]] = [[None] * len(s) for _ in self._lattices]
        self._fractions: dict[int, float] | None = None  # cache, dropped when a cell may change

    def update(self, robots: np.ndarray) -> None:
        """Marks every cell within a robot's sensing radius as seen.

        Args:
            robots: (N, 2) robot positions in metres.

        Example:
            tracker.update(sim.robot_positions)
        """
        if not self._cells:
            return
        robots = np.array(robots, dtype=np.float64)  # a copy, kept for the next update
        if len(robots) <= _FEW and robots.shape == (len(self._s), 2):
            self._update_few(robots, robots.tolist())
            return
        last, self._last = self._last, robots
        s2, box = self._s2, self._box
        if last is not None and last.shape == robots.shape:
            # A robot where it was at the last update would mark the same cells again: skip it.
            moved = np.flatnonzero((robots[:, 0] != last[:, 0]) | (robots[:, 1] != last[:, 1]))
            if not len(moved):
                return
            if len(moved) < len(robots):
                robots, s2, box = robots[moved], s2[moved], tuple(b[moved] for b in box)
        px, py = robots[:, 0, None], robots[:, 1, None]
        bx0, bx1, by0, by1 = box
        near = (px >= bx0) & (px <= bx1) & (py >= by0) & (py <= by1)  # (n, R)
        for li, lat in enumerate(self._lattices):
            m = (near if len(self._lattices) == 1 else near[:, self._region_lattice == li]).any(1)
            if m.all():
                self._mark(lat, robots, s2)
            elif m.any():
                self._mark(lat, robots[m], s2[m])
        self._mark_points(robots, s2)

    def _update_few(self, robots: np.ndarray, pts: list[list[float]]) -> None:
        """:meth:`update` for a few robots (``pts``: ``robots.tolist()``, both left unchanged
        afterwards): in plain Python, only the robots that moved since the last update and whose
        stencil window on a lattice still holds an unseen cell."""
        if not self._cells:
            return
        last, self._last_pts = self._last_pts, pts
        if pts == last:
            return
        rows = [r for r, p in enumerate(pts) if last is None or p != last[r]]
        if not rows:
            return
        for li, lat in enumerate(self._lattices):
            for r in rows:
                self._mark_one(li, lat, r, *pts[r])
        if len(self._points):
            self._mark_points(robots[rows], self._s2[rows])

    def _mark_one(self, li: int, lat: _Lattice, r: int, x: float, y: float) -> None:
        """:meth:`_mark` for robot ``r`` at (x, y) m on lattice ``li``, on the window of its
        stencil and only when that window holds an unseen cell (``_clear`` remembers the last
        stencil centre cell whose window was all seen)."""
        if not (math.isfinite(x) and math.isfinite(y)):
            return  # such a robot is near no region
        inv, k = 1.0 / lat.cell, len(self._offsets) // 2
        i, j = math.floor((x - lat.x0) * inv), math.floor((y - lat.y0) * inv)
        clear = self._clear[li]
        if clear[r] == (i, j):
            return
        i0, i1, j0, j1 = max(i - k, 0), max(i + k + 1, 0), max(j - k, 0), max(j + k + 1, 0)
        win = lat.grid[i0:i1, j0:j1]
        if np.count_nonzero(win) == win.size:  # also when off the lattice
            clear[r] = (i, j)
            return
        self._fractions = None
        dx = lat.xc[i0:i1] - x
        dy = lat.yc[j0:j1] - y
        win |= dy * dy <= (float(self._s2[r]) - dx * dx)[:, None]

    def _mark_points(self, robots: np.ndarray, s2: np.ndarray) -> None:
        if len(self._points):
            px, py = robots[:, 0, None], robots[:, 1, None]
            d2 = (px - self._points[:, 0]) ** 2 + (py - self._points[:, 1]) ** 2
            self._point_seen |= (d2 <= s2[:, None]).any(axis=0)
            self._fractions = None

    def _mark(self, lat: _Lattice, pts: np.ndarray, s2: np.ndarray) -> None:
        self._fractions = None
        c, off = lat.cell, self._offsets
        x, y = pts[:, 0, None], pts[:, 1, None]
        i = np.floor((x - lat.x0) * (1.0 / c)).astype(np.intp) + off  # (n, 2k+1)
        j = np.floor((y - lat.y0) * (1.0 / c)).astype(np.intp) + off
        dx2 = ((i + 0.5) * c + lat.x0 - x) ** 2
        dy2 = ((j + 0.5) * c + lat.y0 - y) ** 2
        dx2[(i < 0) | (i >= lat.nx)] = np.inf  # cells off the lattice are never "within"
        dy2[(j < 0) | (j >= lat.ny)] = np.inf
        np.subtract(s2[:, None], dx2, out=dx2)  # room left for dy^2 in each stencil column
        ok = dy2[:, None, :] <= dx2[:, :, None]
        flat = (i * lat.ny)[:, :, None] + j[:, None, :]
        lat.seen[flat[ok]] = True

    def _region(self, region_id: int) -> _Cells:
        try:
            return self._cells[self._index[region_id]]
        except KeyError:
            raise UnknownIdError(
                f"no region with id {region_id} (regions: {self.region_ids})"
            ) from None

    def _seen(self, cells: _Cells) -> np.ndarray:
        flags = self._point_seen if cells.lattice < 0 else self._lattices[cells.lattice].seen
        return flags[cells.flat]

    def fraction(self, region_id: int) -> float:
        """Fraction of the region's cells seen so far.

        Args:
            region_id: Id of a tracked region.

        Returns:
            Coverage between 0.0 and 1.0 (dimensionless).

        Example:
            done = tracker.fraction(2) >= 0.95
        """
        self._region(region_id)  # UnknownIdError
        return self._all_fractions()[region_id]

    def _all_fractions(self) -> dict[int, float]:
        """Coverage per region id, cached until a cell may have changed."""
        if self._fractions is None:
            self._fractions = {
                rid: int(np.count_nonzero(self._seen(cells))) / len(cells.flat)
                for rid, cells in zip(self.region_ids, self._cells, strict=True)
            }
        return self._fractions

    def fractions(self) -> dict[int, float]:
        """Coverage of every tracked region.

        Returns:
            Mapping region id -> fraction of its cells seen so far (0.0 to 1.0).

        Example:
            worst = min(tracker.fractions().values())
        """
        return dict(self._all_fractions())

    def cells(self, region_id: int) -> np.ndarray:
        """Centres of the region's coverage cells.

        Args:
            region_id: Id of a tracked region.

        Returns:
            (K, 2) cell centres in metres (a copy).

        Example:
            centres = tracker.cells(2)
        """
        return self._region(region_id).centres.copy()

    def seen(self, region_id: int) -> np.ndarray:
        """Which of the region's cells have been seen, in the order of :meth:`cells`.

        Args:
            region_id: Id of a tracked region.

        Returns:
            (K,) bool flags (a copy).

        Example:
            unseen = tracker.cells(2)[~tracker.seen(2)]
        """
        return self._seen(self._region(region_id))
