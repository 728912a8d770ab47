"""The shield's shortcuts (small teams in plain Python floats, commands already within the limits)
give exactly the results of its general vectorised path, on random scenes."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from lan2cb.behaviors import shield as shield_module
from lan2cb.behaviors import smallteam
from lan2cb.behaviors.shield import Shield, ShieldResult
from lan2cb.world import World
from test_shield import adversarial, random_world

pytestmark = pytest.mark.filterwarnings("error")


def general(world: World, gamma: float) -> Shield:
    """A shield that never takes a shortcut."""
    shield = Shield(world, gamma=gamma)
    shield._small = None  # type: ignore[assignment]  # no small-team paths
    shield._within_limits = lambda u, prev: False  # type: ignore[method-assign]
    return shield


def crowd_world(seed: int) -> World:
    """2-16 robots packed in a small arena, no obstacle: only walls and pairs are ever near."""
    rng = np.random.default_rng(seed)
    w = float(rng.uniform(3.0, 8.0))
    sep = float(rng.choice([0.0, 0.4])) or None
    robots: list[dict[str, Any]] = []
    n = int(rng.integers(2, 17))
    for _ in range(3000):
        if len(robots) == n:
            break
        r = float(rng.uniform(0.1, 0.2))
        x, y = rng.uniform(r + 0.05, w - r - 0.05, 2).tolist()
        if all(
            np.hypot(x - q["position"][0], y - q["position"][1])
            > (sep or r + q["radius"] + 0.05) + 0.01
            for q in robots
        ):
            robots.append({
                "id": 3 * len(robots) + 1, "position": [x, y], "radius": r,
                "max_speed": float(rng.uniform(0.3, 1.5)), "max_accel": float(rng.uniform(1, 8)),
            })  # fmt: skip
    return World.model_validate({
        "arena": {"xmin": 0, "xmax": w, "ymin": 0, "ymax": w}, "robots": robots,
        "separation": sep, "dt": float(rng.choice([0.02, 0.05, 0.1])),
    })  # fmt: skip


def spread_world(seed: int) -> World:
    """1-16 robots far apart in a 30 m arena with a few obstacles: mostly nothing is near."""
    rng = np.random.default_rng(seed)
    obstacles = [
        {"id": 0, "circle": {"center": [7.0, 7.0], "radius": 1.0}},
        {"id": 1, "polygon": [[20.0, 20.0], [22.0, 20.0], [21.0, 22.0]]},
    ]
    forbidden = {"id": 5, "forbidden": True, "polygon": [[14, 4], [16, 4], [16, 6], [14, 6]]}
    robots: list[dict[str, Any]] = []
    n = int(rng.integers(1, 17))
    while len(robots) < n:
        x, y = rng.uniform(1.0, 29.0, 2).tolist()
        if all(np.hypot(x - q["position"][0], y - q["position"][1]) > 1.0 for q in robots) and (
            np.hypot(x - 7.0, y - 7.0) > 1.5 and not (13 < x < 23 and (3 < y < 7 or y > 19))
        ):
            robots.append({"id": len(robots), "position": [x, y]})
    return World.model_validate({
        "arena": {"xmin": 0, "xmax": 30, "ymin": 0, "ymax": 30}, "robots": robots,
        "obstacles": obstacles, "regions": [forbidden],
    })  # fmt: skip


def assert_same(a: ShieldResult, b: ShieldResult) -> None:
    assert np.array_equal(a.velocities, b.velocities)
    assert np.array_equal(a.modified, b.modified)
    assert [i.as_dict() for i in a.interventions] == [i.as_dict() for i in b.interventions]


def compare(world: World, seed: int, ticks: int, monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Steps both shields in lockstep; returns how often each shortcut was taken."""
    rng = np.random.default_rng(seed)
    gamma = float(rng.choice([4.0, 40.0]))
    fast, slow = Shield(world, gamma=gamma), general(world, gamma)
    p = np.array([r.position for r in world.robots], dtype=float)
    vmax = np.array([r.max_speed for r in world.robots])
    prev = np.zeros_like(p)
    modes = rng.integers(0, 5, size=len(p))
    taken = [0, 0, 0]  # quiet ticks, walls-and-pairs ticks, row-wise acceleration limits
    for t in range(ticks):
        if t % 8 == 0:
            modes = rng.integers(0, 5, size=len(p))
        kind = (t // 12) % 3
        if kind == 0:
            desired = adversarial(rng, world, p, modes)
        elif kind == 1:  # gentle: within the limits, near the previous velocity
            desired = prev + rng.normal(0.0, 0.03, p.shape) * vmax[:, None]
        else:
            desired = rng.normal(0.0, 0.6, p.shape) * vmax[:, None]
        previous = None if t % 9 == 0 else prev
        assert fast._small is not None
        scan = fast._small.scan(p)
        taken[0] += scan.quiet
        taken[1] += not scan.quiet and not scan.static
        a = fast.filter(p, desired, previous)
        with monkeypatch.context() as m:
            m.setattr(shield_module, "_FEW_ROWS", 0)
            b = slow.filter(p, desired, previous)
        taken[2] += any(i.reason == "accel" for i in b.interventions)
        assert_same(a, b)
        p = p + b.velocities * world.dt
        prev = b.velocities
    return taken


def test_random_obstacle_scenes_match(monkeypatch: pytest.MonkeyPatch) -> None:
    worlds = [w for w in (random_world(s) for s in range(40)) if len(w.robots) <= 16]
    assert len(worlds) >= 8
    taken = np.sum([compare(w, k, 40, monkeypatch) for k, w in enumerate(worlds)], axis=0)
    assert taken[2] > 0


def test_crowded_scenes_match(monkeypatch: pytest.MonkeyPatch) -> None:
    taken = np.sum([compare(crowd_world(s), s, 50, monkeypatch) for s in range(30)], axis=0)
    assert taken[1] > 500 and taken[2] > 0  # the walls-and-pairs path did the work


def test_spread_scenes_match(monkeypatch: pytest.MonkeyPatch) -> None:
    taken = np.sum([compare(spread_world(s), s, 60, monkeypatch) for s in range(20)], axis=0)
    assert taken[0] > 300 and taken[1] > 0


def test_quiet_scan_is_conservative() -> None:
    """Whenever the scan is quiet, the vectorised neighbourhood and wall tests find nothing."""
    rng = np.random.default_rng(7)
    quiet = 0
    for seed in range(20):
        world = spread_world(seed)
        shield = Shield(world)
        small, b = shield._small, shield._b
        assert small is not None
        for _ in range(30):
            p = rng.uniform(0.0, 30.0, (len(world.robots), 2))
            if not small.scan(p).quiet:
                continue
            quiet += 1
            near = b.neighbourhood(p)
            assert not len(near.pair_i) and not len(near.circ_r) and not len(near.edge_r)
            assert not len(near.in_r) and not len(b.constraints(p, near)[0])
    assert quiet > 20


def test_scan_cache_follows_positions() -> None:
    world = crowd_world(3)
    small = smallteam.SmallTeam(Shield(world)._b)
    p = np.array([r.position for r in world.robots], dtype=float)
    first = small.scan(p)
    assert small.scan(p.copy()) is first  # standing still: cached
    q = p.copy()
    q[0] = q[1]  # two robots on top of each other
    assert (0, 1) in set(zip(small.scan(q).pi, small.scan(q).pj, strict=True))
