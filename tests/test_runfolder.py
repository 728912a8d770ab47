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
from lan2cb.runtime.plan import MAX_TREE_CHARS, load_plan
from lan2cb.runtime.session import SessionLog, read_session
from lan2cb.sandbox.gate import MAX_SOURCE_CHARS
from lan2cb.sim import Trajectory

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "plans"
DATASET = Path(__file__).resolve().parent.parent / "data" / "missions"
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
        "rejected_units",
        "rejected_replies",
    }
    # the final plan only: node 1 was replaced by the replan, its units are superseded
    units = sorted(p.name for p in (herd_run / "plan").glob("*.py"))
    assert units == ["mission_finished.py", "node2_execute.py", "node2_finished.py"]
    superseded = sorted(p.name for p in (herd_run / "plan" / "superseded").glob("*.py"))
    assert superseded == ["002_node1_execute.py", "003_node1_trigger.py", "004_node1_finished.py"]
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


# -- a plan file that cannot be used is one line, never a traceback -----------------------------


def _write_bad(path: Path, how: str) -> None:
    """Make ``path`` (a unit file or bt.json) unusable: ``how`` is bytes, folder, empty or huge."""
    path.unlink()
    if how == "bytes":
        path.write_bytes(b'{"idx": 0}\n# caf\xe9 \xff\n')  # Latin-1, not UTF-8: line 2
    elif how == "folder":
        path.mkdir()
    elif how == "empty":
        path.write_bytes(b"")
    else:
        path.write_text("#" * (5 * 1_000_000) + "\n")  # past both caps, by far


BAD_PLAN_FILES = {  # (file in plan/, how it is broken) -> the reason printed
    ("node2_execute.py", "bytes"): "not UTF-8 text (byte 0xe9 at line 2, byte offset 16)",
    ("node2_execute.py", "folder"): "is a folder, not a file",
    ("node2_execute.py", "empty"): "the file is empty",
    ("node2_execute.py", "huge"): f"too long (more than {4 * MAX_SOURCE_CHARS} bytes; "
    f"at most {MAX_SOURCE_CHARS} characters)",
    ("bt.json", "bytes"): "not UTF-8 text (byte 0xe9 at line 2, byte offset 16)",
    ("bt.json", "folder"): "is a folder, not a file",
    ("bt.json", "empty"): "the file is empty",
    ("bt.json", "huge"): f"too long (more than {4 * MAX_TREE_CHARS} bytes; "
    f"at most {MAX_TREE_CHARS} characters)",
}


@pytest.mark.parametrize(
    ("name", "how"), sorted(BAD_PLAN_FILES), ids=[f"{n}-{h}" for n, h in sorted(BAD_PLAN_FILES)]
)
def test_a_bad_plan_file_is_one_line_from_run_and_validate(
    tmp_path: Path, name: str, how: str
) -> None:
    root = copy_plan(tmp_path)
    bad = root / "plan" / name
    _write_bad(bad, how)
    expected = f"error: {bad}: {BAD_PLAN_FILES[name, how]}"
    out = tmp_path / "run"
    result = runner.invoke(app, ["run", str(root), "--plan", "--out", str(out), "--no-gif"])
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(expected), result.stderr
    assert not out.exists()  # no half run
    for path in (root / "plan", root):  # a plan folder, and the mission folder holding it
        checked = runner.invoke(app, ["validate", str(path)])
        assert checked.exit_code == 2, checked.output
        assert "Traceback" not in checked.output
        lines = checked.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(expected), checked.stderr


def test_a_bad_replan_fixture_is_bad_input_before_the_run(tmp_path: Path) -> None:
    root = copy_plan(tmp_path)
    fixture = root / "plan" / "replans" / "2"
    fixture.mkdir(parents=True)
    (fixture / "bt.json").write_bytes(b"\xff")
    out = tmp_path / "run"
    result = runner.invoke(app, ["run", str(root), "--plan", "--out", str(out), "--no-gif"])
    assert result.exit_code == 2, result.output
    assert result.stderr.strip() == (
        f"error: {fixture / 'bt.json'}: not UTF-8 text (byte 0xff at line 1, byte offset 0); "
        "save the file as UTF-8"
    )
    assert not out.exists()


# -- claiming a run folder: no mixing, --force, the lock ------------------------------------------


def run_plan(root: Path, out: Path, *extra: str):  # type: ignore[no-untyped-def]
    return runner.invoke(app, ["run", str(root), "--out", str(out), "--no-gif", *extra])


