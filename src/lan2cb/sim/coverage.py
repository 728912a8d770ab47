"""Coverage of regions: which square cells of each region some robot has sensed so far.

Each region is rasterised once (with shapely) into square cells of side ``world.coverage_cell``:
the cells of a lattice whose centres lie inside the region geometry (boundary included). A region
too small to hold any cell centre gets its centroid as its single cell. A cell is *seen* at a tick
when its centre is within ``sensing_radius`` of a robot; seen flags only ever go from False to
True.

All regions normally share one lattice over their joint bounding box (one seen flag per lattice
cell, so overlapping regions share cells); when that box would be huge, each region gets its own.
Per tick and per lattice, only robots near the lattice are considered, and for each of them the
cells of a precomputed square stencil around it: a handful of numpy operations, no shapely.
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


@dataclass
class _Lattice:
    """Square cells of side ``cell`` from (x0, y0); ``seen`` has one extra dump slot at the end."""

    x0: float
    y0: float
    nx: int
    ny: int
    cell: float
    seen: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.seen = np.zeros(self.nx * self.ny + 1, dtype=bool)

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

    def update(self, robots: np.ndarray) -> None:
        """Marks every cell within a robot's sensing radius as seen.

        Args:
            robots: (N, 2) robot positions in metres.

        Example:
            tracker.update(sim.robot_positions)
        """
        if not self._cells:
            return
        px, py = robots[:, 0, None], robots[:, 1, None]
        bx0, bx1, by0, by1 = self._box
        near = (px >= bx0) & (px <= bx1) & (py >= by0) & (py <= by1)  # (N, R)
        if len(self._lattices) == 1:
            self._mark_near(self._lattices[0], robots, near.any(axis=1))
        else:
            for li, lat in enumerate(self._lattices):
                self._mark_near(lat, robots, near[:, self._region_lattice == li].any(axis=1))
        if len(self._points):
            d2 = (px - self._points[:, 0]) ** 2 + (py - self._points[:, 1]) ** 2
            self._point_seen |= (d2 <= self._s2[:, None]).any(axis=0)

    def _mark_near(self, lat: _Lattice, robots: np.ndarray, near: np.ndarray) -> None:
        if near.all():
            self._mark(lat, robots, self._s2)
        elif near.any():
            self._mark(lat, robots[near], self._s2[near])

    def _mark(self, lat: _Lattice, pts: np.ndarray, s2: np.ndarray) -> None:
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
        cells = self._region(region_id)
        return int(np.count_nonzero(self._seen(cells))) / len(cells.flat)

    def fractions(self) -> dict[int, float]:
        """Coverage of every tracked region.

        Returns:
            Mapping region id -> fraction of its cells seen so far (0.0 to 1.0).

        Example:
            worst = min(tracker.fractions().values())
        """
        return {rid: self.fraction(rid) for rid in self.region_ids}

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
