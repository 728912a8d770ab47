"""Run folders, replays, plan folders and the session log."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from lan2cb.cli import app
from lan2cb.errors import ValidationError
from lan2cb.runtime.plan import load_plan
from lan2cb.runtime.session import SessionLog, read_session
from lan2cb.sim import Trajectory

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "plans"
runner = CliRunner()


@pytest.fixture(scope="module")
def herd_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("runs") / "herd"
    result = runner.invoke(
        app, ["run", str(EXAMPLES / "herd_switch_pen"), "--out", str(out), "--no-gif"]
    )
    assert result.exit_code == 0, result.output
    return out


def test_run_folder_contents(herd_run: Path) -> None:
    for name in ("result.json", "session.jsonl", "trajectory.npz", "mission.yaml", "plan/bt.json"):
        assert (herd_run / name).is_file(), name
    record = json.loads((herd_run / "result.json").read_text())
    for key in (
        "mission",
        "model",
        "template",
        "success",
        "mission_finished",
        "sim_time_s",
        "ticks",
        "wall_s",
    ):
        assert key in record
    assert set(record["llm"]) == {
        "calls",
        "input_tokens",
        "output_tokens",
        "cost_usd",
        "errors",
        "repairs",
    }
    units = sorted(p.name for p in (herd_run / "plan").glob("*.py"))
    assert units == ["mission_finished.py", "node1_execute.py", "node1_finished.py", "node1_trigger.py",
                     "node2_execute.py", "node2_finished.py"]  # fmt: skip
    kinds = [e["event"] for e in read_session(herd_run / "session.jsonl")]
    for kind in (
        "run_start",
        "deploy",
        "start",
        "tree",
        "trigger",
        "replan",
        "finish",
        "mission_finished",
        "run_end",
    ):
        assert kind in kinds
    assert [e["seq"] for e in read_session(herd_run / "session.jsonl")] == list(range(len(kinds)))


def test_replay_reproduces_the_run(herd_run: Path, tmp_path: Path) -> None:
    result = runner.invoke(app, ["replay", str(herd_run), "--out", str(tmp_path / "again")])
    assert result.exit_code == 0, result.output
    assert "replay identical" in result.output
    a = Trajectory.load(herd_run / "trajectory.npz")
    b = Trajectory.load(tmp_path / "again" / "trajectory.npz")
    assert np.array_equal(a.robots, b.robots) and np.array_equal(a.objects, b.objects)


def test_replay_detects_a_different_recording(herd_run: Path, tmp_path: Path) -> None:
    copy = tmp_path / "copy"
    shutil.copytree(herd_run, copy)
    with np.load(copy / "trajectory.npz") as data:
        arrays = {k: data[k].copy() for k in data.files}
    arrays["robots"][50:, 0, 0] += 0.5
    np.savez_compressed(copy / "trajectory.npz", **arrays)
    result = runner.invoke(app, ["replay", str(copy)])
    assert result.exit_code == 1
    assert "differs from the recording from frame 50" in result.output


def test_replay_of_a_non_run_folder(tmp_path: Path) -> None:
    result = runner.invoke(app, ["replay", str(tmp_path)])
    assert result.exit_code == 2
    assert "not a run folder: session.jsonl is missing" in result.stderr


def test_killed_run_leaves_a_readable_log(tmp_path: Path) -> None:
    out = tmp_path / "killed"
    proc = subprocess.Popen(
        [sys.executable, "-m", "lan2cb.cli", "run", str(EXAMPLES / "letter_h_spiral"), "--out", str(out), "--no-gif"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    log = out / "session.jsonl"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if log.is_file() and any(e["event"] == "start" for e in read_session(log)):
            break
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    events = list(read_session(log))
    assert events[0]["event"] == "config"
    assert any(e["event"] == "run_start" for e in events)
    assert all(e["event"] != "run_end" for e in events)


def test_session_log_tolerates_a_torn_line(tmp_path: Path) -> None:
    path = tmp_path / "s.jsonl"
    with SessionLog(path) as log:
        log.write("a", x=1, bad=float("nan"))
        log.write("b", y=[1, 2])
    with path.open("a") as f:
        f.write('{"event": "c", "seq"')
    events = list(read_session(path))
    assert [e["event"] for e in events] == ["a", "b"]
    assert events[0]["bad"] == "nan"


def copy_plan(tmp_path: Path, name: str = "visit_gather_enclose") -> Path:
    target = tmp_path / name
    shutil.copytree(EXAMPLES / name, target)
    return target


def test_plan_folder_problems(tmp_path: Path) -> None:
    root = copy_plan(tmp_path)
    (root / "plan" / "node4_execute.py").unlink()
    (root / "plan" / "mission_finished.py").unlink()
    (root / "plan" / "helper.py").write_text("x = 1\n")
    (root / "plan" / "node9_trigger.py").write_text(
        "def trigger(state, memory):\n    return False\n"
    )
    with pytest.raises(ValidationError) as info:
        load_plan(root / "plan")
    plan = str(root / "plan")
    assert [str(p) for p in info.value.problems] == [
        f"{root / 'plan' / 'helper.py'}: not a unit file name (node<idx>_execute|trigger|finished.py, mission_finished.py)",
        f"{plan}: node4_execute.py: missing for action 4 ('all robots enclose region 3')",
        f"{plan}: node9_trigger.py: the tree has no node 9",
        f"{plan}: mission_finished.py: missing (every plan has one mission-finish unit)",
    ]


def test_validate_reports_bad_units_and_trees(tmp_path: Path) -> None:
    root = copy_plan(tmp_path)
    (root / "plan" / "node2_finished.py").write_text(
        "import os\ndef finished(state, memory):\n    return True\n"
    )
    tree = json.loads((root / "plan" / "bt.json").read_text())
    tree["children"][1]["robot_ids"] = [0, 1, 2, 3, 4, 99]
    (root / "plan" / "bt.json").write_text(json.dumps(tree))
    result = runner.invoke(app, ["validate", str(root)])
    assert result.exit_code == 2
    err = result.stderr
    assert "unknown robot id 99" in err and "bt.json" in err
    assert f"{root / 'plan' / 'node2_finished.py'}: line 1: an import (import os)" in err


def test_run_without_plan_or_llm_is_bad_input(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    monkeypatch.delenv("LAN2CB_MODEL", raising=False)
    root = copy_plan(tmp_path)
    shutil.rmtree(root / "plan")
    result = runner.invoke(app, ["run", str(root), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    assert "no LLM configured (--model, LAN2CB_MODEL or OPENAI_API_KEY)" in result.stderr
    assert "no reference.yaml to replay" in result.stderr
