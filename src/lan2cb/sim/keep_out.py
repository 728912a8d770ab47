"""Forbidden regions as herdable agents see them: how close each agent is and which way is out.

The herd model (:mod:`.herding`) uses this when ``world.herding.avoid_forbidden`` is on: an agent
within ``forbidden_radius`` of a forbidden region is pushed away from the region's nearest
boundary point and may not move into it. Circles are exact (not the 64-gon); polygons use their
edges. Points are complex numbers x + iy, as in :mod:`.herding`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from ..world.model import Region

_EPS = 1e-12
_ON_EDGE = 1e-9
"""A point this close to a polygon's edge (metres) is pushed along the edge's outward normal."""


@dataclass(frozen=True)
class _Shape:
    """One forbidden region: a circle (``centre``, ``radius``) or a polygon (``a``, ``b`` edges)."""

    bounds: tuple[float, float, float, float]
    centre: complex = 0j
    radius: float = 0.0
    a: np.ndarray | None = None
    b: np.ndarray | None = None
    geometry: BaseGeometry | None = None


def _shape(region: Region) -> _Shape:
    if region.circle is not None:
        (cx, cy), r = region.circle.center, region.circle.radius
        return _Shape(region.bounds, centre=complex(cx, cy), radius=float(r))
    assert region.polygon is not None
    ring = np.asarray(region.geometry.exterior.coords)[:-1]  # counter-clockwise
    pts = ring[:, 0] + 1j * ring[:, 1]
    return _Shape(region.bounds, a=pts, b=np.roll(pts, -1), geometry=region.geometry)


class KeepOut:
    """The forbidden regions of a world, for the herd.

    Args:
        regions: The forbidden regions (``world.forbidden_regions``).

    Example:
        keep_out = KeepOut(world.forbidden_regions)
        for idx, out in keep_out.near(z, 0.5): ...
    """

    def __init__(self, regions: Sequence[Region]) -> None:
        self._shapes = [_shape(r) for r in regions]

    def __bool__(self) -> bool:
        return bool(self._shapes)

    def _candidates(self, z: np.ndarray, s: _Shape, margin: float) -> np.ndarray:
        """Indices of the points within ``margin`` of the shape's bounding box."""
        x0, y0, x1, y1 = s.bounds
        x, y = z.real, z.imag
        return np.flatnonzero(
            (x >= x0 - margin) & (x <= x1 + margin) & (y >= y0 - margin) & (y <= y1 + margin)
        )

    def _out(self, p: np.ndarray, s: _Shape) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance (negative inside, metres) and unit outward direction of points ``p``."""
        if s.a is None:
            v = p - s.centre
            r = np.abs(v)
            return r - s.radius, np.where(r > _EPS, v / np.where(r > _EPS, r, 1.0), 0j)
        assert s.b is not None and s.geometry is not None
        ab = s.b - s.a  # (E,)
        ap = p[:, None] - s.a[None, :]  # (K, E)
        den = np.maximum(np.abs(ab) ** 2, _EPS)
        t = np.clip((ap * np.conj(ab)).real / den, 0.0, 1.0)
        diff = ap - t * ab  # point minus its nearest point on each edge
        d = np.abs(diff)
        k = np.argmin(d, axis=1)
        rows = np.arange(len(p))
        dist, v = d[rows, k], diff[rows, k]
        inside = shapely.intersects_xy(s.geometry, p.real, p.imag)
        on_edge = dist <= _ON_EDGE
        # Off the edge: away from the nearest edge point; on it: the edge's outward normal.
        unit = np.where(on_edge, 0j, v / np.where(on_edge, 1.0, dist))
        unit = np.where(inside & ~on_edge, -unit, unit)
        if on_edge.any():
            e = ab[k[on_edge]]
            unit[on_edge] = -1j * e / np.maximum(np.abs(e), _EPS)
        return np.where(inside, -dist, dist), unit

    def near(self, z: np.ndarray, margin: float) -> list[tuple[np.ndarray, np.ndarray]]:
        """For each region with points closer than ``margin`` (or inside): their indices and the
        unit vectors pointing out of the region (away from its nearest boundary point).

        Args:
            z: (M,) complex points (metres).
            margin: Distance from the region's edge (metres).

        Returns:
            A list of (indices (K,), outward unit vectors (K,) complex); empty when no point is near.
        """
        found = []
        for s in self._shapes:
            idx = self._candidates(z, s, margin)
            if not len(idx):
                continue
            dist, out = self._out(z[idx], s)
            keep = dist < margin
            if keep.any():
                found.append((idx[keep], out[keep]))
        return found

    def inside(self, z: np.ndarray) -> np.ndarray:
        """(M,) True for the points inside (or on the edge of) some forbidden region."""
        hit = np.zeros(len(z), dtype=bool)
        for s in self._shapes:
            idx = self._candidates(z, s, 0.0)
            if len(idx):
                dist, _ = self._out(z[idx], s)
                hit[idx[dist <= 0.0]] = True
        return hit
