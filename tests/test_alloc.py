"""Goal allocation: crossing-free min-sum assignments, by-id mapping, CAPT, input errors."""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import asdict

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment
from scipy.spatial.distance import cdist

from lan2cb.behaviors.alloc import Assignment, by_id, capt, crossings, min_conflict
from lan2cb.errors import AllocationError


def _instances(seed: int, count: int, lo: int = 5, hi: int = 30, size: float = 10.0):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n = int(rng.integers(lo, hi + 1))
        starts = [tuple(p) for p in rng.uniform(0, size, (n, 2)).tolist()]
        goals = [list(p) for p in rng.uniform(0, size, (n, 2)).tolist()]
        yield starts, goals


def _cost(starts, goals, assignment, power: float = 1.0) -> float:
    return sum(math.dist(starts[i], goals[j]) ** power for i, j in enumerate(assignment) if j >= 0)


def test_min_conflict_never_crosses_while_by_id_does() -> None:
    total_min, total_id, pairs = 0, 0, 0
    for starts, goals in _instances(seed=1, count=200):
        a = min_conflict(starts, goals)
        assert sorted(a) == list(range(len(goals)))
        total_min += crossings(starts, goals, a)
        total_id += crossings(starts, goals, by_id(list(range(len(starts))), goals))
        pairs += len(starts) * (len(starts) - 1) // 2
    assert total_min == 0
    # A random matching crosses on a sizeable fraction of all pairs.
    assert total_id > 0.1 * pairs
    assert total_id > 3000


def test_crossings_counts_a_known_configuration() -> None:
    starts = [(0, 0), (0, 1), (0, 2)]
    goals = [(1, 2), (1, 1), (1, 0)]
    assert crossings(starts, goals, [0, 1, 2]) == 3  # all three cross at (0.5, 1)
    assert crossings(starts, goals, [2, 1, 0]) == 0
    # Touching at an end point or sharing a goal is not a crossing.
    assert crossings([(0, 0), (1, 0)], [(1, 1), (1, 1)], [0, 1]) == 0
    assert crossings([(0, 0), (2, 0)], [(2, 2), (1, 1)], [0, 1]) == 0  # ends on the other path
    # Collinear paths driven the same way, one behind the other, are not counted (a convoy).
    assert crossings([(0, 0), (1, 0)], [(2, 0), (3, 0)], [0, 1]) == 0
    assert crossings(starts, goals, [0, -1, 2]) == 1


def test_crossings_counts_collinear_overlaps() -> None:
    on_x = [(0, 0), (1, 0)]
    assert crossings(on_x, [(3, 0), (2, 0)], [0, 1]) == 1  # 1 -> 2 lies inside 0 -> 3
    assert crossings(on_x, [(3, 0), (2, 0)], [1, 0]) == 0  # 0 -> 2 and 1 -> 3: a convoy
    assert crossings([(0, 0), (3, 0)], [(2, 0), (1, 0)], [0, 1]) == 1  # head-on, overlap [1, 2]
    assert crossings(on_x, [(2, 0), (1, 0)], [0, 1]) == 1  # robot 1 stays put inside 0 -> 2
    assert crossings([(0, 0), (3, 0)], [(1, 0), (2, 0)], [0, 1]) == 0  # facing, disjoint
    assert crossings(on_x, [(1, 0), (2, 0)], [0, 1]) == 0  # end to end: touch at one point
    assert crossings([(0, 0), (2, 0)], [(1, 0), (1, 0)], [0, 1]) == 0  # shared goal
    assert crossings([(0, 0), (1, 0.5)], [(3, 0), (2, 0.5)], [0, 1]) == 0  # parallel lines
    # The same nested pair on a tilted line, and mixed with a proper crossing.
    a = 0.7
    u = (math.cos(a), math.sin(a))
    tilt = [(5 + k * u[0], -2 + k * u[1]) for k in (0, 1, 3, 2)]
    assert crossings(tilt[:2], tilt[2:], [0, 1]) == 1
    assert crossings(tilt[:2], tilt[2:], [1, 0]) == 0
    starts = [(0, 0), (1, 0), (0, 1), (0, 2)]
    goals = [(3, 0), (2, 0), (1, 2), (1, 1)]
    assert crossings(starts, goals, [0, 1, 2, 3]) == 2
    assert crossings(starts, goals, min_conflict(starts, goals)) == 0


