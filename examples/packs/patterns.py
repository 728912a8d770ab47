"""Coverage and drawing patterns: spirals, lawnmower strips, zigzags, stroke-font letters.

Every function returns plain data: points are (x, y) tuples in metres, a path is a list of points in
driving order. Drive a path with lib.commands.follow_path, or route it around obstacles first with
lib.motion.PathPlanner(...).path_through. Bad arguments raise ValueError.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

PACK_NAME = "patterns"
__version__ = "1.0"

__all__ = [
    "lawnmower",
    "lawnmower_strips",
    "letter_strokes",
    "spiral",
    "text_points",
    "text_size",
    "zigzag",
]

Point = tuple[float, float]

MAX_POINTS = 10_000
"""The most points one pattern may have (``lib.commands.follow_path`` takes at most 10,000)."""
_MAX_DTHETA = math.pi / 8
"""A spiral's largest angular step, radians (keeps the inner loops round)."""
LETTER_WIDTH = 0.6
"""A character's width, as a fraction of its height."""
LETTER_GAP = 0.4
"""Default space between characters, as a fraction of the height."""

# The stroke font: each character is a list of strokes (polylines) on a unit cell, x and y in
# [0, 1]; x is scaled by LETTER_WIDTH * height, y by height. Strokes are drawn in the given order.
# fmt: off
_O = [(0.25, 0.0), (0.0, 0.25), (0.0, 0.75), (0.25, 1.0), (0.75, 1.0), (1.0, 0.75), (1.0, 0.25),
      (0.75, 0.0), (0.25, 0.0)]
