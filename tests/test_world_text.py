"""Compact world text for large teams (issue 13): short, and every id and position recoverable.

A small parser reads ``describe_world`` back (id ranges, grid / line / circle parameters, listed
positions, summaries) and rebuilds each group's ids and, for regular layouts, positions.
"""

from __future__ import annotations

import hashlib
import math
import random
import re
from pathlib import Path
from typing import Any

import pytest

from lan2cb.idranges import parse_ids
from lan2cb.llm.tokens import count_tokens
from lan2cb.mission import load_mission
from lan2cb.prompts.world import describe_world
from lan2cb.world.model import World

ROOT = Path(__file__).resolve().parents[1]
Point = tuple[float, float]
_NUM = r"-?\d+(?:\.\d+)?"
_PT = rf"\(({_NUM}), ({_NUM})\)"

# --- the parser --------------------------------------------------------------------------------


def _items(text: str) -> dict[int, Point]:
    return {int(i): (float(x), float(y)) for i, x, y in re.findall(rf"(\d+)@{_PT}", text)}


def _layout(ids: list[int], text: str) -> tuple[dict[int, Point | None], tuple | None]:
    """Positions of ``ids`` from one layout phrase (None where only a bounding box is given)."""
    n = len(ids)
    if m := re.fullmatch(
        rf"on a grid of (\d+) columns x (\d+) rows from {_PT} to {_PT}, step \S+ m in x and \S+ m "
        rf"in y, ids (row by row|column by column) from the \S+ corner(?:, the last \w+ has \d+)?",
        text,
    ):
        cols, rows = int(m[1]), int(m[2])
        x0, y0, x1, y1 = (float(m[k]) for k in range(3, 7))
        sx, sy = (x1 - x0) / (cols - 1), (y1 - y0) / (rows - 1)
        by_rows = m[7] == "row by row"
        fast = cols if by_rows else rows
        assert (n - 1) // fast + 1 == (rows if by_rows else cols)
        out: dict[int, Point | None] = {}
        for k, i in enumerate(ids):
            slow_i, fast_i = divmod(k, fast)
            c, r = (fast_i, slow_i) if by_rows else (slow_i, fast_i)
            out[i] = (x0 + c * sx, y0 + r * sy)
        return out, None
    if m := re.fullmatch(rf"on a line from {_PT} to {_PT}, step \S+ m, in id order", text):
        x0, y0, x1, y1 = (float(m[k]) for k in range(1, 5))
        return {
            i: (x0 + k * (x1 - x0) / (n - 1), y0 + k * (y1 - y0) / (n - 1))
            for k, i in enumerate(ids)
        }, None
    if m := re.fullmatch(
        rf"(evenly spaced round a circle|on an arc of the circle) centre {_PT} radius ({_NUM}) m, "
        rf"in id order (counter-clockwise|clockwise) from angle ({_NUM}) deg \(0 = east\) every "
        rf"({_NUM}) deg",
        text,
    ):
        cx, cy, r, a0, da = (float(m[k]) for k in (2, 3, 4, 6, 7))
        if m[1].startswith("evenly"):
            assert da == pytest.approx(360 / n, abs=0.01)
        da = da if m[5] == "counter-clockwise" else -da
        return {
            i: (
                cx + r * math.cos(math.radians(a0 + k * da)),
                cy + r * math.sin(math.radians(a0 + k * da)),
            )
            for k, i in enumerate(ids)
        }, None
    if m := re.fullmatch(
        rf"scattered over x ({_NUM})\.\.({_NUM}), y ({_NUM})\.\.({_NUM}), centroid {_PT}; e\.g\. (.*)",
        text,
    ):
        samples = _items(m[7])
        assert set(samples) <= set(ids) and 1 <= len(samples) <= 6
        return {i: None for i in ids}, tuple(float(m[k]) for k in range(1, 5))
    if text.startswith("at "):
        items = _items(text)
        assert sorted(items) == sorted(ids)
        return dict(items), None
    raise AssertionError(f"unreadable layout phrase: {text!r}")