def test_min_conflict_keeps_the_order_on_a_line() -> None:
    # Every order has the same distance sum here; a plain min-sum solve sent the robot at 6
    # through the robot parked at 5. The squared-distance tie-break keeps the order.
    starts, goals = [(2, 0), (5, 0), (6, 0)], [(1, 0), (4, 0), (5, 0)]
    assert min_conflict(starts, goals) == [0, 1, 2]
    assert min_conflict([(0, 0), (1, 0)], [(3, 0), (2, 0)]) == [1, 0]
    assert min_conflict([(0, 0), (1, 0)], [(2, 0), (1, 0)]) == [1, 0]
    assert min_conflict([(0, 0), (1, 0)], [(2, 0), (3, 0)]) == [0, 1]


_Case = tuple[list[tuple[float, float]], list[tuple[float, float]], list[int], list[int]]


@st.composite
def _collinear(draw: st.DrawFn, square: bool = False) -> _Case:
    """Robots and goals at integer steps along one line: on the x axis, the y axis or at a
    random angle, scaled and shifted. Returns (starts, goals, start steps, goal steps)."""
    n = draw(st.integers(1, 6 if square else 9))
    m = n if square else draw(st.integers(1, 9))
    distinct = square or draw(st.booleans())  # duplicates excluded, or allowed
    steps = st.integers(-25, 25)
    ks = draw(st.lists(steps, min_size=n, max_size=n, unique=distinct))
    kg = draw(st.lists(steps, min_size=m, max_size=m, unique=distinct))
    angle = draw(st.sampled_from([0.0, math.pi / 2, None]))
    if angle is None:
        angle = draw(st.floats(0.0, 2 * math.pi))
    h = draw(st.floats(0.01, 10.0))
    ox, oy = draw(st.floats(-100, 100)), draw(st.floats(-100, 100))
    ux, uy = h * math.cos(angle), h * math.sin(angle)
    starts = [(ox + k * ux, oy + k * uy) for k in ks]
    goals = [(ox + k * ux, oy + k * uy) for k in kg]
    return starts, goals, ks, kg


@settings(max_examples=300, derandomize=True, deadline=None)
@given(_collinear())
def test_min_conflict_never_makes_robots_pass_on_a_line(case: _Case) -> None:
    starts, goals, _, _ = case
    a = min_conflict(starts, goals)
    assigned = [j for j in a if j >= 0]
    assert len(assigned) == min(len(starts), len(goals)) == len(set(assigned))
    assert crossings(starts, goals, a) == 0
    # The tie-break costs nothing measurable: the distance sum is the minimal one.
    d = cdist(np.array(starts), np.array(goals))
    rows, cols = linear_sum_assignment(d)
    assert _cost(starts, goals, a) <= d[rows, cols].sum() * (1 + 1e-7) + 1e-9


@settings(max_examples=300, derandomize=True, deadline=None)
@given(_collinear(square=True))
def test_min_conflict_avoids_every_overlap_when_it_can(case: _Case) -> None:
    # Stronger than ``crossings``: if some order has no two paths sharing more than a point
    # (not even a convoy), min_conflict returns such an order.
    starts, goals, ks, kg = case

    def overlap_free(order: tuple[int, ...] | list[int]) -> bool:
        segs = [sorted((ks[i], kg[j])) for i, j in enumerate(order)]
        return all(min(a[1], b[1]) <= max(a[0], b[0]) for a, b in itertools.combinations(segs, 2))

    if any(overlap_free(p) for p in itertools.permutations(range(len(ks)))):
        assert overlap_free(min_conflict(starts, goals))


def test_min_conflict_is_optimal_against_brute_force() -> None:
    rng = np.random.default_rng(7)
    for _ in range(60):
        n, m = int(rng.integers(1, 6)), int(rng.integers(1, 7))
        starts = rng.uniform(-5, 5, (n, 2)).tolist()
        goals = rng.uniform(-5, 5, (m, 2)).tolist()
        a = min_conflict(starts, goals)
        assigned = [j for j in a if j >= 0]
        assert len(assigned) == min(n, m) and len(set(assigned)) == len(assigned)
        best = math.inf
        if n <= m:
            for perm in itertools.permutations(range(m), n):
                best = min(best, _cost(starts, goals, perm))
        else:
            for robots in itertools.permutations(range(n), m):
                perm = [-1] * n
                for j, i in enumerate(robots):
                    perm[i] = j
                best = min(best, _cost(starts, goals, perm))
        assert _cost(starts, goals, a) == pytest.approx(best, rel=1e-9, abs=1e-12)