def test_a_non_empty_out_is_refused_and_force_replaces_the_earlier_run(tmp_path: Path) -> None:
    out = tmp_path / "run"
    shutil.copytree(EXAMPLES / "herd_switch_pen", tmp_path / "herd")
    first = run_plan(tmp_path / "herd", out)
    assert first.exit_code == 0, first.output
    (out / "replay.gif").write_bytes(b"GIF89a stale")  # an earlier run's picture
    (out / "plan" / "node7_execute.py").write_text("stale")
    again = run_plan(EXAMPLES / "visit_gather_enclose", out)
    assert again.exit_code == 2
    assert again.stderr.strip().splitlines() == [
        f"error: {out}: the run folder is not empty (use --force to replace it)"
    ]
    assert json.loads((out / "result.json").read_text())["mission"] == "herd_switch_pen"
    forced = run_plan(EXAMPLES / "visit_gather_enclose", out, "--force")
    assert forced.exit_code == 0, forced.output
    assert json.loads((out / "result.json").read_text())["mission"] == "visit_gather_enclose"
    assert not (out / "replay.gif").exists() and not (out / "plan" / "node7_execute.py").exists()
    assert not (out / "plan" / "superseded").exists()  # the herd run's replan is gone too
    assert [e["event"] for e in read_session(out / "session.jsonl")].count("run_start") == 1


@pytest.mark.parametrize(
    "contents, reason",
    [
        ({"notes.txt": "mine"}, "holds notes.txt, which no run writes"),
        ({"mission.yaml": "id: x", "plan/bt.json": "{}"}, "has no session.jsonl or result.json"),
        ({"session.jsonl": "", "oracle.py": ""}, "holds oracle.py, which no run writes"),
    ],
)
def test_force_never_deletes_what_a_run_did_not_write(
    tmp_path: Path, contents: dict[str, str], reason: str
) -> None:
    out = tmp_path / "folder"
    for name, text in contents.items():
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_text(text)
    result = run_plan(EXAMPLES / "visit_gather_enclose", out, "--force")
    assert result.exit_code == 2
    assert (
        f"error: {out}: --force replaces only a run folder, and this one {reason}" in result.stderr
    )
    assert all((out / name).is_file() for name in contents)
    assert not (out / ".lock").exists()


def test_force_refuses_the_current_and_home_folders(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from lan2cb.errors import RunFolderError
    from lan2cb.runtime.folder import claim_run_folder

    inner = tmp_path / "work" / "here"
    inner.mkdir(parents=True)
    (inner / "session.jsonl").write_text("")
    monkeypatch.chdir(inner)
    with pytest.raises(RunFolderError, match="will not replace the current folder"):
        claim_run_folder(Path("."), force=True)
    with pytest.raises(RunFolderError, match="which holds the current folder"):
        claim_run_folder(tmp_path / "work", force=True)
    monkeypatch.setenv("HOME", str(tmp_path / "work"))
    monkeypatch.chdir(tmp_path)
    with pytest.raises(RunFolderError, match="will not replace your home folder"):
        claim_run_folder(tmp_path / "work", force=True)
    with pytest.raises(RunFolderError, match="will not replace the root folder"):
        claim_run_folder(Path("/"), force=True)
    assert (inner / "session.jsonl").is_file()


def test_a_second_run_into_a_busy_folder_is_refused(tmp_path: Path) -> None:
    from lan2cb.runtime.folder import RunLock

    out = tmp_path / "run"
    with RunLock(out, "run"):
        result = run_plan(EXAMPLES / "visit_gather_enclose", out)
        assert result.exit_code == 2
        [line] = result.stderr.strip().splitlines()
        assert line.startswith(f"error: {out}: another lan2cb run (process {os.getpid()}: ")
        assert line.endswith("is using this folder; wait for it to end or choose another --out")
    assert not (out / ".lock").exists()
    assert run_plan(EXAMPLES / "visit_gather_enclose", out).exit_code == 0


def test_render_and_replay_of_a_folder_being_written_are_refused(
    herd_run: Path, tmp_path: Path
) -> None:
    from lan2cb.runtime.folder import RunLock

    copy = tmp_path / "copy"
    shutil.copytree(herd_run, copy)
    with RunLock(copy, "run"):
        for command in (["render", str(copy), "--no-gif"], ["replay", str(copy)]):
            result = runner.invoke(app, command)
            assert result.exit_code == 2, result.output
            assert f"error: {copy}: another lan2cb run (process {os.getpid()}" in result.stderr
    rendered = runner.invoke(app, ["render", str(copy), "--no-gif"])
    assert rendered.exit_code == 0 and f"wrote {copy / 'report.html'}" in rendered.output


def test_the_lock_is_held_across_processes(tmp_path: Path) -> None:
    out = tmp_path / "run"
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from pathlib import Path; "
         "from lan2cb.runtime.folder import RunLock; lock = RunLock(Path(sys.argv[1])); "
         "lock.acquire(); print('held', flush=True); time.sleep(60)", str(out)],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        result = run_plan(EXAMPLES / "visit_gather_enclose", out)
        assert result.exit_code == 2
        assert f"another lan2cb run (process {holder.pid}" in result.stderr
    finally:
        holder.kill()
        holder.wait()
    # the kernel released the dead holder's lock; its .lock file is not a run's content
    assert run_plan(EXAMPLES / "visit_gather_enclose", out).exit_code == 0