def parse_world_text(text: str) -> tuple[dict[tuple, dict[int, Point | None]], list[tuple]]:
    """Groups (key -> id -> position or None) and summaries ``(key, ids, bbox)`` from the text."""
    groups: dict[tuple, dict[int, Point | None]] = {}
    boxes: list[tuple] = []
    lines = text.splitlines()
    k = 0
    while k < len(lines):
        line = lines[k]
        k += 1
        rob = re.fullmatch(
            rf"robots ?([\d, -]*) \((\w+), max ({_NUM}) m/s, radius ({_NUM}) m, sensing radius "
            rf"({_NUM}) m\): (.*)",
            line,
        )
        obj = re.fullmatch(r"objects (\w+) (\w+) ?([\d, -]*): (.*)", line)
        if rob:
            key: tuple = ("robots", rob[2], float(rob[3]), float(rob[4]), float(rob[5]))
            ids_text, rest = rob[1], rob[6]
        elif obj:
            key, ids_text, rest = ("objects", obj[1], obj[2]), obj[3], obj[4]
        else:
            continue
        assert key not in groups, f"group {key} described twice"
        if not ids_text:  # a small group, listed in full as before
            groups[key] = dict(_items(rest))
            assert len(groups[key]) == rest.count("@")
            continue
        ids = parse_ids(ids_text)
        assert ids is not None
        found: dict[int, Point | None] = {}
        parts: list[tuple[list[int], str]] = []
        if m := re.fullmatch(r"(\d+) in (\d+) blocks", rest):
            for _ in range(int(m[2])):
                bm = re.fullmatch(r"  ([\d, -]+): (\d+) (.*)", lines[k])
                assert bm, lines[k]
                block_ids = parse_ids(bm[1]) if not bm[1].isdigit() else [int(bm[1])]
                assert block_ids is not None and len(block_ids) == int(bm[2])
                parts.append((block_ids, bm[3]))
                k += 1
        else:
            m = re.fullmatch(r"(\d+) (.*)", rest)
            assert m and int(m[1]) == len(ids)
            parts.append((ids, m[2]))
        for block_ids, phrase in parts:
            pos, box = _layout(block_ids, phrase)
            assert not set(pos) & set(found), "an id in two blocks"
            found.update(pos)
            if box is not None:
                boxes.append((key, block_ids, box))
        assert sorted(found) == sorted(ids)
        groups[key] = found
    return groups, boxes


# --- worlds ------------------------------------------------------------------------------------


def _world(robots: list[dict], objects: list[dict] | None = None, size: float = 100) -> World:
    arena = {"xmin": 0, "xmax": size, "ymin": 0, "ymax": size}
    return World.model_validate({"arena": arena, "robots": robots, "objects": objects or []})


def _rob(i: int, p: Point, **kw: Any) -> dict:
    return {"id": i, "position": p, **kw}


def _check(world: World, max_chars: int) -> str:
    """The text is at most ``max_chars`` long and gives back every group, id and position."""
    text = describe_world(world)
    assert len(text) <= max_chars, (len(text), text)
    groups, boxes = parse_world_text(text)
    want: dict[tuple, dict[int, Point]] = {}
    for r in world.robots:
        key = ("robots", r.kind, r.max_speed, r.radius, r.sensing_radius)
        want.setdefault(key, {})[r.id] = r.position
    for o in world.objects:
        want.setdefault(("objects", o.kind, o.color), {})[o.id] = o.position
    assert set(groups) == set(want)
    for key, members in want.items():
        assert sorted(groups[key]) == sorted(members), key
        for i, p in members.items():
            got = groups[key][i]
            if got is not None:
                assert got == pytest.approx(p, abs=0.01), (key, i, got, p)
    for key, ids, (x0, x1, y0, y1) in boxes:
        for i in ids:
            x, y = want[key][i]
            assert x0 <= x <= x1 and y0 <= y <= y1, (key, i)
    summarised = bool(boxes) or any(k for k in re.findall(r"^(?:robots|objects) \d", text, re.M))
    assert ("exact positions in code: state." in text) == summarised
    return text