def test_unequal_numbers_both_ways() -> None:
    for starts, goals in _instances(seed=3, count=50, lo=3, hi=15):
        few = goals[: len(goals) // 2 + 1]
        a = min_conflict(starts, few)
        assert a.count(-1) == len(starts) - len(few)
        assert sorted(j for j in a if j >= 0) == list(range(len(few)))
        assert crossings(starts, few, a) == 0

        many = goals + [(x + 0.3, y - 0.2) for x, y in goals]
        b = min_conflict(starts, many)
        assert -1 not in b and len(set(b)) == len(starts)
        assert crossings(starts, many, b) == 0

        ids = list(range(len(starts)))[::-1]
        c = by_id(ids, few)
        assert c.count(-1) == len(starts) - len(few)


def test_by_id_orders_by_ascending_id() -> None:
    goals = [(0, 0), (1, 0), (2, 0)]
    assert by_id([7, 2, 5], goals) == [2, 0, 1]
    assert by_id([7, 2, 5, 1], goals) == [-1, 1, 2, 0]
    assert by_id([], goals) == []
    assert by_id([np.int64(4), 3], [[0, 0], [1, 1]]) == [1, 0]


def test_min_conflict_simple_swap_and_empty() -> None:
    assert min_conflict([(0, 0), (1, 0)], [(1, 1), (0, 1)]) == [1, 0]
    assert min_conflict([], [(1, 1)]) == []
    assert min_conflict(np.zeros((0, 2)), []) == []
    assert capt([], [(0, 0)], 1.0) == Assignment([], [], 0.0)


def _separated(rng: np.random.Generator, n: int, spacing: float, size: float) -> np.ndarray:
    """n points at least ``spacing`` apart (jittered grid)."""
    k = math.ceil(math.sqrt(n)) + 1
    cells = rng.permutation(k * k)[:n]
    base = np.stack([cells % k, cells // k], axis=1) * (2 * spacing)
    return base + rng.uniform(0, spacing, (n, 2)) + rng.uniform(0, size, 2)


def _min_distance_over_time(s: np.ndarray, g: np.ndarray) -> float:
    """Minimum distance between any two robots moving synchronously s_i -> g_i (exact)."""
    best = math.inf
    for i, j in itertools.combinations(range(len(s)), 2):
        a, b = s[i] - s[j], (g[i] - g[j]) - (s[i] - s[j])  # relative position a + beta * b
        bb = float(b @ b)
        beta = 0.0 if bb == 0 else min(1.0, max(0.0, -float(a @ b) / bb))
        best = min(best, float(np.linalg.norm(a + beta * b)))
    return best


def test_capt_synchronised_arrival_and_separation() -> None:
    rng = np.random.default_rng(11)
    for _ in range(40):
        n = int(rng.integers(2, 20))
        spacing = 0.8
        s = _separated(rng, n, spacing, 3.0)
        g = _separated(rng, n, spacing, 3.0)
        vmax = float(rng.uniform(0.2, 2.0))
        plan = capt(s.tolist(), [tuple(p) for p in g.tolist()], vmax)
        assert sorted(plan.goal_index) == list(range(n))
        d = np.hypot(*(g[plan.goal_index] - s).T)
        speeds = np.array(plan.speeds)
        assert (speeds <= vmax + 1e-12).all()
        assert speeds.max() == pytest.approx(vmax)
        assert plan.arrival_time == pytest.approx(d.max() / vmax)
        assert np.allclose(d / speeds, plan.arrival_time)
        # Minimal sum of squares (brute force is too big; check all pairwise swaps).
        for i, j in itertools.combinations(range(n), 2):
            gi, gj = g[plan.goal_index[i]], g[plan.goal_index[j]]
            now = np.sum((gi - s[i]) ** 2) + np.sum((gj - s[j]) ** 2)
            swapped = np.sum((gj - s[i]) ** 2) + np.sum((gi - s[j]) ** 2)
            assert now <= swapped + 1e-9
        # Turpin et al.: robots stay at least D / sqrt(2) apart at every instant.
        start_sep = min(math.dist(a, b) for a, b in itertools.combinations(s.tolist(), 2))
        goal_sep = min(math.dist(a, b) for a, b in itertools.combinations(g.tolist(), 2))
        gap = min(start_sep, goal_sep)
        assert _min_distance_over_time(s, g[plan.goal_index]) >= gap / math.sqrt(2) - 1e-9


def test_capt_paths_may_cross_in_space_but_not_in_time() -> None:
    # Two paths crossing at 60 degrees, one robot near the crossing, the other far from it.
    u = np.array([1.0, 0.0])
    v = np.array([0.5, math.sqrt(3) / 2])
    starts = [tuple(-1 * u), tuple(-10 * v)]
    goals = [tuple(10 * u), tuple(1 * v)]
    plan = capt(starts, goals, 1.0)
    assert plan.goal_index == [0, 1]
    assert crossings(starts, goals, plan.goal_index) == 1
    assert crossings(starts, goals, min_conflict(starts, goals)) == 0
    s, g = np.array(starts), np.array(goals)[plan.goal_index]
    assert _min_distance_over_time(s, g) > 1.0


def test_capt_per_robot_limits_and_unassigned_robots() -> None:
    starts = [(0, 0), (0, 2), (0, 4)]
    goals = [(4, 0), (1, 2)]
    plan = capt(starts, goals, [1.0, 0.5, 2.0])
    assert plan.goal_index.count(-1) == 1
    i = plan.goal_index.index(-1)
    assert plan.speeds[i] == 0.0
    for k, (j, v, lim) in enumerate(
        zip(plan.goal_index, plan.speeds, [1.0, 0.5, 2.0], strict=True)
    ):
        assert v <= lim + 1e-12
        if j >= 0:
            assert math.dist(starts[k], goals[j]) / v == pytest.approx(plan.arrival_time)
    json.dumps(asdict(plan))  # plain values only
    at_goal = capt([(1, 1)], [(1, 1)], 1.0)
    assert at_goal == Assignment([0], [0.0], 0.0)


@pytest.mark.parametrize(
    "starts, goals",
    [
        ([(0, math.nan)], [(1, 1)]),
        ([(0, 0)], [(math.inf, 1)]),
        ([(0, 0, 0)], [(1, 1)]),
        ([(0, 0)], [(1,)]),
        ([(0, 0), (1,)], [(1, 1)]),
        ([(0, 0)], []),
        ("ab", [(1, 1)]),
        ([("a", 0)], [(1, 1)]),
        ([(0, 0)], 5),
    ],
)
def test_bad_input_raises_allocation_error(starts, goals) -> None:
    for fn in (min_conflict, lambda s, g: capt(s, g, 1.0)):
        with pytest.raises(AllocationError):
            fn(starts, goals)


def test_error_messages_are_clear() -> None:
    with pytest.raises(AllocationError, match=r"starts\[1\] = \(nan, 2.0\) is not a finite"):
        min_conflict([(0, 0), (math.nan, 2)], [(1, 1)])
    with pytest.raises(AllocationError, match="shape"):
        min_conflict([(0, 0, 1)], [(1, 1)])
    with pytest.raises(AllocationError, match="more than once"):
        by_id([1, 1], [(0, 0)])
    with pytest.raises(AllocationError, match="not an integer"):
        by_id([1.5], [(0, 0)])
    with pytest.raises(AllocationError, match="goals is empty"):
        by_id([1], [])
    with pytest.raises(AllocationError, match="max_speed"):
        capt([(0, 0)], [(1, 1)], 0.0)
    with pytest.raises(AllocationError, match="max_speed has 2 values"):
        capt([(0, 0)], [(1, 1)], [1.0, 2.0])
    with pytest.raises(AllocationError, match="one entry per start"):
        crossings([(0, 0)], [(1, 1)], [0, 0])
    with pytest.raises(AllocationError, match=r"assignment\[0\] = 3"):
        crossings([(0, 0)], [(1, 1)], [3])
