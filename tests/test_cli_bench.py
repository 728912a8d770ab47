"""``lan2cb bench`` on the command line: its progress lines off a terminal, what a rerun skips,
its last line, its choice options and its plurals (through typer's CliRunner, whose output is not
a terminal)."""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from lan2cb.cli import app

runner = CliRunner()

MISSIONS = Path(__file__).resolve().parent.parent / "data" / "missions"
SMALL = "B03_star_hold"  # one of the quickest missions to run with its reference responses
CONFIG = "reference-template"  # --template on, the missions' reference responses


def _bench(out: Path, *flags: str, env: dict[str, str] | None = None) -> tuple[int, list[str]]:
    result = runner.invoke(
        app, ["bench", str(MISSIONS), "--template", "on", "--out", str(out), *flags], env=env
    )
    assert "Traceback" not in result.output, result.output
    return result.exit_code, result.output.strip().splitlines()


def _wrote(out: Path) -> str:
    return f"wrote {out / 'bench.json'}, {out / 'bench.md'}, {out / 'index.html'}"


def _finish(out: Path, mission: str, run: int, success: bool = True) -> None:
    """A finished run's result.json, as a bench that ran it leaves it (a rerun skips it)."""
    folder = out / CONFIG / mission / f"run{run}"
    folder.mkdir(parents=True)
    record = {"stop_reason": "mission_finished", "success": success, "verdict": "held"}
    (folder / "result.json").write_text(json.dumps(record), encoding="utf-8")


def test_bench_off_a_terminal_prints_a_line_per_run_and_a_rerun_says_what_it_skipped(
    tmp_path: Path,
) -> None:
    out = tmp_path / "bench"
    code, lines = _bench(out, "--only", SMALL)
    assert code == 0, lines
    assert lines[0].startswith(
        "benchmark: 1 mission x 1 configuration x 1 run = 1 run with the reference responses"
    ), lines
    assert lines[0].endswith(", 1 at a time"), lines
    progress = [x for x in lines if x.startswith("bench: ")]
    assert len(progress) == 1, lines
    pattern = (
        rf"bench: 1/1 run done \(1 succeeded, 0 failed\), \d+\.\d s: {SMALL} {CONFIG} run1 success"
    )
    assert re.fullmatch(pattern, progress[0]), progress
    assert lines[-1] == f"1/1 run succeeded; {_wrote(out)}", lines
    for name in ("bench.json", "bench.md", "index.html"):
        assert (out / name).is_file(), name
    # the same command again: nothing to run, and it says so
    code, lines = _bench(out, "--only", SMALL)
    assert code == 0, lines
    assert lines[1] == f"skipped 1 finished run (already in {out})", lines
    assert not any(x.startswith("bench: ") for x in lines), lines
    assert lines[-1] == f"1/1 run succeeded; {_wrote(out)}", lines


def test_a_rerun_counts_the_finished_runs_it_skips_and_its_last_line_names_every_file(
    tmp_path: Path,
) -> None:
    """--max-cost 0 starts no run: only the two finished ones count."""
    out = tmp_path / "bench"
    mission = "A02_charging_pads_return"
    _finish(out, mission, 1)
    _finish(out, mission, 2, success=False)
    code, lines = _bench(out, "--only", mission, "--runs", "3", "--max-cost", "0")
    assert code == 1, lines  # a run not started: not every run succeeded
    assert lines == [
        "benchmark: 1 mission x 1 configuration x 3 runs = 3 runs with the reference responses "
        "(fixtures, not a model's score), 1 at a time",
        f"skipped 2 finished runs (already in {out})",
        "stopped early: 1 run not started (cost cap)",
        f"1/2 runs succeeded; {_wrote(out)}",
    ]
    assert len(json.loads((out / "bench.json").read_text())["runs"]) == 2


@pytest.mark.parametrize(
    ("flags", "line"),
    [
        (["--template", "maybe"], "error: --template takes on, off or both, got 'maybe'"),
        (["--faithful", "yes"], "error: --faithful takes on, off or both, got 'yes'"),
        (["--code", "all"], "error: --code takes tree, ready or both, got 'all'"),
    ],
    ids=["template", "faithful", "code"],
)
def test_bench_refuses_a_wrong_choice_in_one_line(
    tmp_path: Path, flags: list[str], line: str
) -> None:
    out = tmp_path / "bench"
    result = runner.invoke(app, ["bench", str(MISSIONS), "--out", str(out), *flags])
    assert result.exit_code == 2, result.output
    assert result.stderr.strip().splitlines() == [line]
    assert "Traceback" not in result.output and not out.exists()