_P = [(0.0, 0.0), (0.0, 1.0), (0.75, 1.0), (1.0, 0.875), (1.0, 0.625), (0.75, 0.5), (0.0, 0.5)]
_FONT: dict[str, list[list[tuple[float, float]]]] = {
    "A": [[(0.0, 0.0), (0.5, 1.0), (1.0, 0.0)], [(0.25, 0.5), (0.75, 0.5)]],
    "B": [_P, [(0.75, 0.5), (1.0, 0.375), (1.0, 0.125), (0.75, 0.0), (0.0, 0.0)]],
    "C": [[(1.0, 0.875), (0.75, 1.0), (0.25, 1.0), (0.0, 0.75), (0.0, 0.25), (0.25, 0.0),
           (0.75, 0.0), (1.0, 0.125)]],
    "D": [[(0.0, 0.0), (0.0, 1.0), (0.6, 1.0), (1.0, 0.7), (1.0, 0.3), (0.6, 0.0), (0.0, 0.0)]],
    "E": [[(1.0, 1.0), (0.0, 1.0), (0.0, 0.0), (1.0, 0.0)], [(0.0, 0.5), (0.75, 0.5)]],
    "F": [[(1.0, 1.0), (0.0, 1.0), (0.0, 0.0)], [(0.0, 0.5), (0.75, 0.5)]],
    "G": [[(1.0, 0.875), (0.75, 1.0), (0.25, 1.0), (0.0, 0.75), (0.0, 0.25), (0.25, 0.0),
           (0.75, 0.0), (1.0, 0.25), (1.0, 0.5), (0.5, 0.5)]],
    "H": [[(0.0, 0.0), (0.0, 1.0)], [(1.0, 0.0), (1.0, 1.0)], [(0.0, 0.5), (1.0, 0.5)]],
    "I": [[(0.5, 0.0), (0.5, 1.0)], [(0.25, 1.0), (0.75, 1.0)], [(0.25, 0.0), (0.75, 0.0)]],
    "J": [[(1.0, 1.0), (1.0, 0.25), (0.75, 0.0), (0.25, 0.0), (0.0, 0.25)]],
    "K": [[(0.0, 0.0), (0.0, 1.0)], [(1.0, 1.0), (0.0, 0.5), (1.0, 0.0)]],
    "L": [[(0.0, 1.0), (0.0, 0.0), (1.0, 0.0)]],
    "M": [[(0.0, 0.0), (0.0, 1.0), (0.5, 0.5), (1.0, 1.0), (1.0, 0.0)]],
    "N": [[(0.0, 0.0), (0.0, 1.0), (1.0, 0.0), (1.0, 1.0)]],
    "O": [_O],
    "P": [_P],
    "Q": [_O, [(0.6, 0.3), (1.0, 0.0)]],
    "R": [_P, [(0.5, 0.5), (1.0, 0.0)]],
    "S": [[(1.0, 0.875), (0.75, 1.0), (0.25, 1.0), (0.0, 0.875), (0.0, 0.625), (0.25, 0.5),
           (0.75, 0.5), (1.0, 0.375), (1.0, 0.125), (0.75, 0.0), (0.25, 0.0), (0.0, 0.125)]],
    "T": [[(0.0, 1.0), (1.0, 1.0)], [(0.5, 1.0), (0.5, 0.0)]],
    "U": [[(0.0, 1.0), (0.0, 0.25), (0.25, 0.0), (0.75, 0.0), (1.0, 0.25), (1.0, 1.0)]],
    "V": [[(0.0, 1.0), (0.5, 0.0), (1.0, 1.0)]],
    "W": [[(0.0, 1.0), (0.25, 0.0), (0.5, 0.5), (0.75, 0.0), (1.0, 1.0)]],
    "X": [[(0.0, 0.0), (1.0, 1.0)], [(0.0, 1.0), (1.0, 0.0)]],
    "Y": [[(0.0, 1.0), (0.5, 0.5), (1.0, 1.0)], [(0.5, 0.5), (0.5, 0.0)]],
    "Z": [[(0.0, 1.0), (1.0, 1.0), (0.0, 0.0), (1.0, 0.0)]],
    "0": [_O, [(0.125, 0.125), (0.875, 0.875)]],
    "1": [[(0.25, 0.75), (0.5, 1.0), (0.5, 0.0)], [(0.25, 0.0), (0.75, 0.0)]],
    "2": [[(0.0, 0.75), (0.25, 1.0), (0.75, 1.0), (1.0, 0.75), (1.0, 0.5), (0.0, 0.0),
           (1.0, 0.0)]],
    "3": [[(0.0, 0.875), (0.25, 1.0), (0.75, 1.0), (1.0, 0.875), (1.0, 0.625), (0.75, 0.5),
           (0.25, 0.5)],
          [(0.75, 0.5), (1.0, 0.375), (1.0, 0.125), (0.75, 0.0), (0.25, 0.0), (0.0, 0.125)]],
    "4": [[(0.75, 0.0), (0.75, 1.0), (0.0, 0.25), (1.0, 0.25)]],
    "5": [[(1.0, 1.0), (0.0, 1.0), (0.0, 0.5), (0.75, 0.5), (1.0, 0.375), (1.0, 0.125),
           (0.75, 0.0), (0.0, 0.0)]],
    "6": [[(1.0, 1.0), (0.25, 1.0), (0.0, 0.75), (0.0, 0.25), (0.25, 0.0), (0.75, 0.0),
           (1.0, 0.25), (1.0, 0.375), (0.75, 0.5), (0.0, 0.5)]],
    "7": [[(0.0, 1.0), (1.0, 1.0), (0.25, 0.0)]],
    "8": [[(0.25, 0.5), (0.0, 0.625), (0.0, 0.875), (0.25, 1.0), (0.75, 1.0), (1.0, 0.875),
           (1.0, 0.625), (0.75, 0.5), (0.25, 0.5), (0.0, 0.375), (0.0, 0.125), (0.25, 0.0),
           (0.75, 0.0), (1.0, 0.125), (1.0, 0.375), (0.75, 0.5)]],
    "9": [[(1.0, 0.5), (0.25, 0.5), (0.0, 0.625), (0.0, 0.875), (0.25, 1.0), (0.75, 1.0),
           (1.0, 0.75), (1.0, 0.25), (0.75, 0.0), (0.0, 0.0)]],
    "-": [[(0.2, 0.5), (0.8, 0.5)]],
    " ": [],
}
# fmt: on
CHARACTERS = "".join(sorted(_FONT))
"""Every character the stroke font draws (letters are upper-cased first)."""


