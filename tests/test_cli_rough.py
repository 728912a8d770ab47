"""The rough edges of ``lan2cb run``, ``demo``, ``replay`` and the help (issue 23): what run says
while it is otherwise quiet and its whole wall time, demo's --out/--force, replay's LLM line,
counts in messages, the help at 80 columns and run's ``--template on|off`` / ``--faithful on|off``.
"""

from __future__ import annotations

import io
import json
import re
from pathlib import Path
from typing import Any

import pytest
from rich.console import Console
from typer.main import get_command
from typer.testing import CliRunner

from lan2cb.cli import app
from lan2cb.demo import demo_world_path

runner = CliRunner()
MISSIONS = Path(__file__).resolve().parent.parent / "data" / "missions"
A01 = MISSIONS / "A01_visit_gather_enclose"


@pytest.fixture(scope="module")
def reference_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """A01 with its reference responses, half a simulated second, GIF drawn: the run folder
    and what the command printed."""
    out = tmp_path_factory.mktemp("rough") / "a01"
    result = runner.invoke(app, ["run", str(A01), "--max-time", "0.5", "--out", str(out)])
    assert result.exit_code in (0, 1), result.output
    return out, result.stdout


# ---------------------------------------------------------------- what run says, and its wall time


def test_run_says_what_it_does_before_planning_and_before_the_gif(
    reference_run: tuple[Path, str],
) -> None:
    _, output = reference_run
    lines = output.splitlines()
    steps = [
        "loading the mission...",
        "starting the sandbox worker...",
        "LLM call 1: standardise...",
        "simulating...",
        "drawing replay.gif...",
    ]
    at = [lines.index(step) for step in steps]  # each a line of its own (not a terminal)
    assert at == sorted(at), output
    verdict = lines.index("drawing replay.gif...")
    assert any(line.startswith("stopped: max_time") for line in lines[verdict:]), output


def test_the_verdict_line_gives_the_whole_commands_wall_time(
    reference_run: tuple[Path, str],
) -> None:
    _, output = reference_run
    [line] = [x for x in output.splitlines() if x.startswith("stopped: max_time")]
    found = re.search(
        r"\((\d+) ticks, simulation ([\d.]+) s wall\); faults 0, replans 0; command ([\d.]+) s wall$",
        line,
    )
    assert found, line
    # the command's time holds the simulation's, the sandbox start-up and the GIF
    assert float(found[3]) >= float(found[2]), line


# ---------------------------------------------------------------- replay calls no LLM


def test_replay_says_no_llm_was_called(reference_run: tuple[Path, str], tmp_path: Path) -> None:
    run_dir, _ = reference_run
    recorded = json.loads((run_dir / "result.json").read_text())["llm"]
    result = runner.invoke(app, ["replay", str(run_dir), "--out", str(tmp_path / "again")])
    assert result.exit_code == 0, result.output
    expected = (
        f"LLM: none called (replayed; the recorded run made {recorded['calls']} calls, "
        f"${recorded['cost_usd']:.4f})"
    )
    assert expected in result.stdout.splitlines(), result.stdout
    assert "LLM: 4 calls" not in result.stdout and "tokens" not in result.stdout
    assert "; command " in result.stdout


# ---------------------------------------------------------------- demo: --out and --force as run


def test_demo_refuses_a_non_empty_out_without_force(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    flags = ["demo", "--out", str(out), "--max-time", "0.3"]
    first = runner.invoke(app, flags)
    assert first.exit_code == 1, first.output  # not finished in 0.3 s, but written
    assert {p.name for p in out.iterdir()} == {"demo.png", "trajectory.npz", "result.json"}
    before = (out / "trajectory.npz").stat().st_mtime_ns
    again = runner.invoke(app, flags)
    assert again.exit_code == 2
    assert (
        again.stderr.strip()
        == f"error: {out}: the run folder is not empty (use --force to replace it)"
    )
    assert (out / "trajectory.npz").stat().st_mtime_ns == before  # nothing simulated or written
    forced = runner.invoke(app, [*flags, "--force"])
    assert forced.exit_code == 1, forced.output
    assert json.loads((out / "result.json").read_text())["total"] == 10
    (out / "notes.txt").write_text("mine")  # a file no lan2cb command writes: never deleted
    refused = runner.invoke(app, [*flags, "--force"])
    assert refused.exit_code == 2 and "holds notes.txt, which no run writes" in refused.stderr
    assert (out / "notes.txt").read_text() == "mine"


def test_demo_by_default_writes_a_new_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "runs" / "demo").mkdir(parents=True)
    (tmp_path / "runs" / "demo" / "demo.png").write_bytes(b"an older picture")
    result = runner.invoke(app, ["demo", "--max-time", "0.3"])
    assert result.exit_code == 1, result.output
    [made] = [p for p in (tmp_path / "runs").iterdir() if p.name != "demo"]
    assert made.name.startswith("demo-") and (made / "demo.png").is_file()
    assert (tmp_path / "runs" / "demo" / "demo.png").read_bytes() == b"an older picture"
    assert "1 objects" not in result.stdout and "10 objects in region 0" in result.stdout


# ---------------------------------------------------------------- counts


