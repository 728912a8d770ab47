"""The example behavior pack ``examples/packs/patterns.py`` in plain Python (no sandbox): the
geometry of its patterns, its input checks and its plain-data results."""

from __future__ import annotations

import importlib.util
import itertools
import json
import math
import sys
from pathlib import Path
from types import ModuleType

import pytest

PACK_FILE = Path(__file__).resolve().parents[1] / "examples" / "packs" / "patterns.py"


def _load() -> ModuleType:
    spec = importlib.util.spec_from_file_location("patterns_pack_under_test", PACK_FILE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


P = _load()


def _plain_floats(value: object) -> bool:
    """True if ``value`` is nested lists/tuples of floats only."""
    if isinstance(value, (list, tuple)):
        return all(_plain_floats(v) for v in value)
    return type(value) is float


def _as_lists(value: object) -> object:
    return [_as_lists(v) for v in value] if isinstance(value, (list, tuple)) else value


def _angle_turned(points: list[tuple[float, float]], centre: tuple[float, float]) -> list[float]:
    """Unwrapped angle of each point around ``centre`` (radians, from the first off-centre one)."""
    out: list[float] = []
    for x, y in points:
        a = math.atan2(y - centre[1], x - centre[0])
        if out:
            while a - out[-1] > math.pi:
                a -= 2 * math.pi
            while a - out[-1] < -math.pi:
                a += 2 * math.pi
        out.append(a)
    return out


# --- the module ---------------------------------------------------------------------------------


def test_module_metadata() -> None:
    assert P.PACK_NAME == "patterns"
    assert P.__version__ == "1.0"
    assert (P.__doc__ or "").splitlines()[0].startswith("Coverage and drawing patterns")
    for name in P.__all__:
        fn = getattr(P, name)
        doc = fn.__doc__ or ""
        assert callable(fn)
        for section in ("Args:", "Returns:", "Example:"):
            assert section in doc, (name, section)
        assert f"lib.patterns.{name}(" in doc, name


def test_docstrings_pass_the_pack_check() -> None:
    packs = pytest.importorskip("lan2cb.behaviors.packs")
    doccheck = pytest.importorskip("lan2cb.behaviors.doccheck")
    pack = packs.load_pack(str(PACK_FILE))
    assert pack.name == "patterns"
    assert doccheck.pack_problems(pack) == []


# --- spiral -------------------------------------------------------------------------------------


def test_spiral_radius_grows_by_spacing_per_turn() -> None:
    centre = (10.0, 10.0)
    path = P.spiral(centre, 0.5, turns=3)
    assert path[0] == pytest.approx(centre)
    assert path[-1] == pytest.approx((11.5, 10.0))  # 1.5 m due east
    turned = _angle_turned(path[1:], centre)
    start = turned[0] - math.hypot(path[1][0] - 10, path[1][1] - 10) / 0.5 * 2 * math.pi
    for (x, y), a in zip(path[1:], turned, strict=True):
        r = math.hypot(x - centre[0], y - centre[1])
        assert r == pytest.approx(0.5 * (a - start) / (2 * math.pi), abs=1e-9)
    assert (turned[-1] - start) / (2 * math.pi) == pytest.approx(3.0)
    assert all(b >= a for a, b in itertools.pairwise(turned))  # counter-clockwise


def test_spiral_step_radius_and_options() -> None:
    path = P.spiral((0, 0), 1.0, radius=2.5, step=0.2)
    assert math.hypot(*path[-1]) == pytest.approx(2.5)
    assert max(math.dist(a, b) for a, b in itertools.pairwise(path)) <= 0.2 + 1e-9
    cw = P.spiral((0, 0), 1.0, turns=2, clockwise=True)
    assert _angle_turned(cw[1:], (0, 0))[-1] < _angle_turned(cw[1:], (0, 0))[0]
    inward = P.spiral((0, 0), 1.0, turns=2, inward=True)
    assert inward == P.spiral((0, 0), 1.0, turns=2)[::-1]
    north = P.spiral((0, 0), 1.0, turns=1, phase=math.pi / 2)
    assert north[-1] == pytest.approx((0.0, 1.0), abs=1e-9)


# --- lawnmower ----------------------------------------------------------------------------------


def _lanes_of(path: list[tuple[float, float]]) -> list[tuple[tuple[float, float], ...]]:
    return [tuple(path[i : i + 2]) for i in range(0, len(path), 2)]


def test_lawnmower_covers_the_rectangle() -> None:
    path = P.lawnmower((4, 2, 12, 8), 0.5)
    lanes = _lanes_of(path)
    assert len(lanes) == 12
    ys = [a[1] for a, _ in lanes]
    assert ys == pytest.approx([2.25 + 0.5 * k for k in range(12)])
    for k, (a, b) in enumerate(lanes):
        assert a[1] == b[1]
        xs = (a[0], b[0]) if k % 2 == 0 else (b[0], a[0])  # eastwards, then westwards
        assert xs == pytest.approx((4.25, 11.75))
    # every point of the rectangle is within spacing / 2 (across) of a lane
    for y in [2 + 0.1 * i for i in range(61)]:
        assert min(abs(y - ly) for ly in ys) <= 0.25 + 1e-9


def test_lawnmower_uneven_height_and_angle() -> None:
    ys = [a[1] for a, _ in _lanes_of(P.lawnmower((0, 0, 10, 3.2), 1.0))]
    gaps = [b - a for a, b in itertools.pairwise(ys)]
    assert len(ys) == 4 and max(gaps) <= 1.0 and gaps == pytest.approx([0.8] * 3)
    assert ys[0] == pytest.approx(0.4) and ys[-1] == pytest.approx(2.8)
    north_south = P.lawnmower((0, 0, 4, 10), 1.0, angle=math.pi / 2)
    first, second = north_south[0], north_south[1]
    assert first[0] == pytest.approx(second[0]) and second[1] > first[1]  # a lane going north
    diagonal = P.lawnmower((0, 0, 4, 4), 0.5, angle=math.pi / 4)
    assert all(-1e-9 <= c <= 4 + 1e-9 for p in diagonal for c in p)


def test_lawnmower_strips_are_contiguous_and_balanced() -> None:
    whole = _lanes_of(P.lawnmower((0, 0, 10, 7), 1.0))
    paths = P.lawnmower_strips((0, 0, 10, 7), 1.0, 3)
    assert len(paths) == 3
    sizes = [len(p) // 2 for p in paths]
    assert sizes == [3, 2, 2] and sum(sizes) == len(whole)
    lane_ys = [[a[1] for a in _lanes_of(p) for a in a[:1]] for p in paths]
    flat = [y for ys in lane_ys for y in ys]
    assert flat == sorted(flat) == pytest.approx([a[1] for a, _ in whole])
    for p in paths:
        assert p[0][0] < p[1][0]  # every band starts eastwards
    assert P.lawnmower_strips((4, 2, 12, 8), 0.5, 1) == [P.lawnmower((4, 2, 12, 8), 0.5)]


# --- zigzag -------------------------------------------------------------------------------------


def test_zigzag_shape() -> None:
    path = P.zigzag((2, 5), (12, 5), width=1.0, period=2.0)
    assert path[0] == (2.0, 5.0) and path[-1] == (12.0, 5.0)
    peaks = path[1:-1]
    assert len(peaks) == 10
    assert [y for _, y in peaks] == pytest.approx([5.5, 4.5] * 5)  # first peak on the left
    assert [x for x, _ in peaks] == pytest.approx([2.5 + k for k in range(10)])
    diagonal = P.zigzag((0, 0), (3, 4), width=2.0, period=1.7)
    for x, y in diagonal[1:-1]:
        assert abs(4 * x - 3 * y) / 5 == pytest.approx(1.0)  # 1 m off the line


# --- letters ------------------------------------------------------------------------------------


def test_font_has_letters_and_digits_within_height() -> None:
    chars = [chr(c) for c in range(ord("A"), ord("Z") + 1)] + [str(d) for d in range(10)]
    strokes = P.letter_strokes("".join(chars), (1.0, 2.0), 3.0)
    assert len(strokes) == len(chars)
    width = 0.6 * 3.0
    for i, char in enumerate(strokes):
        assert 1 <= len(char) <= 4, chars[i]
        left = 1.0 + i * (width + 1.2)
        for stroke in char:
            assert len(stroke) >= 2
            for x, y in stroke:
                assert 2.0 - 1e-9 <= y <= 5.0 + 1e-9
                assert left - 1e-9 <= x <= left + width + 1e-9
    assert P.letter_strokes("ab", (0, 0), 1) == P.letter_strokes("AB", (0, 0), 1)
    assert P.letter_strokes("A B", (0, 0), 1)[1] == []
    assert P.text_size("LAB", 2.0) == pytest.approx((3 * 1.2 + 2 * 0.8, 2.0))


def test_text_points_count_and_spacing() -> None:
    points = P.text_points("LAB", (4, 3), 2.0, count=12)
    assert len(points) == 12
    strokes = [s for char in P.letter_strokes("LAB", (4, 3), 2.0) for s in char]
    segments = [(a, b) for s in strokes for a, b in itertools.pairwise(s)]
    total = sum(math.dist(a, b) for a, b in segments)

    def on_strokes(p: tuple[float, float]) -> bool:
        for (ax, ay), (bx, by) in segments:
            cross = (bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax)
            inside = min(ax, bx) - 1e-9 <= p[0] <= max(ax, bx) + 1e-9
            inside = inside and min(ay, by) - 1e-9 <= p[1] <= max(ay, by) + 1e-9
            if inside and abs(cross) / math.dist((ax, ay), (bx, by)) < 1e-9:
                return True
        return False

    assert all(on_strokes(p) for p in points)
    # the L is one polyline: its points are spaced exactly total / count along it
    piece = total / 12
    assert math.dist(points[0], (4.0, 5.0)) == pytest.approx(piece / 2)  # the top of the L
    first_leg = [p for p in points if p[0] == pytest.approx(4.0)]  # the L's upright
    gaps = [abs(a[1] - b[1]) for a, b in itertools.pairwise(first_leg)]
    assert gaps and gaps == pytest.approx([piece] * len(gaps))
    assert P.text_points("I", (0, 0), 1.0, count=1)[0][0] == pytest.approx(0.3)


# --- bad input and plain data -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: P.spiral((0, 0), 0.5), "turns or as radius"),
        (lambda: P.spiral((0, 0), 0.5, turns=2, radius=1), "turns or as radius"),
        (lambda: P.spiral((0, 0), -1, turns=2), "spacing must be > 0"),
        (lambda: P.spiral((0, 0), 0.5, turns=0), "turns must be > 0"),
        (lambda: P.spiral((0,), 0.5, turns=1), "center must be one (x, y) point"),
        (lambda: P.spiral((0, float("nan")), 0.5, turns=1), "must be finite"),
        (lambda: P.spiral((0, 0), 0.5, turns=1, step="big"), "step must be a number"),
        (lambda: P.spiral((0, 0), 0.001, turns=2000), "more than 10000"),
        (lambda: P.lawnmower((4, 2, 3, 8), 0.5), "xmin < xmax"),
        (lambda: P.lawnmower((4, 2, 12), 0.5), "bounds must be (xmin, ymin, xmax, ymax)"),
        (lambda: P.lawnmower((0, 0, 1, 1), 0), "spacing must be > 0"),
        (lambda: P.lawnmower_strips((0, 0, 4, 2), 1.0, 3), "fewer than n_robots=3"),
        (lambda: P.lawnmower_strips((0, 0, 4, 2), 1.0, 0), "n_robots must be a whole number"),
        (lambda: P.lawnmower_strips((0, 0, 4, 2), 1.0, True), "n_robots must be a whole number"),
        (lambda: P.zigzag((1, 1), (1, 1), 1, 1), "different points"),
        (lambda: P.zigzag((0, 0), (5, 0), 0, 1), "width must be > 0"),
        (lambda: P.letter_strokes("LA?", (0, 0), 1), "no '?'"),
        (lambda: P.letter_strokes("", (0, 0), 1), "non-empty string"),
        (lambda: P.letter_strokes("AB", (0, 0), -2), "height must be > 0"),
        (lambda: P.letter_strokes("AB", (0, 0), 1, gap=-1), "gap must be >= 0"),
        (lambda: P.text_points("   ", (0, 0), 1, 3), "no strokes"),
        (lambda: P.text_points("LAB", (0, 0), 1, 0), "count must be a whole number"),
        (lambda: P.text_points("LAB", (0, 0), 1, 2.5), "count must be a whole number"),
    ],
)
def test_bad_input_raises_value_error(call: object, message: str) -> None:
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        call()  # type: ignore[operator]


def test_results_are_plain_json_data() -> None:
    results = [
        P.spiral((10, 10), 1, turns=3),
        P.lawnmower((0, 0, 4, 3), 0.5, angle=0.3),
        P.lawnmower_strips((0, 0, 4, 3), 0.5, 2),
        P.zigzag((0, 0), (4, 1), 0.6, 1.0),
        P.letter_strokes("LAB 42", (1, 1), 1.5),
        P.text_points("LAB", (1, 1), 1.5, 9),
        P.text_size("LAB", 2),
    ]
    for result in results:
        assert _plain_floats(result)
        text = json.dumps(result, allow_nan=False)
        assert json.loads(text) == json.loads(json.dumps(_as_lists(result)))
    # integer inputs still come back as floats
    assert _plain_floats(P.spiral((1, 2), 1, turns=1))
    assert _plain_floats(P.letter_strokes("H", (1, 2), 1))