def test_bench_help_shows_the_choices_of_its_options() -> None:
    result = runner.invoke(app, ["bench", "--help"], env={"COLUMNS": "80", "TERMINAL_WIDTH": "80"})
    assert result.exit_code == 0, result.output
    rows = {}
    for line in result.output.splitlines():
        found = re.match(r"[│| ]*(--[a-z-]+)\s+(\S+)", line)
        if found:
            rows[found[1]] = found[2]
    assert rows["--template"] == "on|off|both", rows
    assert rows["--faithful"] == "on|off|both", rows
    assert rows["--code"] == "tree|ready|both", rows
    assert "<str>" not in result.output and "<list[str]>" not in result.output, result.output


def test_bench_failure_lines_name_the_reason_on_one_line() -> None:
    from lan2cb.cli.bench import _outcome, _Totals

    totals = _Totals(3)
    failed = {"mission": "A02", "config": CONFIG, "run": 2, "success": False,
              "verdict": "2 of 3 pads\nvisited " + "x" * 300}  # fmt: skip
    totals.add({"success": True})
    totals.add(failed)
    line = totals.line(failed)
    assert re.match(
        rf"bench: 2/3 runs done \(1 succeeded, 1 failed\), \d+\.\d s: A02 {CONFIG} run2 "
        r"failure: 2 of 3 pads visited x+\.\.\.$",
        line,
    ), line
    assert len(_outcome(failed)) < 220
    assert _outcome({"success": False, "stop_reason": "interrupted"}) == "interrupted"
    error = {"success": False, "error": True, "verdict": "BrokenProcessPool"}
    assert _outcome(error) == "error: BrokenProcessPool"


def _fake_runs(monkeypatch: pytest.MonkeyPatch, outcomes: list[bool]) -> None:
    """Make bench's runs instant: each job "ends" with the next outcome (success or failure)."""
    import lan2cb.bench.runner

    def execute_jobs(jobs: list[Any], **kwargs: Any) -> Iterator[dict[str, Any]]:
        for job, ok in zip(jobs, outcomes, strict=False):
            rec = {"mission": job.mission.name, "category": "B", "config": job.config.name,
                   "run": job.run, "success": ok, "cost_usd": 0.0, "folder": str(job.out),
                   "verdict": "all robots held" if ok else "robot 3 left\nthe star"}  # fmt: skip
            if kwargs.get("on_done") is not None:
                kwargs["on_done"](rec)
            yield rec

    monkeypatch.setattr(lan2cb.bench.runner, "execute_jobs", execute_jobs)


def test_bench_lines_count_failures_and_a_forced_color_is_no_terminal(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """FORCE_COLOR (often set for a CI log) makes rich take the output for a terminal; bench still
    prints lines there, not a progress bar redrawn into the log."""
    _fake_runs(monkeypatch, [True, False])
    out = tmp_path / "bench"
    code, lines = _bench(out, "--only", SMALL, "--runs", "2", env={"FORCE_COLOR": "1"})
    assert code == 1, lines
    progress = [re.sub(r", \d+\.\d s: ", ", T s: ", x) for x in lines if x.startswith("bench: ")]
    assert progress == [
        f"bench: 1/2 runs done (1 succeeded, 0 failed), T s: {SMALL} {CONFIG} run1 success",
        f"bench: 2/2 runs done (1 succeeded, 1 failed), T s: {SMALL} {CONFIG} run2 failure: "
        "robot 3 left the star",
    ], lines
    assert lines[-1] == f"1/2 runs succeeded; {_wrote(out)}", lines


def test_bench_on_a_terminal_shows_the_progress_bar_not_lines(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _fake_runs(monkeypatch, [True, True])
    out = tmp_path / "bench"
    env = {"TTY_INTERACTIVE": "1", "COLUMNS": "120"}  # rich's switch: draw as on a terminal
    code, lines = _bench(out, "--only", SMALL, "--runs", "2", env=env)
    assert code == 0, lines
    text = "\n".join(lines)
    assert "bench: " not in text, text  # no plain progress line
    assert "/2 runs" in text, text  # the bar's counter
    assert lines[-1].endswith(f"2/2 runs succeeded; {_wrote(out)}"), lines
