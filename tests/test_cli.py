"""The command line, end to end through typer's CliRunner."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from lan2cb.cli import app
from lan2cb.demo import demo_world_path

runner = CliRunner()


def test_validate_ok() -> None:
    result = runner.invoke(app, ["validate", str(demo_world_path())])
    assert result.exit_code == 0, result.output
    assert "ok:" in result.output and "4 robots" in result.output


def test_validate_broken_world_prints_each_problem(tmp_path: Path, world_data: dict) -> None:
    world_data["robots"][1]["max_speed"] = -1
    world_data["robots"][2]["speeed"] = 2
    bad = tmp_path / "broken.yaml"
    bad.write_text(yaml.safe_dump(world_data))
    result = runner.invoke(app, ["validate", str(bad)])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert lines == [
        f"error: {bad}: robots[1].max_speed: must be greater than 0 (got -1)",
        f"error: {bad}: robots[2].speeed: unknown field",
    ]
    assert "Traceback" not in result.output


def test_validate_scene_problems(tmp_path: Path, world_data: dict) -> None:
    world_data["robots"][0]["position"] = [7.2, 2.0]
    world_data["regions"][0]["circle"]["center"] = [9.5, 6]
    bad = tmp_path / "scene.yaml"
    bad.write_text(yaml.safe_dump(world_data))
    result = runner.invoke(app, ["validate", str(bad)])
    assert result.exit_code == 2
    assert f"error: {bad}: regions[0]: region 0 lies (partly) outside the arena" in result.stderr
    assert (
        f"error: {bad}: robots[0].position: robot 0 at (7.2, 2) is inside obstacle 0"
        in result.stderr
    )


def test_validate_missing_file(tmp_path: Path) -> None:
    result = runner.invoke(app, ["validate", str(tmp_path / "nope.yaml")])
    assert result.exit_code == 2
    assert "file not found" in result.stderr


def test_schema(tmp_path: Path) -> None:
    result = runner.invoke(app, ["schema"])
    assert result.exit_code == 0
    assert json.loads(result.stdout)["title"] == "lan2cb world"
    out = tmp_path / "s.json"
    assert runner.invoke(app, ["schema", "--out", str(out)]).exit_code == 0
    assert "robots" in json.loads(out.read_text())["properties"]


def test_demo_writes_picture_and_trajectory(tmp_path: Path) -> None:
    result = runner.invoke(app, ["demo", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "success: 10/10" in result.output
    png = tmp_path / "demo.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from lan2cb.sim import Trajectory

    traj = Trajectory.load(tmp_path / "trajectory.npz")
    assert traj.robots.shape[1] == 4 and traj.objects.shape[1] == 10


def test_demo_bad_pen(tmp_path: Path) -> None:
    result = runner.invoke(app, ["demo", "--out", str(tmp_path), "--pen", "9"])
    assert result.exit_code == 2
    assert "no region with id 9" in result.stderr


# ---------------------------------------------------------------- options that were ignored

MISSIONS = Path(__file__).resolve().parent.parent / "data" / "missions"


def test_base_url_without_a_model_is_refused(tmp_path: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    for name in ("OPENAI_API_KEY", "LAN2CB_MODEL"):
        monkeypatch.delenv(name, raising=False)
    url = "http://127.0.0.1:9/v1"
    mission = str(MISSIONS / "A01_visit_gather_enclose")
    result = runner.invoke(app, ["run", mission, "--base-url", url, "--out", str(tmp_path / "r")])
    assert result.exit_code == 2
    assert result.stderr.startswith("error: --base-url needs a model: give --model NAME")
    assert len(result.stderr.strip().splitlines()) == 1 and not (tmp_path / "r").exists()
    result = runner.invoke(app, ["bench", "--base-url", url, "--out", str(tmp_path / "b")])
    assert result.exit_code == 2 and result.stderr.startswith("error: --base-url needs --model")
    # a model from the environment is a model: the URL is used (no call here: --max-calls 0)
    monkeypatch.setenv("LAN2CB_MODEL", "my-model")
    out = tmp_path / "env"
    flags = ["--base-url", url, "--max-calls", "0", "--no-gif", "--out", str(out)]
    result = runner.invoke(app, ["run", mission, *flags])
    assert result.exit_code == 1, result.output
    assert "with my-model" in result.stdout and "--base-url needs" not in result.output
    assert json.loads((out / "result.json").read_text())["stop_reason"] == "budget"


def test_world_with_a_mission_is_refused(tmp_path: Path) -> None:
    folder = MISSIONS / "A01_visit_gather_enclose"
    for mission in (folder, folder / "mission.yaml"):
        result = runner.invoke(
            app, ["run", str(mission), "--world", str(demo_world_path()), "--out", str(tmp_path)]
        )
        assert result.exit_code == 2
        assert result.stderr.strip() == (
            f"error: {mission}: --world is only for a plain-text mission (.txt, .md); a mission "
            "folder or mission.yaml has its own world"
        )


def _bench_plan(*flags: str, out: Path) -> tuple[int, str]:
    """Plan a bench without running any mission (--max-cost 0 starts none)."""
    result = runner.invoke(
        app,
        ["bench", str(MISSIONS), "--template", "on", "--max-cost", "0", "--out", str(out), *flags],
    )
    return result.exit_code, result.output


def test_bench_only_takes_several_ids(tmp_path: Path) -> None:
    code, output = _bench_plan("--only", "A02", "--only", "B05", out=tmp_path / "a")
    assert "benchmark: 2 missions x 1 configuration x" in output, output
    code, output = _bench_plan("--only", "A02, B05,C0", out=tmp_path / "b")
    expected = 2 + sum(1 for p in MISSIONS.iterdir() if p.name.startswith("C0"))
    assert f"benchmark: {expected} missions x" in output, output
    code, output = _bench_plan("--only", "A02,Z99", "--only", "nothing", out=tmp_path / "c")
    assert code == 2
    assert output.strip().splitlines() == [
        f"error: {MISSIONS}: --only 'Z99' matches no mission id",
        f"error: {MISSIONS}: --only 'nothing' matches no mission id",
    ]


def test_bench_refuses_an_output_folder_another_bench_uses(tmp_path: Path) -> None:
    import os

    from lan2cb.runtime.folder import RunLock

    out = tmp_path / "bench"
    with RunLock(out, "benchmark"):
        code, output = _bench_plan("--only", "A02", out=out)
    assert code == 2
    [line] = output.strip().splitlines()[-1:]
    assert line.startswith(f"error: {out}: another lan2cb benchmark (process {os.getpid()}")
    code, output = _bench_plan("--only", "A02", out=out)  # free again
    assert "benchmark: 1 mission x" in output and not (out / ".lock").exists()


def test_an_interrupted_bench_run_is_not_done(tmp_path: Path) -> None:
    from lan2cb.bench.runner import Config, is_done, plan_jobs

    [job] = plan_jobs([MISSIONS / "A02_charging_pads_return"], [Config(None, True)], 1, tmp_path)
    job.out.mkdir(parents=True)
    assert not is_done(job)
    (job.out / "result.json").write_text(json.dumps({"stop_reason": "interrupted"}))
    assert not is_done(job)  # a rerun runs it again
    (job.out / "result.json").write_text(json.dumps({"stop_reason": "max_time"}))
    assert is_done(job)


def test_a_bench_run_whose_fault_decided_the_outcome_is_a_failure(tmp_path: Path) -> None:
    """As for lan2cb run's exit status: the oracle's success does not count when a unit's fault
    decided the outcome (a node failed because its unit faulted)."""
    from lan2cb.bench.runner import Config, plan_jobs, summary

    [job] = plan_jobs([MISSIONS / "A02_charging_pads_return"], [Config(None, True)], 1, tmp_path)
    job.out.mkdir(parents=True)
    record = {"stop_reason": "mission_finished", "success": True, "verdict": "all pads visited"}
    (job.out / "result.json").write_text(json.dumps(record))
    assert summary(job)["success"] is True
    (job.out / "result.json").write_text(json.dumps({**record, "fault_decided": True}))
    row = summary(job)
    assert row["success"] is False
    assert row["verdict"] == "a unit's fault decided the outcome (all pads visited)"


def test_run_refuses_a_bad_time_limit_or_condition_period(tmp_path: Path) -> None:
    mission = str(MISSIONS / "A02_charging_pads_return")
    cases = (
        (["--max-time", "-5"], "--max-time must be more than 0 seconds, got -5"),
        (["--max-time", "0"], "--max-time must be more than 0 seconds, got 0"),
        (["--condition-every", "0"], "--condition-every"),
    )
    for i, (flags, reason) in enumerate(cases):
        out = tmp_path / f"run{i}"
        result = runner.invoke(app, ["run", mission, "--out", str(out), *flags])
        assert result.exit_code == 2, (flags, result.output)
        assert reason in result.output
        assert "Traceback" not in result.output
        assert not (out / "result.json").exists()


# ---------------------------------------------------------------- faults decide the outcome

FAULT_TREE = {
    "idx": 0, "node_type": "Sequence", "task_name": "mission",
    "children": [{"idx": 1, "node_type": "Action", "task_name": "line up",
                  "action_type": "visit_points", "robot_ids": [0, 1, 2]}],
}  # fmt: skip
RAISES = "def execute(state, lib, memory):\n    return {0: lib.commands.go_to((1 / 0, 0.0))}\n"
SPINS = """def execute(state, lib, memory):
    if memory.get("called"):
        while True:
            pass
    memory["called"] = True
    return {0: lib.commands.hold(), 1: lib.commands.hold(), 2: lib.commands.hold()}