def test_grid_of_1000_is_a_few_hundred_tokens() -> None:
    world = _world([_rob(i, (5 + i % 40, 5 + 1.5 * (i // 40))) for i in range(1000)])
    text = _check(world, 500)
    assert "1000 on a grid of 40 columns x 25 rows from (5, 5)" in text
    assert count_tokens(text, "openai/gpt-4.1")[0] < 200


def test_line_of_600() -> None:
    _check(_world([_rob(i, (1 + 0.15 * i, 50)) for i in range(600)]), 400)


def test_circle_of_200() -> None:
    robots = [
        _rob(i, (50 + 30 * math.cos(i * math.pi / 100), 50 + 30 * math.sin(i * math.pi / 100)))
        for i in range(200)
    ]
    assert "evenly spaced round a circle centre (50, 50) radius 30 m" in _check(_world(robots), 450)


def test_two_blocks_of_different_kinds() -> None:
    robots = [_rob(i, (2 + i % 10, 2 + i // 10)) for i in range(300)]
    robots += [_rob(300 + i, (60 + 0.7 * (i // 20), 10 + 0.7 * (i % 20)), kind="unicycle",
                    max_speed=0.5) for i in range(400)]  # fmt: skip
    text = _check(_world(robots), 700)
    assert "robots 300-699 (unicycle, max 0.5 m/s" in text and "column by column" in text


def test_500_random_positions_are_summarised() -> None:
    rng = random.Random(7)
    robots = [_rob(i, (rng.uniform(1, 99), rng.uniform(1, 99))) for i in range(500)]
    text = _check(_world(robots), 600)
    assert "500 scattered over" in text and "state.robot(id).position" in text


def test_mixed_sizes_blocks_and_objects() -> None:
    rng = random.Random(3)
    robots = [_rob(i, (1 + i, 1)) for i in range(5)]  # small: listed as ever
    robots += [_rob(10 + i, (2 + i % 10, 20 + i // 10), radius=0.2) for i in range(100)]
    robots += [_rob(110 + i, (60 + 0.5 * i, 80), radius=0.2) for i in range(50)]
    robots += [
        _rob(200 + i, (rng.uniform(1, 99), rng.uniform(1, 99)), radius=0.2) for i in range(30)
    ]
    robots += [_rob(300 + i, (round(1 + i % 30 / 3, 2), round(90 - i // 30 / 3, 2)), kind="unicycle")
               for i in range(90)]  # fmt: skip
    objects = [{"id": i, "kind": "herdable", "position": (rng.uniform(10, 20), rng.uniform(10, 20))}
               for i in range(300)]  # fmt: skip
    objects += [{"id": 300 + i, "kind": "static", "color": "red",
                 "position": (40 + 2 * (i % 10), 40 + 2 * (i // 10))} for i in range(100)]  # fmt: skip
    text = _check(_world(robots, objects), 2000)
    assert "robots (holonomic, max 1 m/s, radius 0.15 m, sensing radius 0.6 m): 0@(1, 1)" in text
    assert "in 3 blocks" in text and "state.object(id).position" in text


@pytest.mark.parametrize("seed", range(12))
def test_random_compositions_round_trip(seed: int) -> None:
    """Random grids (any corner, rows or columns, partial last row), lines and arcs, one after
    another in one group; ids not in world order; positions rounded to 2 decimals or not."""
    rng = random.Random(seed)
    robots: list[dict] = []
    next_id = 0
    for _ in range(rng.randint(1, 4)):
        n = rng.randint(30, 300)
        x0, y0 = rng.uniform(10, 90), rng.uniform(10, 90)
        shape = rng.choice(["grid", "line", "arc"])
        if shape == "grid":
            m, sx, sy = rng.randint(2, 30), rng.choice([-1, 1]) * rng.uniform(0.4, 2), rng.choice(
                [-1, 1]) * rng.uniform(0.4, 2)  # fmt: skip
            rows = rng.random() < 0.5
            pts = [(x0 + (k % m if rows else k // m) * sx, y0 + (k // m if rows else k % m) * sy)
                   for k in range(n)]  # fmt: skip
        elif shape == "line":
            a, s = rng.uniform(0, 2 * math.pi), rng.uniform(0.4, 1)
            pts = [(x0 + k * s * math.cos(a), y0 + k * s * math.sin(a)) for k in range(n)]
        else:
            # robots at least 0.4 m apart (they are 0.3 m wide): r * |da| >= 0.4
            r, a0 = rng.uniform(max(5, 0.4 * n / (2 * math.pi)), 60), rng.uniform(0, 2 * math.pi)
            da = 2 * math.pi / n if rng.random() < 0.5 else min(rng.uniform(0.4, 1) / r, 6 / n)
            da *= rng.choice([-1, 1])
            pts = [
                (x0 + r * math.cos(a0 + k * da), y0 + r * math.sin(a0 + k * da)) for k in range(n)
            ]
        if rng.random() < 0.5:
            pts = [(round(x, 2), round(y, 2)) for x, y in pts]
        robots += [_rob(next_id + k, p) for k, p in enumerate(pts)]
        next_id += n + rng.choice([0, 0, 5])
    rng.shuffle(robots)
    text = _check(_world(robots, size=200), 1500)
    assert "scattered" not in text, text


# --- the dataset's texts do not change ------------------------------------------------------------

DATASET_TEXT_SHA256 = {  # sha256[:16] of each text, computed with the pre-issue-13 describe_world
    "A01_visit_gather_enclose": "71bb4bdab79f1604",
    "A02_charging_pads_return": "3591f568a45617ed",
    "A03_wall_line_fountain": "02dc3265461f5ec8",
    "A04_two_dozen_plazas": "3e5acb6052584db0",
    "A05_dozen_hexagon_flowerbed": "18d0b15c0c8dc9b3",
    "A06_four_corner_markers": "29df12caadcb418a",
    "A07_shed_pond_ring": "14595386380156e6",
    "A08_door_shelves_triangle": "642eb89d672a2f9c",
    "A09_bins_square_depot": "30ee480b68dfa050",
    "A10_checkpoint_tour_hexagon": "3c125b0d36085547",
    "B01_letter_h_spiral": "1b32a53e3f9fa98c",
    "B02_lawnmower_field": "77696b7524c153c5",
    "B03_star_hold": "392ab756cba13479",
    "B04_dock_approach_sides": "ccd78ea92c97086c",
    "B05_eight_and_square_patrol": "48e68f060e79bbd9",
    "B06_beacon_spirals": "ea4de3dc842d11e6",
    "B07_sine_wave_lanes": "7a764a0cbf6c8d0d",
    "B08_letters_ltv_zigzag": "17e7464ace106e62",
    "B09_heart_beat": "2234c71a7920334e",
    "B10_ring_quarter_turn": "0b2fc5d86d1b6b0e",
    "C01_herd_switch_pen": "af4a9741802a49e0",
    "C02_herd_fold_block_sides": "4c1450a375d63c6e",
    "C03_meadow_sweep_guard": "9af262a185b330e7",
    "C04_shadow_cart_and_ball": "effbc85e3c681ad4",
    "C05_advance_line_minefield": "44b6347e898ffdb3",
    "C06_intruder_escort_tower_ring": "1d04207edacd6ab5",
    "C07_vip_guard_of_honour": "517c2086f00a82ed",
    "C08_two_flocks_two_pens": "d24a61c5f321bf5e",
    "C09_fox_in_hen_yard": "28167f4d7cf7b12a",
    "C10_twenty_sweep_grid_ring": "c032e9be1b0558df",
    "spiral_search": "07ba46afccbded90",
}


def _mission_files() -> list[Path]:
    missions = sorted((ROOT / "data" / "missions").glob("*/mission.yaml"))
    return [*missions, ROOT / "examples" / "packs" / "spiral_search" / "mission.yaml"]


def test_dataset_world_texts_unchanged() -> None:
    """The missions that existed before compact texts keep their texts byte for byte (their
    reference responses and token figures depend on them); later missions are not pinned."""
    files = [f for f in _mission_files() if f.parent.name in DATASET_TEXT_SHA256]
    got = {
        f.parent.name: hashlib.sha256(describe_world(load_mission(f).world).encode()).hexdigest()[
            :16
        ]
        for f in files
    }
    assert got == DATASET_TEXT_SHA256


def test_situation_now_of_a_large_team_is_compact() -> None:
    """The NOW section of replan and later code prompts: a large team by layout, not id by id."""
    from lan2cb.prompts.world import describe_now
    from lan2cb.world import world_from_data

    world = world_from_data(
        {
            "arena": {"xmin": 0, "xmax": 100, "ymin": 0, "ymax": 100},
            "robots": [
                {"id": i, "position": [5.0 + 2 * (i % 25), 5.0 + 2 * (i // 25)]} for i in range(500)
            ],
        }
    )
    state = {
        "time": 3.0,
        "robots": [{"id": r.id, "position": list(r.position)} for r in world.robots],
    }
    text = describe_now(world, state)
    assert len(text) < 400, text
    assert "robots 0-499 now: 500 on a grid of 25 columns x 20 rows from (5, 5)" in text
    assert "state.robot(id).position" in text
    small = {"time": 0.0, "robots": [{"id": 0, "position": [1.0, 2.0]}]}
    assert describe_now(world, small).splitlines()[1] == "robot positions now: 0@(1, 2)"


def test_forbidden_regions_say_so_in_their_line() -> None:
    """A region with ``forbidden: true`` is marked FORBIDDEN on its line (and only such a one)."""
    checked = 0
    for f in _mission_files():
        world = load_mission(f).world
        lines = {
            int(m.group(1)): line
            for line in describe_world(world).splitlines()
            if (m := re.match(r"region (\d+)\b", line))
        }
        for r in world.regions:
            assert ("FORBIDDEN" in lines[r.id]) == r.forbidden, (f.parent.name, lines[r.id])
            checked += r.forbidden
    assert checked > 0
