"""When code is written: the whole tree in one call (the default, ``--code tree``) or one call per
batch of ready actions (the paper's, ``--code ready``); the scripted provider serves reference code
unit by unit, so one reference serves both; ``bench --code both`` compares them."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from lan2cb.cli import app
from lan2cb.llm import Message, Request, ScriptedProvider
from lan2cb.llm.codeblocks import code_blocks
from lan2cb.llm.scripted import load_script
from lan2cb.mission import load_mission
from lan2cb.planner.pipeline import PipelineOptions, run_mission
from lan2cb.runtime.session import read_session

DATASET = Path(__file__).resolve().parent.parent / "data" / "missions"
runner = CliRunner()

SEQUENCE = "A01_visit_gather_enclose"
"""Three actions in sequence: per batch, two code calls; whole tree, one."""
REPLAN = "C05_advance_line_minefield"
"""A trigger fires and the replan adds nodes."""


def _code_requests(folder: Path) -> list[dict]:
    return [
        e
        for e in read_session(folder / "session.jsonl")
        if e["event"] == "llm" and e["stage"] in ("code", "repair_code")
    ]


def _run(mission: str, out: Path, code: str) -> dict:
    _, record = run_mission(
        load_mission(DATASET / mission),
        ScriptedProvider(DATASET / mission / "reference.yaml"),
        out,
        options=PipelineOptions(code=code),  # type: ignore[arg-type]
        oracle=DATASET / mission / "oracle.py",
        gif=False,
    )
    return record


def test_the_whole_tree_is_coded_in_one_call(tmp_path: Path) -> None:
    record = _run(SEQUENCE, tmp_path / "tree", "tree")
    assert record["success"] is True and record["code"] == "tree"
    calls = _code_requests(tmp_path / "tree")
    assert len(calls) == 1
    tree = json.loads((tmp_path / "tree" / "plan" / "bt.json").read_text())
    actions = sorted(n["idx"] for n in _walk(tree) if n["node_type"] == "Action")
    assert sorted(calls[0]["request"]["meta"]["nodes"]) == actions
    prompt = calls[0]["request"]["messages"][-1]["content"]
    assert prompt.startswith("Write the code units of the action nodes listed at the end, all now")
    assert "tried once on the current state first" in prompt
    # every later node's units are deployed from that one call, and the run still works
    deploys = [
        e for e in read_session(tmp_path / "tree" / "session.jsonl") if e["event"] == "deploy"
    ]
    assert {e["node"] for e in deploys if e["node"] is not None} == set(actions)


def test_per_batch_calls_as_in_the_paper(tmp_path: Path) -> None:
    tree = _run(SEQUENCE, tmp_path / "tree", "tree")
    ready = _run(SEQUENCE, tmp_path / "ready", "ready")
    assert ready["success"] is True and ready["code"] == "ready"
    calls = _code_requests(tmp_path / "ready")
    assert len(calls) == 2
    assert all("that start now" in c["request"]["messages"][-1]["content"] for c in calls)
    assert ready["llm"]["calls"] == tree["llm"]["calls"] + 1
    assert ready["llm"]["input_tokens"] > tree["llm"]["input_tokens"]


def test_after_a_replan_only_new_nodes_are_coded(tmp_path: Path) -> None:
    record = _run(REPLAN, tmp_path / "run", "tree")
    assert record["success"] is True and record["replans"] == 1
    calls = _code_requests(tmp_path / "run")
    assert len(calls) == 2
    events = list(read_session(tmp_path / "run" / "session.jsonl"))
    replan = next(e for e in events if e["event"] == "replan")
    before = {n["idx"] for n in _walk(next(e for e in events if e["event"] == "run_start")["tree"])}
    assert set(calls[1]["request"]["meta"]["nodes"]).isdisjoint(
        before
    )  # no old node is written again
    new = {n["idx"] for n in _walk(replan["tree"]) if n["node_type"] == "Action"} - before
    assert set(calls[1]["request"]["meta"]["nodes"]) == new


def test_a_later_nodes_unit_that_fails_on_the_start_state_is_repaired(tmp_path: Path) -> None:
    """A unit of a node that starts later is tried on the start state: if it fails there, it
    goes back to the model before the run, with the reason."""
    responses = load_script(DATASET / SEQUENCE / "reference.yaml")[1]
    code = [t for s, t in responses if s == "code"]
    last = max(b.node for t in code for b in code_blocks(t) if b.node is not None)
    bad = (f"```python\n# node {last} finished\ndef finished(state, memory):\n"
           "    return 1 / 0\n```\n")  # fmt: skip
    script = [(s, t) for s, t in responses if s != "code"]
    script += [("code", bad + code[0]), *[("code", t) for t in code[1:]]]
    script.append(("repair_code", "\n".join(
        f"```python\n{b.source}```" for t in code for b in code_blocks(t)
        if b.node == last and b.kind == "finished")))  # fmt: skip
    _, record = run_mission(
        load_mission(DATASET / SEQUENCE), ScriptedProvider.from_responses(script),
        tmp_path / "run", oracle=DATASET / SEQUENCE / "oracle.py", gif=False,
    )  # fmt: skip
    assert record["success"] is True
    assert (record["llm"]["errors"], record["llm"]["repairs"]) == (1, 1)
    rejected = [
        e for e in read_session(tmp_path / "run" / "session.jsonl") if e["event"] == "rejected"
    ]
    assert [(e["unit"], e["cause"]) for e in rejected] == [(f"node{last}.finished", "dry_run")]
    assert "ZeroDivisionError" in rejected[0]["reason"]
    # the repair repeats the failing node's accepted units and the failing one, not the answer
    repair = _code_requests(tmp_path / "run")[1]["request"]["messages"]
    answer, feedback = repair[-2]["content"], repair[-1]["content"]
    assert answer.endswith("they are not repeated here)")
    assert f"# node {last} execute" in answer and "def finished" not in answer
    assert [b.node for b in code_blocks(answer)] == [last]
    assert "return 1 / 0" in feedback and "ZeroDivisionError" in feedback


def test_the_scripted_provider_serves_code_unit_by_unit() -> None:
    first = "```python\n# node 1 execute\ndef execute(state, lib, memory):\n    return {}\n```\n"
    first += (
        "```python\n# mission_finished\ndef mission_finished(state, memory):\n    return False\n```"
    )
    second = "```python\n# node 2 execute\ndef execute(state, lib, memory):\n    return {0: 1}\n```"
    provider = ScriptedProvider.from_responses(
        [("code", first), ("code", "not code at all"), ("code", second)]
    )
    ask = (Message("user", "x"),)
    both = provider.complete(Request("code", ask, meta={"units": [[2, "execute"], [1, "execute"]]}))
    assert [(b.node, b.kind) for b in code_blocks(both.text)] == [(2, "execute"), (1, "execute")]
    assert provider.remaining("code") == 2  # the mission block is left, and the prose
    mission = provider.complete(Request("code", ask, meta={"units": [[None, "mission_finished"]]}))
    assert [b.kind for b in code_blocks(mission.text)] == ["mission_finished"]
    assert provider.complete(Request("code", ask)).text == "not code at all"  # no meta: in order
    assert provider.remaining() == 0


@pytest.mark.parametrize("args", [["run", str(DATASET / SEQUENCE), "--code", "all"],
                                  ["bench", "--code", "tree,ready"]])  # fmt: skip
def test_a_bad_code_mode_is_one_line(tmp_path: Path, args: list[str]) -> None:
    result = runner.invoke(app, [*args, "--out", str(tmp_path / "out")])
    assert result.exit_code == 2
    assert "--code takes" in result.output and "Traceback" not in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_bench_compares_the_two_modes(tmp_path: Path) -> None:
    out = tmp_path / "bench"
    result = runner.invoke(app, ["bench", str(DATASET), "--only", "B02", "--template", "on",
                                 "--code", "both", "--out", str(out)])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "1 mission x 2 configurations" in result.output
    table = json.loads((out / "bench.json").read_text())
    overall = {e["config"]: e for e in table["entries"] if e["category"] == "overall"}
    assert set(overall) == {"reference-template", "reference-template-ready"}
    assert overall["reference-template"]["code"] == "tree"
    assert overall["reference-template-ready"]["code"] == "ready"
    assert all(e["success_rate"] == 1.0 for e in overall.values())
    markdown = (out / "bench.md").read_text()
    assert "| Code |" in markdown and "| ready |" in markdown


def _walk(node: dict) -> list[dict]:
    return [node, *[n for c in node.get("children", []) for n in _walk(c)]]
