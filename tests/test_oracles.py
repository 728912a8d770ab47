"""Oracles are the ground truth: each says success on its mission's reference run, and failure on an
idle run (robots never move) and on the run of a different mission."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lan2cb.bench.oracle import Run, judge_run, load_run
from lan2cb.mission import load_mission
from lan2cb.sim import Simulator

DATASET = Path(__file__).resolve().parent.parent / "data" / "missions"
MISSIONS = sorted(p.name for p in DATASET.iterdir() if (p / "oracle.py").is_file())


def idle_run(mission_id: str, seconds: float = 10.0) -> Run:
    mission = load_mission(DATASET / mission_id)
    sim = Simulator(mission.world)
    zeros = np.zeros((len(mission.world.robots), 2))
    for _ in range(int(seconds / mission.world.dt)):
        sim.step(zeros)
    return Run(mission, sim.trajectory, events=[], tree=None)


@pytest.mark.xdist_group("reference_runs")  # one worker makes each reference run once
@pytest.mark.parametrize("mission", MISSIONS)
def test_oracle_accepts_the_reference_run(mission: str, reference_run) -> None:  # type: ignore[no-untyped-def]
    verdict = judge_run(DATASET / mission / "oracle.py", load_run(reference_run(mission)))
    assert verdict.success, verdict.reason


@pytest.mark.parametrize("mission", MISSIONS)
def test_oracle_rejects_an_idle_run(mission: str) -> None:
    verdict = judge_run(DATASET / mission / "oracle.py", idle_run(mission))
    assert not verdict.success
    assert verdict.reason


@pytest.mark.xdist_group("reference_runs")  # one worker makes each reference run once
@pytest.mark.parametrize("mission", MISSIONS)
def test_oracle_rejects_the_run_of_another_mission(mission: str, reference_run) -> None:  # type: ignore[no-untyped-def]
    other = MISSIONS[(MISSIONS.index(mission) + 1) % len(MISSIONS)]
    verdict = judge_run(DATASET / mission / "oracle.py", load_run(reference_run(other)))
    assert not verdict.success, f"{mission}'s oracle accepted the run of {other}"
