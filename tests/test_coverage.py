"""Region coverage: rasterisation, monotone growth, full sweep, untouched regions."""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pytest
import shapely

from lan2cb.sim import CoverageDisabledError, CoverageTracker, Simulator, UnknownIdError, coverage
from lan2cb.world.io import world_from_data
from lan2cb.world.model import World

REGIONS = [
    {"id": 1, "name": "field", "polygon": [[1, 1], [4, 1], [4, 3], [1, 3]]},
    {"id": 2, "name": "far", "circle": {"center": [17, 17], "radius": 2.0}},
    {"id": 3, "name": "dot", "circle": {"center": [10, 15], "radius": 0.02}},
    {"id": 4, "name": "wedge", "polygon": [[6, 1], [9, 1], [6, 4]]},
]


def world(**extra: Any) -> World:
    data: dict[str, Any] = {
        "arena": {"xmin": 0, "xmax": 20, "ymin": 0, "ymax": 20},
        "robots": [{"id": 0, "position": [0.5, 0.5], "sensing_radius": 0.5, "max_speed": 2.0}],
        "regions": REGIONS,
        "coverage_cell": 0.1,
    }
    data.update(extra)
    return world_from_data(data)


def go_to(sim: Simulator, goal: tuple[float, float], tol: float = 0.02) -> list[dict[int, float]]:
    """Proportional go-to-point; returns the coverages after each tick."""
    history = []
    for _ in range(2000):
        err = np.asarray(goal) - sim.robot_positions[0]
        if np.hypot(*err) < tol:
            break
        sim.step((err * 5.0)[None, :])
        history.append(sim.coverages())
    return history


def lawnmower(
    xmin: float, xmax: float, ymin: float, ymax: float, lane: float
) -> list[tuple[float, float]]:
    points = []
    for k, y in enumerate(np.arange(ymin, ymax + lane, lane)):
        y = min(float(y), ymax)
        xs = (xmin, xmax) if k % 2 == 0 else (xmax, xmin)
        points += [(xs[0], y), (xs[1], y)]
    return points


def test_cells_are_the_grid_centres_inside_the_region() -> None:
    w = world()
    tracker = CoverageTracker(w.regions, w.coverage_cell, np.array([0.5]))
    cells = tracker.cells(1)
    assert len(cells) == 30 * 20  # a 3 m x 2 m rectangle in 0.1 m cells
    assert np.allclose(cells.min(axis=0), [1.05, 1.05]) and np.allclose(
        cells.max(axis=0), [3.95, 2.95]
    )
    wedge = tracker.cells(4)
    assert shapely.intersects_xy(w.region(4).geometry, wedge[:, 0], wedge[:, 1]).all()
    assert abs(len(wedge) * 0.01 - w.region(4).area) < 0.2
    assert np.allclose(tracker.cells(3), [[10, 15]])  # too small: its centroid


def test_coverage_grows_monotonically_to_full_under_a_lawnmower_sweep() -> None:
    sim = Simulator(world(), record=False)
    history = [sim.coverages()]
    for p in lawnmower(1.0, 4.0, 1.0, 3.0, lane=0.6):
        history += go_to(sim, p)
    field = [h[1] for h in history]
    assert all(b >= a for a, b in itertools.pairwise(field))
    assert field[0] == 0.0
    assert sim.coverage(1) == 1.0
    assert sim.coverage(2) == 0.0  # never approached
    assert sim.coverage(3) == 0.0


def test_partial_sweep_gives_partial_coverage() -> None:
    sim = Simulator(world(), record=False)
    go_to(sim, (1.0, 1.0))
    go_to(sim, (4.0, 1.0))  # one lane along the bottom edge: cells within 0.5 m of y = 1
    assert sim.coverage(1) == pytest.approx(5 / 20, abs=0.02)


def test_tiny_region_is_covered_by_visiting_its_centroid() -> None:
    sim = Simulator(world(), record=False)
    go_to(sim, (10.3, 15.0), tol=0.05)
    assert sim.coverage(3) == 1.0
    assert set(sim.coverages()) == {1, 2, 3, 4}


def test_initial_position_counts_and_sensing_radius_is_respected() -> None:
    w = world(robots=[{"id": 0, "position": [17, 17], "sensing_radius": 1.0}])
    sim = Simulator(w)
    expected = 1.0 / 4.0  # a 1 m disc inside a 2 m disc
    assert sim.coverage(2) == pytest.approx(expected, abs=0.03)
    seen = sim.coverage_tracker.seen(2)  # type: ignore[union-attr]
    cells = sim.coverage_tracker.cells(2)  # type: ignore[union-attr]
    d = np.hypot(*(cells - [17, 17]).T)
    assert np.array_equal(seen, d <= 1.0)


def test_several_robots_with_different_radii() -> None:
    robots = [
        {"id": 0, "position": [16, 17], "sensing_radius": 0.3},
        {"id": 1, "position": [18, 17], "sensing_radius": 0.9},
    ]
    sim = Simulator(world(robots=robots))
    cells = sim.coverage_tracker.cells(2)  # type: ignore[union-attr]
    want = (np.hypot(*(cells - [16, 17]).T) <= 0.3) | (np.hypot(*(cells - [18, 17]).T) <= 0.9)
    assert np.array_equal(sim.coverage_tracker.seen(2), want)  # type: ignore[union-attr]


def test_coverage_disabled_and_unknown_region() -> None:
    sim = Simulator(world(), coverage=False)
    sim.step(np.zeros((1, 2)))
    with pytest.raises(CoverageDisabledError):
        sim.coverage(1)
    with pytest.raises(CoverageDisabledError):
        sim.coverages()
    with pytest.raises(UnknownIdError, match="no region with id 9"):
        Simulator(world()).coverage(9)


def test_world_without_regions() -> None:
    sim = Simulator(world(regions=[]))
    sim.step(np.zeros((1, 2)))
    assert sim.coverages() == {}


def test_separate_lattices_give_the_same_coverage(monkeypatch: pytest.MonkeyPatch) -> None:
    def sweep() -> tuple[dict[int, float], list[np.ndarray]]:
        sim = Simulator(world(), record=False)
        for p in [(2.0, 2.0), (7.0, 2.0), (17.0, 16.0), (10.0, 15.0)]:
            go_to(sim, p)
        tracker = sim.coverage_tracker
        assert tracker is not None
        return sim.coverages(), [tracker.seen(r) for r in tracker.region_ids]

    shared = sweep()
    monkeypatch.setattr(coverage, "MAX_SHARED_CELLS", 0)  # force one lattice per region
    separate = sweep()
    # The wedge's hypotenuse runs through cell centres: round-off may flip a few of them.
    assert shared[0] == pytest.approx(separate[0], abs=0.01)
    assert all(np.array_equal(a, b) for a, b in zip(shared[1][:3], separate[1][:3], strict=True))
    assert 0.0 < shared[0][1] < 1.0 and shared[0][3] == 1.0 and shared[0][4] > 0.3
