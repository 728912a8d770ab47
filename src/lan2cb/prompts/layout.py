"""Layout detection for compact world text: ids with positions as grids, lines, circles or a summary.

A team of a thousand robots listed as ``id@(x, y)`` costs thousands of tokens in every prompt.
Most large teams stand in a regular layout, so :func:`describe_layout` splits a group of members
(in id order) into regular blocks (a grid filled row by row or column by column, an evenly spaced
line, evenly spaced points on a circle or an arc) and says each block in one phrase; whatever is
left is listed when short, else summarised (bounding box, centroid, a few samples).

Every phrase is checked before it is used: the positions it stands for, computed from the numbers
*as printed*, are each within :data:`TOL` of the real ones (more decimals are printed if needed).

Example:
    blocks = describe_layout([(i, (5.0 + i % 40, 5.0 + 1.5 * (i // 40))) for i in range(1000)])
    # -> [Block(ids=[0, ..., 999], text="on a grid of 40 columns x 25 rows from (5, 5) to (44, 41),
    #      step 1 m in x and 1.5 m in y, ids row by row from the south-west corner", exact=True)]
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["LIST_MAX", "TOL", "Block", "describe_layout", "fmt", "listing", "pt", "summary"]

Point = tuple[float, float]
Member = tuple[int, Point]

TOL = 0.01
"""Largest error (metres, per coordinate) of a position computed from a printed layout phrase."""
LIST_MAX = 24
"""Groups (and leftover parts of groups) of at most this many members are listed in full."""
MIN_BLOCK = 4
"""Fewest members a regular block may have."""
MAX_BLOCKS = 6
"""Most parts a group is split into; a group needing more is summarised as a whole."""
SAMPLES = 6
"""Members shown as examples in the summary of an irregular group."""
_DETECT = 1.5 * TOL
_DECIMALS = (2, 3, 4)


@dataclass(frozen=True)
class Block:
    """Part of a group: its member ids (in id order) and a phrase saying where they are.

    ``exact`` is False for a summary (bounding box and samples) that does not give every position.
    """

    ids: list[int]
    text: str
    exact: bool = True


def fmt(v: float, decimals: int = 2) -> str:
    """A number with at most ``decimals`` decimals, trailing zeros dropped (``1.50`` -> ``1.5``)."""
    s = f"{v:.{decimals}f}".rstrip("0").rstrip(".")
    return "0" if s == "-0" else s


def pt(p: Point, decimals: int = 2) -> str:
    """A point as ``(x, y)``."""
    return f"({fmt(p[0], decimals)}, {fmt(p[1], decimals)})"


def listing(members: Sequence[Member]) -> str:
    """Members as ``id@(x, y), ...`` (the full form used for small groups)."""
    return ", ".join(f"{i}@{pt(p)}" for i, p in members)


def _close(a: Point, b: Point, tol: float = _DETECT) -> bool:
    return abs(a[0] - b[0]) <= tol and abs(a[1] - b[1]) <= tol


def _r(v: float, d: int) -> float:
    return float(fmt(v, d))


def _fits(pos: Sequence[Point], model: Iterable[Point]) -> bool:
    """True if every position is within :data:`TOL` of the one the model gives for it."""
    return all(_close(p, q, TOL) for p, q in zip(pos, model, strict=True))


# --- detectors: each takes positions (id order) and a start index, and returns (end, phrase) ---


def _run(pos: Sequence[Point], i: int) -> int:
    """End (exclusive) of the longest run from ``i`` with a constant, non-zero step (the step is
    re-estimated from the run so far, so positions rounded to a few decimals still qualify)."""
    if i + 1 >= len(pos):
        return len(pos)
    x0, y0 = pos[i]
    if math.hypot(pos[i + 1][0] - x0, pos[i + 1][1] - y0) < 1e-6:
        return i + 1
    j = i + 2
    while j < len(pos):
        n = j - 1 - i
        dx, dy = (pos[j - 1][0] - x0) / n, (pos[j - 1][1] - y0) / n
        if not _close(pos[j], (x0 + (j - i) * dx, y0 + (j - i) * dy)):
            break
        j += 1
    return j


def _line(pos: Sequence[Point], i: int) -> tuple[int, str] | None:
    j = _run(pos, i)
    n = j - i
    if n < 2:
        return None
    a, b = pos[i], pos[j - 1]
    for d in _DECIMALS:
        ax, ay, bx, by = _r(a[0], d), _r(a[1], d), _r(b[0], d), _r(b[1], d)
        line = [(ax + k * (bx - ax) / (n - 1), ay + k * (by - ay) / (n - 1)) for k in range(n)]
        if _fits(pos[i:j], line):
            step = math.hypot(b[0] - a[0], b[1] - a[1]) / (n - 1)
            return j, f"on a line from {pt(a, d)} to {pt(b, d)}, step {fmt(step, 4)} m, in id order"
    return None


def _grid(pos: Sequence[Point], i: int) -> tuple[int, str] | None:
    j1 = _run(pos, i)
    m = j1 - i
    if m < 2 or j1 >= len(pos):
        return None
    d1 = ((pos[j1 - 1][0] - pos[i][0]) / (m - 1), (pos[j1 - 1][1] - pos[i][1]) / (m - 1))
    d2 = (pos[j1][0] - pos[i][0], pos[j1][1] - pos[i][1])
    by_rows = abs(d1[1]) <= _DETECT and abs(d2[0]) <= _DETECT and abs(d2[1]) > _DETECT
    by_cols = abs(d1[0]) <= _DETECT and abs(d2[1]) <= _DETECT and abs(d2[0]) > _DETECT
    if not (by_rows or by_cols):
        return None
    k = j1
    while k < len(pos):
        r, c = divmod(k - i, m)
        if not _close(
            pos[k], (pos[i][0] + c * d1[0] + r * d2[0], pos[i][1] + c * d1[1] + r * d2[1])
        ):
            break
        if c == 0:
            d2 = ((pos[k][0] - pos[i][0]) / r, (pos[k][1] - pos[i][1]) / r)
        k += 1
    n = k - i
    if n // m < 2:
        return None
    slow = -(-n // m)
    cols, rows = (m, slow) if by_rows else (slow, m)
    a = pos[i]
    far = (a[0] + (cols - 1) * (d1[0] + d2[0]), a[1] + (rows - 1) * (d1[1] + d2[1]))
    corner = (
        ("south" if d1[1] + d2[1] > 0 else "north")
        + "-"
        + ("west" if d1[0] + d2[0] > 0 else "east")
    )
    order = "row by row" if by_rows else "column by column"
    rest = n % m
    partial = f", the last {'row' if by_rows else 'column'} has {rest}" if rest else ""
    for d in _DECIMALS:
        ax, ay, fx, fy = _r(a[0], d), _r(a[1], d), _r(far[0], d), _r(far[1], d)
        sx, sy = (fx - ax) / (cols - 1), (fy - ay) / (rows - 1)
        cells = [divmod(j, m) for j in range(n)]  # (slow, fast) index of each member
        if by_rows:
            grid = [(ax + f * sx, ay + s * sy) for s, f in cells]
        else:
            grid = [(ax + s * sx, ay + f * sy) for s, f in cells]
        if _fits(pos[i:k], grid):
            return k, (
                f"on a grid of {cols} columns x {rows} rows from {pt(a, d)} to {pt(far, d)}, "
                f"step {fmt(abs(d1[0] + d2[0]), 4)} m in x and {fmt(abs(d1[1] + d2[1]), 4)} m in y, "
                f"ids {order} from the {corner} corner{partial}"
            )
    return None


def _circumcircle(a: Point, b: Point, c: Point) -> tuple[Point, float] | None:
    d = 2 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]))
    if abs(d) < 1e-9:
        return None
    sa, sb, sc = a[0] ** 2 + a[1] ** 2, b[0] ** 2 + b[1] ** 2, c[0] ** 2 + c[1] ** 2
    ux = (sa * (b[1] - c[1]) + sb * (c[1] - a[1]) + sc * (a[1] - b[1])) / d
    uy = (sa * (c[0] - b[0]) + sb * (a[0] - c[0]) + sc * (b[0] - a[0])) / d
    return (ux, uy), math.hypot(a[0] - ux, a[1] - uy)


def _fit_centre(pts: Sequence[Point]) -> Point:
    """Least-squares centre of the circle through ``pts`` (Kasa fit, about their mean)."""
    xy = np.asarray(pts, dtype=float)
    mean = xy.mean(axis=0)
    u = xy - mean
    a = np.column_stack([2 * u, np.ones(len(u))])
    sol = np.linalg.lstsq(a, (u**2).sum(axis=1), rcond=None)[0]
    return (float(sol[0] + mean[0]), float(sol[1] + mean[1]))


def _turned(pos: Sequence[Point], i: int, j: int, c: Point, guess: float) -> float:
    """Signed angle (radians) from point ``i`` to point ``j`` round ``c``, taking the number of
    whole turns from ``guess`` (the angle expected)."""
    raw = math.atan2(pos[j][1] - c[1], pos[j][0] - c[0]) - math.atan2(
        pos[i][1] - c[1], pos[i][0] - c[0]
    )
    return guess + (raw - guess + math.pi) % (2 * math.pi) - math.pi


def _arc(pos: Sequence[Point], i: int) -> tuple[int, str] | None:
    """The longest arc from ``i`` found from a first circle through points 1, 4 or 16 apart (a
    wide first estimate copes with positions rounded to centimetres on a large circle)."""
    found = [f for s in (1, 4, 16) if (f := _arc_from(pos, i, s)) is not None]
    return max(found, key=lambda f: f[0], default=None)


def _arc_from(pos: Sequence[Point], i: int, s: int) -> tuple[int, str] | None:
    if i + 2 * s >= len(pos) or i + 3 >= len(pos):
        return None
    circle = _circumcircle(pos[i], pos[i + s], pos[i + 2 * s])
    if circle is None or circle[1] > 1e4:
        return None
    step = _turned(pos, i, i + s, circle[0], 0.0) / s
    k = i + 1
    while k < len(pos) and (k - i) * abs(step) < 2 * math.pi - abs(step) / 2:
        if k - 1 > i + 2 * s:
            nxt = _circumcircle(pos[i], pos[(i + k) // 2], pos[k - 1])  # refit on the arc so far
            if nxt is None or nxt[1] > 1e4:
                break
            circle = nxt
            step = _turned(pos, i, k - 1, circle[0], step * (k - 1 - i)) / (k - 1 - i)
        (cx, cy), rad = circle
        t = math.atan2(pos[i][1] - cy, pos[i][0] - cx) + (k - i) * step
        if not _close(pos[k], (cx + rad * math.cos(t), cy + rad * math.sin(t))):
            break
        k += 1
    if k - i < 3:
        return None
    n = k - i
    cx, cy = _fit_centre(pos[i:k]) if n > 3 else circle[0]
    angles = [math.atan2(pos[i][1] - cy, pos[i][0] - cx)]
    for j in range(i + 1, k):
        angles.append(_turned(pos, i, j, (cx, cy), step * (j - i)) + angles[0])
    rad = sum(math.hypot(p[0] - cx, p[1] - cy) for p in pos[i:k]) / n
    mean_j, mean_a = (n - 1) / 2, sum(angles) / n
    step = sum((j - mean_j) * (a - mean_a) for j, a in enumerate(angles)) / sum(
        (j - mean_j) ** 2 for j in range(n)
    )
    full = abs(n * abs(step) - 2 * math.pi) < abs(step) / 100
    if full:
        step = math.copysign(2 * math.pi / n, step)
    t0 = mean_a - step * mean_j
    turn = "counter-clockwise" if step > 0 else "clockwise"
    deg0, degs = math.degrees(t0) % 360, math.degrees(abs(step))
    for d in _DECIMALS:
        rx, ry, rr = _r(cx, d), _r(cy, d), _r(rad, d)
        a0, da = math.radians(_r(deg0, d)), math.copysign(math.radians(_r(degs, d)), step)
        arc = [(rx + rr * math.cos(a0 + j * da), ry + rr * math.sin(a0 + j * da)) for j in range(n)]
        if _fits(pos[i:k], arc):
            where = "evenly spaced round a circle" if full else "on an arc of the circle"
            return k, (
                f"{where} centre {pt((cx, cy), d)} radius {fmt(rad, d)} m, in id order {turn} "
                f"from angle {fmt(deg0, d)} deg (0 = east) every {fmt(degs, d)} deg"
            )
    return None


def summary(members: Sequence[Member]) -> str:
    """Bounding box (rounded outwards), centroid and a few evenly chosen samples of ``members``."""
    xs = [p[0] for _, p in members]
    ys = [p[1] for _, p in members]

    def lo(v: float) -> str:
        return fmt(math.floor(v * 100 + 1e-9) / 100)

    def hi(v: float) -> str:
        return fmt(math.ceil(v * 100 - 1e-9) / 100)

    n = len(members)
    picks = sorted({round(k * (n - 1) / (SAMPLES - 1)) for k in range(SAMPLES)}) if n > 1 else [0]
    return (
        f"scattered over x {lo(min(xs))}..{hi(max(xs))}, y {lo(min(ys))}..{hi(max(ys))}, "
        f"centroid {pt((sum(xs) / n, sum(ys) / n))}; e.g. {listing([members[k] for k in picks])}"
    )


def describe_layout(members: Sequence[Member]) -> list[Block]:
    """Where the members of one group are, as a few blocks (regular layouts, leftovers).

    Args:
        members: ``(id, (x, y))`` pairs; they are taken in id order.

    Returns:
        One block for a group in a single regular layout; several (at most :data:`MAX_BLOCKS`)
        when the group splits into regular parts, leftovers last (listed when at most
        :data:`LIST_MAX`, else summarised); one summary block (``exact=False``) otherwise.
    """
    ms = sorted(members, key=lambda m: m[0])
    pos = [p for _, p in ms]
    blocks: list[Block] = []
    loose: list[Member] = []
    i = 0
    while i < len(ms):
        found = [f for f in (_grid(pos, i), _line(pos, i), _arc(pos, i)) if f is not None]
        best = max(found, key=lambda f: f[0], default=None)
        if best is not None and best[0] - i >= MIN_BLOCK:
            blocks.append(Block([m[0] for m in ms[i : best[0]]], best[1]))
            i = best[0]
        else:
            loose.append(ms[i])
            i += 1
    covered = len(ms) - len(loose)
    if len(blocks) + bool(loose) > MAX_BLOCKS or (len(loose) > LIST_MAX and covered < len(loose)):
        return [Block([m[0] for m in ms], summary(ms), exact=False)]
    if loose:
        ids = [m[0] for m in loose]
        if len(loose) <= LIST_MAX:
            blocks.append(Block(ids, "at " + listing(loose)))
        else:
            blocks.append(Block(ids, summary(loose), exact=False))
    return blocks