# --- argument checks ---------------------------------------------------------------------------


def _number(value: object, what: str) -> float:
    """``value`` as a finite float, else ValueError naming ``what``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{what} must be a number, got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise ValueError(f"{what} must be finite, got {value!r}")
    return out


def _positive(value: object, what: str) -> float:
    out = _number(value, what)
    if out <= 0:
        raise ValueError(f"{what} must be > 0, got {value!r}")
    return out


def _count(value: object, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"{what} must be a whole number >= 1, got {value!r}")
    return value


def _point(value: object, what: str) -> Point:
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != 2:
        raise ValueError(f"{what} must be one (x, y) point in metres, got {value!r}")
    return (_number(value[0], f"{what}[0]"), _number(value[1], f"{what}[1]"))


def _bounds(value: object) -> tuple[float, float, float, float]:
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != 4:
        raise ValueError(
            f"bounds must be (xmin, ymin, xmax, ymax) in metres (e.g. state.region(0).bounds), "
            f"got {value!r}"
        )
    xmin, ymin, xmax, ymax = (_number(v, f"bounds[{i}]") for i, v in enumerate(value))
    if xmax <= xmin or ymax <= ymin:
        raise ValueError(
            f"bounds must be (xmin, ymin, xmax, ymax) with xmin < xmax and ymin < ymax, "
            f"got {value!r}"
        )
    return xmin, ymin, xmax, ymax


def _text(value: object) -> str:
    if not isinstance(value, str) or not value:
        raise ValueError(f"text must be a non-empty string, got {value!r}")
    unknown = sorted({c for c in value.upper() if c not in _FONT})
    if unknown:
        raise ValueError(
            f"the stroke font has no {', '.join(repr(c) for c in unknown)} "
            f"(it draws A-Z, 0-9, '-' and spaces)"
        )
    return value.upper()


def _too_many(n: int, what: str) -> None:
    if n > MAX_POINTS:
        raise ValueError(f"{what} would have {n} points, more than {MAX_POINTS}")


# --- spirals -----------------------------------------------------------------------------------


def spiral(
    center: Sequence[float],
    spacing: float,
    turns: float | None = None,
    radius: float | None = None,
    step: float = 0.25,
    phase: float = 0.0,
    clockwise: bool = False,
    inward: bool = False,
) -> list[Point]:
    """Waypoints of an Archimedean spiral around ``center``, its loops ``spacing`` apart.

    Outward (default) it starts on ``center`` heading towards ``phase`` and ends ``spacing * turns``
    from the centre in the direction ``phase`` (0 = due east); the distance to the centre grows by
    ``spacing`` every full turn. Give ``turns`` or ``radius``, not both.

    Args:
        center: the spiral's centre, (x, y) in metres.
        spacing: distance between neighbouring loops, metres (> 0).
        turns: number of full turns (> 0).
        radius: outer radius instead of turns, metres (> 0): turns = radius / spacing.
        step: largest distance between consecutive waypoints along the spiral, metres (> 0).
        phase: direction of the start (and of the outer end), radians (0 = +x).
        clockwise: turn clockwise (default counter-clockwise, seen from above).
        inward: reverse the path: start at the outer end, finish on the centre.

    Returns:
        The waypoints in driving order, (x, y) in metres; outward the first is the centre and the last
        is the outer end (reversed with inward).

    Example:
        path = lib.patterns.spiral((10, 10), 1.0, turns=3)  # ends at (13, 10)
    """
    cx, cy = _point(center, "center")
    spacing = _positive(spacing, "spacing")
    step = _positive(step, "step")
    phase = _number(phase, "phase")
    if (turns is None) == (radius is None):
        raise ValueError("give the spiral's size as turns or as radius (exactly one of them)")
    total_turns = (
        _positive(turns, "turns") if turns is not None else _positive(radius, "radius") / spacing
    )
    total = 2 * math.pi * total_turns
    b = spacing / (2 * math.pi)  # r = b * theta
    sign = -1.0 if clockwise else 1.0
    thetas = [0.0]
    while thetas[-1] < total:
        t = thetas[-1]
        d = min(step / (b * math.sqrt(1 + t * t)), _MAX_DTHETA)
        d = min(d, step / (b * math.sqrt(1 + (t + d) ** 2)))  # the arc's length <= step
        thetas.append(t + d)
        _too_many(len(thetas), "the spiral (raise step or lower turns)")
    thetas[-1] = total
    points = [
        (cx + b * t * math.cos(phase + sign * t), cy + b * t * math.sin(phase + sign * t))
        for t in thetas
    ]
    return points[::-1] if inward else points


# --- lawnmower coverage ------------------------------------------------------------------------


def _lanes(
    bounds: tuple[float, float, float, float], spacing: float, angle: float
) -> list[list[Point]]:
    """The parallel lanes covering ``bounds``: each [first end, last end] (or one point when the
    lane is too short), running along ``angle``, ordered from the lane on the right of that
    direction to the one on its left."""
    xmin, ymin, xmax, ymax = bounds
    cx, cy = (xmin + xmax) / 2, (ymin + ymax) / 2
    dx, dy = math.cos(angle), math.sin(angle)
    nx, ny = -dy, dx
    corners = [(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)]
    vs = [(x - cx) * nx + (y - cy) * ny for x, y in corners]
    vmin, vmax = min(vs), max(vs)
    n = max(1, math.ceil((vmax - vmin) / spacing - 1e-9))
    pitch = (vmax - vmin) / n
    _too_many(2 * n, "the lawnmower path (raise spacing)")
    lanes = []
    for k in range(n):
        v = vmin + pitch * (k + 0.5)
        ox, oy = cx + v * nx, cy + v * ny  # the lane's point nearest the centre
        lo, hi = -math.inf, math.inf
        for o, d, a, z in ((ox, dx, xmin, xmax), (oy, dy, ymin, ymax)):
            if abs(d) < 1e-12:
                continue  # parallel to this pair of sides: inside by construction
            u0, u1 = sorted(((a - o) / d, (z - o) / d))
            lo, hi = max(lo, u0), min(hi, u1)
        inset = pitch / 2
        if hi - lo > 2 * inset + 1e-9:
            lo, hi = lo + inset, hi - inset
            lanes.append([(ox + lo * dx, oy + lo * dy), (ox + hi * dx, oy + hi * dy)])
        else:
            mid = (lo + hi) / 2
            lanes.append([(ox + mid * dx, oy + mid * dy)])
    return lanes


def _boustrophedon(lanes: list[list[Point]]) -> list[Point]:
    path: list[Point] = []
    for i, lane in enumerate(lanes):
        path += lane if i % 2 == 0 else lane[::-1]
    return [(float(x), float(y)) for x, y in path]


def lawnmower(bounds: Sequence[float], spacing: float, angle: float = 0.0) -> list[Point]:
    """A boustrophedon (lawnmower) path covering a rectangle with parallel lanes.

    The lanes are at most ``spacing`` apart (evenly spread: the outer ones half a lane pitch inside
    the rectangle) and end half a pitch inside its edges: along the sides (angle 0 or pi/2) a robot
    seeing ``spacing / 2`` to either side covers it all. The first lane is the one on the right of
    the lanes' direction, driven along it, the next one back, and so on (angle 0: the southernmost
    lane eastwards, then westwards, northwards).

    Args:
        bounds: the rectangle (xmin, ymin, xmax, ymax) in metres, e.g. state.region(0).bounds.
        spacing: largest distance between neighbouring lanes, metres (> 0).
        angle: direction of the lanes, radians (0 = east-west lanes, pi/2 = north-south).

    Returns:
        The path in driving order, (x, y) in metres: both ends of every lane.

    Example:
        path = lib.patterns.lawnmower(state.region(0).bounds, 0.5)
    """
    box = _bounds(bounds)
    spacing = _positive(spacing, "spacing")
    return _boustrophedon(_lanes(box, spacing, _number(angle, "angle")))


def lawnmower_strips(
    bounds: Sequence[float], spacing: float, n_robots: int, angle: float = 0.0
) -> list[list[Point]]:
    """The lawnmower lanes of a rectangle split into ``n_robots`` contiguous bands, one path each.

    The lanes are those of lawnmower; band k holds consecutive lanes, the bands' lane
    counts differ by at most one (the larger bands first), and every band's path starts with its
    first lane in the lanes' direction and alternates from there.

    Args:
        bounds: the rectangle (xmin, ymin, xmax, ymax) in metres, e.g. state.region(0).bounds.
        spacing: largest distance between neighbouring lanes, metres (> 0).
        n_robots: number of bands (>= 1, at most the number of lanes).
        angle: direction of the lanes, radians (0 = east-west lanes, pi/2 = north-south).

    Returns:
        n_robots paths, (x, y) in metres; with angle 0 the first path is the southernmost band.

    Example:
        paths = lib.patterns.lawnmower_strips(state.region(0).bounds, 0.5, 3)  # paths[0]: south
    """
    box = _bounds(bounds)
    spacing = _positive(spacing, "spacing")
    n = _count(n_robots, "n_robots")
    lanes = _lanes(box, spacing, _number(angle, "angle"))
    if n > len(lanes):
        raise ValueError(
            f"the rectangle has only {len(lanes)} lanes {spacing} m apart, fewer than "
            f"n_robots={n}: use a smaller spacing"
        )
    size, extra = divmod(len(lanes), n)
    paths, start = [], 0
    for k in range(n):
        end = start + size + (1 if k < extra else 0)
        paths.append(_boustrophedon(lanes[start:end]))
        start = end
    return paths


# --- zigzags -----------------------------------------------------------------------------------


def zigzag(
    start: Sequence[float], end: Sequence[float], width: float, period: float
) -> list[Point]:
    """A zigzag (triangle wave) from ``start`` to ``end``, ``width`` wide across the straight line.

    The path leaves ``start``, touches alternately the left and the right edge of a band ``width``
    wide centred on the line (the first peak on the left of the travel direction) and ends on
    ``end``. The period is adjusted so that a whole number of half-periods fits the line.

    Args:
        start: first point, (x, y) in metres.
        end: last point, (x, y) in metres (not equal to start).
        width: peak-to-peak width of the zigzag, metres (> 0).
        period: length along the line of one full zig and zag, metres (> 0).

    Returns:
        The path in driving order, (x, y) in metres: start, every peak, end.

    Example:
        path = lib.patterns.zigzag((2, 5), (12, 5), width=1.0, period=2.0)
    """
    sx, sy = _point(start, "start")
    ex, ey = _point(end, "end")
    width = _positive(width, "width")
    period = _positive(period, "period")
    length = math.hypot(ex - sx, ey - sy)
    if length < 1e-9:
        raise ValueError("start and end must be different points")
    halves = max(1, round(2 * length / period))
    _too_many(halves + 2, "the zigzag (raise period)")
    ux, uy = (ex - sx) / length, (ey - sy) / length
    nx, ny = -uy, ux
    points = [(sx, sy)]
    for k in range(halves):
        f = (k + 0.5) / halves
        side = width / 2 if k % 2 == 0 else -width / 2
        points.append((sx + f * (ex - sx) + side * nx, sy + f * (ey - sy) + side * ny))
    points.append((ex, ey))
    return points


# --- stroke-font letters -----------------------------------------------------------------------


def _gap(gap: float | None, height: float) -> float:
    if gap is None:
        return LETTER_GAP * height
    out = _number(gap, "gap")
    if out < 0:
        raise ValueError(f"gap must be >= 0, got {gap!r}")
    return out


def text_size(text: str, height: float, gap: float | None = None) -> tuple[float, float]:
    """The width and height of ``text`` drawn by letter_strokes, to centre it somewhere.

    Args:
        text: the characters (A-Z, 0-9, '-' and spaces; lower case is drawn upper case).
        height: character height, metres (> 0).
        gap: space between characters, metres (None = 0.4 * height).

    Returns:
        (width, height) in metres.

    Example:
        w, h = lib.patterns.text_size("LAB", 2.0)  # origin = (cx - w / 2, cy - h / 2) centres it
    """
    chars = _text(text)
    height = _positive(height, "height")
    gap = _gap(gap, height)
    return (len(chars) * LETTER_WIDTH * height + (len(chars) - 1) * gap, height)


def letter_strokes(
    text: str, origin: Sequence[float], height: float, gap: float | None = None
) -> list[list[list[Point]]]:
    """The strokes of ``text`` in a small stroke font, placed from ``origin`` along +x.

    Each character is 0.6 * height wide; characters follow each other ``gap`` apart.

    Args:
        text: the characters (A-Z, 0-9, '-' and spaces; lower case is drawn upper case).
        origin: the bottom-left corner of the first character, (x, y) in metres.
        height: character height, metres (> 0).
        gap: space between characters, metres (None = 0.4 * height).

    Returns:
        One entry per character: its strokes, each a polyline (list of (x, y) points in metres);
        a space has no strokes.

    Example:
        strokes = lib.patterns.letter_strokes("LAB", (4, 3), 2.0)  # strokes[0][0]: the L's line
    """
    chars = _text(text)
    ox, oy = _point(origin, "origin")
    height = _positive(height, "height")
    gap = _gap(gap, height)
    width = LETTER_WIDTH * height
    out = []
    for i, char in enumerate(chars):
        left = ox + i * (width + gap)
        out.append(
            [[(left + x * width, oy + y * height) for x, y in stroke] for stroke in _FONT[char]]
        )
    return out


def text_points(
    text: str, origin: Sequence[float], height: float, count: int, gap: float | None = None
) -> list[Point]:
    """``count`` points spread evenly along the strokes of ``text`` (robots spelling a word).

    The strokes of letter_strokes are measured end to end (without the jumps between
    strokes) and cut into ``count`` equal pieces; each point is the middle of one piece, so
    neighbouring points on a stroke are total length / count apart. Points on different strokes
    that meet (a letter's joints) may be closer: allow for it in the spacing.

    Args:
        text: the characters (A-Z, 0-9, '-' and spaces; lower case is drawn upper case).
        origin: the bottom-left corner of the first character, (x, y) in metres.
        height: character height, metres (> 0).
        count: number of points (>= 1), e.g. the number of robots.
        gap: space between characters, metres (None = 0.4 * height).

    Returns:
        count (x, y) points in metres, in writing order.

    Example:
        goals = lib.patterns.text_points("LAB", (4, 3), 2.0, count=12)
    """
    count = _count(count, "count")
    _too_many(count, "text_points")
    segments = [
        (a, b)
        for char in letter_strokes(text, origin, height, gap)
        for stroke in char
        for a, b in itertools.pairwise(stroke)
        if a != b
    ]
    if not segments:
        raise ValueError(f"text {text!r} has no strokes to put points on (only spaces?)")
    lengths = [math.dist(a, b) for a, b in segments]
    total = sum(lengths)
    points: list[Point] = []
    k, walked = 0, 0.0  # the segment and the length of the segments before it
    for i in range(count):
        s = (i + 0.5) * total / count
        while k < len(segments) - 1 and walked + lengths[k] < s:
            walked += lengths[k]
            k += 1
        (ax, ay), (bx, by) = segments[k]
        f = min(1.0, max(0.0, (s - walked) / lengths[k]))
        points.append((ax + f * (bx - ax), ay + f * (by - ay)))
    return points