def test_plural_and_counts() -> None:
    from lan2cb.wording import counts, plural

    assert plural(1, "obstacle") == "1 obstacle" and plural(0, "obstacle") == "0 obstacles"
    assert plural(2, "shield intervention") == "2 shield interventions"
    assert plural(3, "box") == "3 boxes" and plural(2, "entry", "entries") == "2 entries"
    assert counts([(2, "robot"), (0, "object")]) == "2 robots"
    assert counts([(1, "robot"), (1, "object")]) == "1 robot and 1 object"
    assert counts([(0, "robot")], empty="nothing") == "nothing"


def test_validate_counts_one_of_a_thing(tmp_path: Path) -> None:
    result = runner.invoke(app, ["validate", str(demo_world_path())])
    assert result.exit_code == 0, result.output
    assert "2 regions, 1 obstacle" in result.stdout and "1 obstacles" not in result.stdout


def test_the_end_of_a_run_counts_one_call_and_one_tick() -> None:
    from lan2cb.cli.common import _report

    record = {
        "mission_finished": True, "sim_time_s": 0.05, "ticks": 1, "wall_s": 0.01, "faults": 0,
        "replans": 0,
        "llm": {"calls": 1, "input_tokens": 10, "output_tokens": 5, "cost_usd": 0.001,
                "errors": 0, "repairs": 0},
    }  # fmt: skip
    buffer = io.StringIO()
    _report(Console(file=buffer, width=300), record, Path("runs/x"))
    text = buffer.getvalue()
    assert "(1 tick, simulation 0.0 s wall)" in text, text
    assert "LLM: 1 call, 10 input + 5 output tokens" in text, text


# ---------------------------------------------------------------- the help


def _commands(group: Any, path: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    """Every command and subcommand of a (typer) group, as the words that name it."""
    found = []
    for name, command in group.commands.items():
        found.append((*path, name))
        if hasattr(command, "commands"):
            found += _commands(command, (*path, name))
    return found


def test_every_help_wraps_at_80_columns_and_shows_no_bool_type() -> None:
    commands = [(), *_commands(get_command(app))]
    assert ("run",) in commands and ("fleet", "serve") in commands
    for path in commands:
        result = runner.invoke(app, [*path, "--help"], env={"COLUMNS": "80"})
        assert result.exit_code == 0, (path, result.output)
        text = result.stdout
        assert "<bool>" not in text, (path, text)
        assert "…" not in text and "..." not in text.replace("[ARGS]...", ""), (path, text)
        assert max(len(line) for line in text.splitlines()) <= 80, (path, text)
    run_help = runner.invoke(app, ["run", "--help"], env={"COLUMNS": "80"}).stdout
    assert "lib.<pack>.<member>;" in run_help
    assert re.search(r"--template on\|off\s", run_help) and re.search(
        r"--faithful on\|off\s", run_help
    )


# ---------------------------------------------------------------- --template / --faithful on|off


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--template", "maybe"], "error: --template takes on or off, got 'maybe'"),
        (["--faithful=yes"], "error: --faithful takes on or off, got 'yes'"),
    ],
)
def test_a_wrong_on_off_value_is_one_line(tmp_path: Path, flags: list[str], message: str) -> None:
    result = runner.invoke(app, ["run", str(A01), *flags, "--out", str(tmp_path / "r")])
    assert result.exit_code == 2
    assert result.stderr.strip() == message
    assert not (tmp_path / "r").exists()


def test_old_spellings_are_rewritten_with_a_note() -> None:
    from lan2cb.cli.common import new_spellings

    notes: list[str] = []
    options = ("--template", "--faithful")
    mission = str(A01)  # an existing path after a bare flag is the argument, not its value
    assert new_spellings(["--faithful", mission, "--no-template"], options, notes.append) == [
        "--faithful", "on", mission, "--template", "off",
    ]  # fmt: skip
    assert notes == [
        "note: --faithful without a value is deprecated; write --faithful on",
        "note: --no-template is deprecated; write --template off",
    ]
    notes.clear()
    assert new_spellings([mission, "--template", "--seed", "3", "--faithful"], options, notes.append) == [
        mission, "--template", "on", "--seed", "3", "--faithful", "on",
    ]  # fmt: skip
    assert len(notes) == 2
    notes.clear()
    kept = [mission, "--template", "off", "--faithful=on", "--", "--no-template"]
    assert new_spellings(kept, options, notes.append) == kept and notes == []


@pytest.mark.parametrize(
    "flags",
    [["--template", "off", "--faithful", "on"], ["--no-template", "--faithful"]],
    ids=["new", "old"],
)
def test_run_takes_both_spellings(tmp_path: Path, flags: list[str]) -> None:
    out = tmp_path / "r"
    result = runner.invoke(
        app, ["run", str(A01), *flags, "--max-calls", "0", "--no-gif", "--out", str(out)]
    )
    assert result.exit_code == 1, result.output  # the budget stops it before any call
    record = json.loads((out / "result.json").read_text())
    assert record["template"] is False and record["faithful"] is True
    notes = [line for line in result.stderr.splitlines() if "deprecated" in line]
    if flags[0] == "--no-template":
        assert notes == [
            "note: --no-template is deprecated; write --template off",
            "note: --faithful without a value is deprecated; write --faithful on",
        ]
    else:
        assert notes == []
