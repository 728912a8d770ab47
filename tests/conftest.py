"""Shared fixtures: small worlds built from plain data."""

from __future__ import annotations

import copy
from typing import Any

import pytest

from lan2cb.world import World, world_from_data

BASE_WORLD: dict[str, Any] = {
    "arena": {"xmin": 0, "xmax": 10, "ymin": 0, "ymax": 8},
    "robots": [
        {"id": 0, "position": [1, 1]},
        {"id": 1, "position": [2, 1]},
        {"id": 2, "position": [3, 1]},
    ],
    "objects": [{"id": 0, "kind": "herdable", "position": [5, 5]}],
    "regions": [
        {"id": 0, "name": "pen", "circle": {"center": [8, 6], "radius": 1}},
        {"id": 1, "name": "lake", "forbidden": True, "polygon": [[4, 2], [6, 2], [6, 3], [4, 3]]},
    ],
    "obstacles": [{"id": 0, "circle": {"center": [7, 2], "radius": 0.5}}],
}


SANDBOX_STATE: dict[str, Any] = {
    "time": 1.0,
    "robots": [
        {"id": i, "position": [1.0 + i, 1.0], "velocity": [0, 0], "heading": 0} for i in range(3)
    ],
    "objects": [{"id": 0, "position": [5.0, 5.0], "velocity": [0, 0]}],
    "coverage": {0: 0.5},
}
"""A dynamic state for BASE_WORLD, as the executive sends it to the sandbox."""
HEALTHY_UNIT = "def execute(state, lib, memory):\n    return {0: lib.commands.go_to(state.region(0).centroid)}\n"
"""An execute unit that always works (the control in attack tests)."""


@pytest.fixture
def world_data() -> dict[str, Any]:
    """A fresh, valid world as plain data (mutate it freely)."""
    return copy.deepcopy(BASE_WORLD)


@pytest.fixture
def world(world_data: dict[str, Any]) -> World:
    """A small valid world: 3 robots, a pen, a forbidden lake, one obstacle."""
    return world_from_data(world_data)


DATASET = __import__("pathlib").Path(__file__).resolve().parent.parent / "data" / "missions"


@pytest.fixture(scope="session")
def reference_run(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    """``reference_run(mission_id)``: the run folder of the mission on its reference responses
    (default options), made once per test session."""
    from lan2cb.llm import ScriptedProvider
    from lan2cb.mission import load_mission
    from lan2cb.planner.pipeline import run_mission

    cache: dict[str, object] = {}
    root = tmp_path_factory.mktemp("reference-runs")

    def get(mission: str):  # type: ignore[no-untyped-def]
        if mission not in cache:
            folder = DATASET / mission
            out = root / mission
            oracle = folder / "oracle.py"
            run_mission(load_mission(folder), ScriptedProvider(folder / "reference.yaml"), out,
                        oracle=oracle if oracle.is_file() else None, gif=False)  # fmt: skip
            cache[mission] = out
        return cache[mission]

    return get