def test_replay_into_a_non_empty_out_needs_force(herd_run: Path, tmp_path: Path) -> None:
    out = tmp_path / "again"
    assert runner.invoke(app, ["replay", str(herd_run), "--out", str(out)]).exit_code == 0
    refused = runner.invoke(app, ["replay", str(herd_run), "--out", str(out)])
    assert refused.exit_code == 2
    assert (
        f"error: {out}: the run folder is not empty (use --force to replace it)" in refused.stderr
    )
    forced = runner.invoke(app, ["replay", str(herd_run), "--out", str(out), "--force"])
    assert forced.exit_code == 0, forced.output
    # the default target, RUN_DIR/replay, is replaced each time
    for _ in range(2):
        assert runner.invoke(app, ["replay", str(herd_run)]).exit_code == 0


# -- run folders are self-contained ------------------------------------------------------------------


def test_validate_a_run_folder_checks_its_final_plan(herd_run: Path, tmp_path: Path) -> None:
    result = runner.invoke(app, ["validate", str(herd_run)])
    assert result.exit_code == 0, result.output
    assert f"ok: {herd_run}: run folder of mission 'herd_switch_pen'" in result.output
    assert (
        "final plan: tree of 2 nodes, 3 code units (3 superseded units not checked)"
        in result.output
    )
    assert "the run ended: mission_finished" in result.output
    copy = tmp_path / "copy"
    shutil.copytree(herd_run, copy)
    stale = copy / "plan" / "superseded" / "002_node1_execute.py"
    stale.rename(copy / "plan" / "node1_execute.py")
    bad = runner.invoke(app, ["validate", str(copy / "plan")])
    assert bad.exit_code == 2
    assert (
        f"error: {copy / 'plan' / 'node1_execute.py'}: the final tree has no node 1" in bad.stderr
    )


def test_running_a_run_folder_runs_its_mission_again(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("LAN2CB_MODEL", raising=False)
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    source = tmp_path / "vge"
    shutil.copytree(EXAMPLES / "visit_gather_enclose", source)
    first = run_plan(source, tmp_path / "first")
    assert first.exit_code == 0, first.output
    assert json.loads((tmp_path / "first" / "result.json").read_text())["source"] == str(source)
    monkeypatch.chdir(tmp_path)
    again = runner.invoke(app, ["run", str(tmp_path / "first"), "--no-gif"])
    assert again.exit_code == 0, again.output
    assert (
        f"running the mission of run folder {tmp_path / 'first'} again (its hand-written plan), "
        f"from its source {source}" in again.output
    )
    [fresh] = list((tmp_path / "runs").iterdir())
    assert fresh.name.startswith("visit_gather_enclose-")
    record = json.loads((fresh / "result.json").read_text())
    assert record["source"] == str(source) and record["mission_finished"]
    shutil.rmtree(source)
    gone = runner.invoke(app, ["run", str(tmp_path / "first"), "--no-gif"])
    assert gone.exit_code == 2
    assert f"its source {source} is gone, so there is no reference.yaml" in gone.output
    assert "no LLM configured" in gone.stderr


def test_a_plan_folder_with_an_oracle_is_judged(tmp_path: Path) -> None:
    root = copy_plan(tmp_path)
    shutil.copy(DATASET / "A01_visit_gather_enclose" / "oracle.py", root / "oracle.py")
    result = run_plan(root, tmp_path / "run", "--plan")
    assert result.exit_code == 0, result.output
    record = json.loads((tmp_path / "run" / "result.json").read_text())
    assert record["success"] is True and record["oracle"] == str(root / "oracle.py")
    assert "oracle: success: regions 0-2 visited" in result.output


def test_a_run_that_never_started_says_why(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("LAN2CB_MODEL", raising=False)
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    out = tmp_path / "run"
    mission = DATASET / "A01_visit_gather_enclose"
    result = runner.invoke(app, ["run", str(mission), "--out", str(out), "--max-calls", "0"])
    assert result.exit_code == 1
    lines = result.output.splitlines()
    assert any(line.startswith("the run never started: budget (") for line in lines), lines
    assert "oracle: failure: the run never started (budget)" in lines
    assert (out / "report.html").is_file()