"""


def _fault_mission(root: Path, world_data: dict, execute: str) -> Path:
    """A mission folder with a hand-written plan: one action whose ``finished`` checks
    command_done, and a mission unit that fires once that action has ended either way."""
    plan = root / "plan"
    plan.mkdir(parents=True)
    mission = {"id": "faulty", "category": "A", "description": "line up", "world": world_data,
               "limits": {"max_time": 5}}  # fmt: skip
    (root / "mission.yaml").write_text(yaml.safe_dump(mission))
    (plan / "bt.json").write_text(json.dumps(FAULT_TREE))
    (plan / "node1_execute.py").write_text(execute)
    (plan / "node1_finished.py").write_text(
        "def finished(state, memory):\n"
        "    return all(state.robot(i).command_done for i in (0, 1, 2))\n"
    )
    (plan / "mission_finished.py").write_text(
        "def mission_finished(state, memory):\n    return state.node(1).finished_at is not None\n"
    )
    return root


@pytest.mark.parametrize(
    ("execute", "error", "line"), [(RAISES, "ZeroDivisionError", 2), (SPINS, "Timeout", None)],
    ids=["raises", "spins"],
)  # fmt: skip
def test_a_fault_that_decides_the_outcome_is_named_and_exits_1(
    tmp_path: Path, world_data: dict, execute: str, error: str, line: int | None
) -> None:
    folder = _fault_mission(tmp_path / "mission", world_data, execute)
    out = tmp_path / "run"
    result = runner.invoke(app, ["run", str(folder), "--no-gif", "--out", str(out)])
    assert result.exit_code == 1, result.output
    lines = result.output.splitlines()
    # mission_finished fired, but on a node that failed: the run does not count as a success
    assert any(x.startswith("mission finished after") and "faults 1" in x for x in lines)
    assert any(x.startswith("node 1 failed at ") and f"node1.execute faulted: {error}: " in x
               for x in lines), result.output  # fmt: skip
    (fault,) = [x.strip() for x in lines if x.strip().startswith("fault: ")]
    assert fault.startswith("fault: node1.execute at ") and f": {error}: " in fault
    assert fault.endswith("; node 1 failed")
    if line is not None:
        assert fault.endswith(f"(line {line}); node 1 failed")
    assert "a unit fault decided the outcome" in result.output
    record = json.loads((out / "result.json").read_text())
    assert record["mission_finished"] is True and record["fault_decided"] is True
    assert record["final_statuses"]["1"] == "Failure"
    assert [(f["unit"], f["error"]) for f in record["fault_list"]] == [("node1.execute", error)]


def test_fault_lines_are_bounded() -> None:
    from lan2cb.runtime.outcome import FaultRecord, fault_lines

    faults = [
        FaultRecord(
            f"node{i}.execute", i, "execute", "KeyError", "x" * 5000, 0.5, f"node {i} failed"
        )
        for i in range(13)
    ]
    lines = fault_lines([f.to_data() for f in faults])
    assert len(lines) == 11 and lines[-1] == "... and 3 more faults (session.jsonl has every one)"
    assert lines[0].startswith("fault: node0.execute at 0.50 s: KeyError: xxx")
    assert lines[0].endswith("...; node 0 failed") and len(lines[0]) < 320
    assert len(faults[0].to_data()["message"]) < 1100  # result.json keeps a bounded message


# ---------------------------------------------------------------- terminal-unsafe text is escaped

NASTY = "\x1b[2Jboom\x07\u202e"
NASTY_SHOWN = r"\x1b[2Jboom\x07\u202e"
RAW_CONTROLS = ("\x1b", "\x07", "\u202e", "\x00", "\x9b")


def test_terminal_safe_escapes_controls_and_keeps_text() -> None:
    from lan2cb.textsafe import terminal_safe

    assert terminal_safe(NASTY) == NASTY_SHOWN
    assert terminal_safe("a\x00b\x7f\x9b\u2066\u2028\ufeff\U000e0041") == (
        r"a\x00b\x7f\x9b\u2066\u2028\ufeff\U000e0041"
    )
    kept = "line 1\n\tcafé — 東京 👩\u200d💻 C:\\path\\x1b"  # text, emoji, backslashes: as they are
    assert terminal_safe(kept) == kept
    assert terminal_safe(terminal_safe(NASTY)) == NASTY_SHOWN  # escaping twice changes nothing


def test_a_unit_error_with_terminal_controls_is_shown_escaped(
    tmp_path: Path, world_data: dict
) -> None:
    # the unit's source holds Python escapes; the message it raises holds the raw controls
    execute = f'def execute(state, lib, memory):\n    raise ValueError("{NASTY_SHOWN}")\n'
    folder = _fault_mission(tmp_path / "mission", world_data, execute)
    out = tmp_path / "run"
    result = runner.invoke(app, ["run", str(folder), "--plan", "--no-gif", "--out", str(out)])
    assert result.exit_code == 1, result.output
    for raw in RAW_CONTROLS:
        assert raw not in result.output
    lines = result.output.splitlines()
    live = [x for x in lines if x.startswith("node 1 failed at ")]
    fault = [x.strip() for x in lines if x.strip().startswith("fault: ")]
    assert len(live) == 1 and f"ValueError: {NASTY_SHOWN} (line 2)" in live[0]
    assert len(fault) == 1 and f"ValueError: {NASTY_SHOWN} (line 2)" in fault[0]
    html = (out / "report.html").read_text(encoding="utf-8")
    for raw in RAW_CONTROLS:
        assert raw not in html
    assert f"ValueError: {NASTY_SHOWN}" in html
    events = [json.loads(x) for x in (out / "session.jsonl").read_text().splitlines()]
    assert [e["message"] for e in events if e["event"] == "fault"] == [NASTY]  # the exact text
    record = json.loads((out / "result.json").read_text())
    assert record["fault_list"][0]["message"] == f"{NASTY} (line 2)"


def test_bad_input_lines_are_terminal_safe(tmp_path: Path) -> None:
    bad = tmp_path / "evil\x1b[31m\u202e.yaml"
    result = runner.invoke(app, ["validate", str(bad)])
    assert result.exit_code == 2
    assert "\x1b" not in result.stderr and "\u202e" not in result.stderr
    assert r"evil\x1b[31m\u202e.yaml: file not found" in result.stderr


@pytest.mark.parametrize(("content", "reason"), [
    (b"visit region 0 \xff\xfe\n", "not UTF-8 text (byte 0xff)"),
    (None, "--world is only for a plain-text mission"),  # a folder: a mission folder
])  # fmt: skip
def test_a_plain_text_mission_that_cannot_be_read_is_one_line(
    tmp_path: Path, content: bytes | None, reason: str
) -> None:
    mission = tmp_path / "mission.txt"
    if content is None:
        mission.mkdir()
    else:
        mission.write_bytes(content)
    out = tmp_path / "run"
    args = ["run", str(mission), "--world", str(demo_world_path()), "--out", str(out), "--no-gif"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output and reason in result.output
    assert not out.exists()
