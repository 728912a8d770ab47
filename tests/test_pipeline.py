"""The LLM pipeline end to end: every dataset mission offline (reference responses), with and without
the template and in faithful mode; the same missions through the real openai SDK against the fake
server, with the same outcome and token counts; faults survived or ending cleanly."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from fake_openai import FakeOpenAI
from lan2cb.cli import app
from lan2cb.llm import ScriptedProvider, make_provider
from lan2cb.llm.scripted import load_script
from lan2cb.mission import load_mission
from lan2cb.planner.pipeline import run_mission
from lan2cb.runtime.session import read_session
from lan2cb.sandbox.limits import RunLimits

DATASET = Path(__file__).resolve().parent.parent / "data" / "missions"
MISSIONS = sorted(p.name for p in DATASET.iterdir() if (p / "mission.yaml").is_file())
ONE_PER_CATEGORY = [next(m for m in MISSIONS if m.startswith(c)) for c in "ABC"]
runner = CliRunner()


def result_of(out: Path) -> dict:
    return json.loads((out / "result.json").read_text())


@pytest.fixture(autouse=True)
def no_llm_configured(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("OPENAI_API_KEY", "LAN2CB_MODEL", "LAN2CB_BASE_URL", "LAN2CB_API_KEY"):
        monkeypatch.delenv(name, raising=False)


@pytest.mark.parametrize(
    "flags", [[], ["--no-template"], ["--faithful"]], ids=["template", "no-template", "faithful"]
)
@pytest.mark.parametrize("mission", MISSIONS)
def test_mission_succeeds_offline(mission: str, flags: list[str], tmp_path: Path) -> None:
    result = runner.invoke(
        app, ["run", str(DATASET / mission), "--out", str(tmp_path), "--no-gif", *flags]
    )
    assert result.exit_code == 0, result.output
    assert "No LLM configured: replaying the mission's reference responses" in result.output
    record = result_of(tmp_path)
    assert record["success"] is True, record.get("verdict")
    llm = record["llm"]
    # at least: dependencies, tree, one batch of code with the mission unit (+ standardise with the
    # template)
    assert llm["calls"] >= 3 + ("--no-template" not in flags)
    assert llm["input_tokens"] > 1000 and llm["output_tokens"] > 100
    assert llm["cost_usd"] > 0 and "reference" in llm["cost_basis"]
    assert record["template"] is ("--no-template" not in flags)
    stages = set(llm["by_stage"])
    assert ("standardise" in stages) is ("--no-template" not in flags)
    assert ("ready" in stages) is ("--faithful" in flags)
    exchanges = [e for e in read_session(tmp_path / "session.jsonl") if e["event"] == "llm"]
    assert len(exchanges) == llm["calls"]


def reference_exchanges(mission: str, tmp_path: Path) -> list[dict]:
    """The exchanges of an offline run (stage, reply text, usage), in call order."""
    out = tmp_path / "reference"
    run_mission(
        load_mission(DATASET / mission),
        ScriptedProvider(DATASET / mission / "reference.yaml"),
        out,
        gif=False,
    )
    return [e for e in read_session(out / "session.jsonl") if e["event"] == "llm"]


def live_provider(fake: FakeOpenAI, **kw: object):
    return make_provider(
        "openai/gpt-4.1", base_url=fake.base_url, timeout_s=kw.pop("timeout_s", 5.0),
        sleep=lambda _s: None, env={"OPENAI_API_KEY": "sk-test-key"}, **kw,
    )  # fmt: skip


@pytest.mark.parametrize("mission", ONE_PER_CATEGORY)
def test_live_provider_through_the_openai_sdk_matches_the_reference(
    mission: str, tmp_path: Path
) -> None:
    exchanges = reference_exchanges(mission, tmp_path)
    with FakeOpenAI() as fake:
        for e in exchanges:
            u = e["response"]["usage"]
            fake.add_reply(e["response"]["text"], usage=(u["input_tokens"], u["output_tokens"]))
        _, record = run_mission(
            load_mission(DATASET / mission), live_provider(fake), tmp_path / "live",
            oracle=DATASET / mission / "oracle.py", gif=False,
        )  # fmt: skip
        assert fake.pending == 0
        assert fake.requests[0].body["model"] == "gpt-4.1"
    reference = result_of(tmp_path / "reference")
    assert record["success"] is True
    assert record["ticks"] == reference["ticks"]
    assert record["final_statuses"] == reference["final_statuses"]
    assert record["llm"]["input_tokens"] == reference["llm"]["input_tokens"]
    assert record["llm"]["output_tokens"] == reference["llm"]["output_tokens"]
    assert record["llm"]["tokens_estimated"] is False
    assert record["model"] == "openai/gpt-4.1"


def serve(fake: FakeOpenAI, exchanges: list[dict], *, before: dict[int, list] | None = None,
          replace: dict[int, list[str]] | None = None) -> None:  # fmt: skip
    """Queue the reference replies; ``before[i]`` faults go before reply i, ``replace[i]`` texts
    are served instead of... before reply i (bad answers the pipeline must repair)."""
    for i, e in enumerate(exchanges):
        for fault in (before or {}).get(i, []):
            kind, *args = fault
            if kind == "error":
                fake.add_error(args[0], retry_after=args[1] if len(args) > 1 else None)
            else:
                fake.add_fault(kind, seconds=1.5)
        for bad in (replace or {}).get(i, []):
            fake.add_reply(bad, usage=(100, 50))
        fake.add_reply(e["response"]["text"], usage=(100, 50))


def test_transport_faults_are_survived(tmp_path: Path) -> None:
    mission = MISSIONS[0]
    exchanges = reference_exchanges(mission, tmp_path)
    faults = {
        0: [("error", 429, "2")],
        1: [("error", 500)],
        2: [("hang",)],
        3: [("drop",)],
        4: [("truncated",)],
    }
    with FakeOpenAI() as fake:
        serve(fake, exchanges, before=faults)
        _, record = run_mission(
            load_mission(DATASET / mission), live_provider(fake, timeout_s=0.5), tmp_path / "live",
            oracle=DATASET / mission / "oracle.py", gif=False,
        )  # fmt: skip
        assert fake.pending == 0
    assert record["success"] is True
    assert record["llm"]["calls"] == len(exchanges)


def test_bad_answers_are_repaired_and_counted(tmp_path: Path) -> None:
    mission = MISSIONS[0]
    exchanges = reference_exchanges(mission, tmp_path)
    stages = [e["stage"] for e in exchanges]
    tree_at, code_at = stages.index("tree"), stages.index("code")
    no_compile = "```python\n# node 2 execute\ndef execute(state, lib, memory)\n    return {}\n```"
    raises = "```python\n# node 2 execute\ndef execute(state, lib, memory):\n    return {0: lib.commands.go_to(state.region(9).centroid)}\n```"
    replace = {
        tree_at: ["I would build a sequence of two parallel tasks, as follows."],
        code_at: [no_compile, raises],
    }
    with FakeOpenAI() as fake:
        serve(fake, exchanges, replace=replace)
        _, record = run_mission(
            load_mission(DATASET / mission), live_provider(fake), tmp_path / "live",
            oracle=DATASET / mission / "oracle.py", gif=False,
        )  # fmt: skip
    assert record["success"] is True
    # the prose tree, and the code reply that failed to compile (all four units count: the reply
    # lacked three of them), then the unit that raised in the dry run
    assert record["llm"]["repairs"] == 3
    assert record["llm"]["errors"] >= 3
    events = list(read_session(tmp_path / "live" / "session.jsonl"))
    repair_stages = [
        e["stage"] for e in events if e["event"] == "llm" and e["stage"].startswith("repair_")
    ]
    assert repair_stages == ["repair_tree", "repair_code", "repair_code"]
    repair_prompts = [
        e["request"]["messages"][-1]["content"]
        for e in events
        if e["event"] == "llm" and e["stage"] == "repair_code"
    ]
    assert "line 2" in repair_prompts[0] and "KeyError" in repair_prompts[1]
    # each rejection is an event: the prose tree (a whole reply), then the code units
    rejected = [e for e in events if e["event"] == "rejected"]
    assert (rejected[0]["stage"], rejected[0]["unit"], rejected[0]["cause"]) == (
        "tree",
        None,
        "invalid",
    )
    tree_repair = next(e["request"]["messages"][-1]["content"] for e in events
                       if e["event"] == "llm" and e["stage"] == "repair_tree")  # fmt: skip
    assert rejected[0]["text"] in tree_repair and rejected[0]["repair"] == 1
    assert record["llm"]["rejected_replies"] == 1
    assert record["llm"]["rejected_units"] == len(rejected) - 1
    assert [e["cause"] for e in rejected if e["unit"] == "node2.execute"] == ["gate", "dry_run"]


def _rejecting_mission(root: Path) -> tuple[Path, str]:
    """A01 whose first code reply has a node 2 execute that raises and a node 3 finished the gate
    refuses; the repair reply is the reference code (the mission folder, the good code)."""
    source = DATASET / MISSIONS[0]
    root.mkdir()
    for name in ("mission.yaml", "oracle.py"):
        (root / name).write_text((source / name).read_text())
    script = yaml.safe_load((source / "reference.yaml").read_text())
    responses = script["responses"]
    at = next(i for i, r in enumerate(responses) if r["stage"] == "code")
    good = responses[at]["text"]
    start = good.index("# node 2 execute")
    end = good.index("```", start)
    raises = "# node 2 execute\ndef execute(state, lib, memory):\n    return {0: 1 / 0}\n"
    bad = good[:start] + raises + good[end:]
    start = bad.index("# node 3 finished")
    end = bad.index("```", start)
    gated = "# node 3 finished\ndef finished(state, memory):\n    import os\n    return True\n"
    bad = bad[:start] + gated + bad[end:]
    responses[at] = {"stage": "code", "text": bad}
    responses.insert(at + 1, {"stage": "repair_code", "text": good})
    (root / "reference.yaml").write_text(yaml.safe_dump(script, sort_keys=False))
    return root, good


def test_rejected_units_are_logged_counted_and_printed(tmp_path: Path) -> None:
    folder, _ = _rejecting_mission(tmp_path / "mission")
    out = tmp_path / "run"
    result = runner.invoke(app, ["run", str(folder), "--no-gif", "--out", str(out)])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    execute_line = next(x for x in lines if x.startswith("node 2 execute rejected: "))
    assert "ZeroDivisionError" in execute_line
    assert execute_line.endswith("; asking the model to repair (1 of 2)")
    gate_line = next(x for x in lines if x.startswith("node 3 finished rejected: "))
    assert "rejected before running" in gate_line and "import" in gate_line
    assert gate_line.endswith("; asking the model to repair (1 of 2)")
    assert sum("rejected:" in x for x in lines) == 2
    assert any(x.startswith("LLM: ") and "units rejected 2 (dry run 1, gate 1)" in x for x in lines)
    record = result_of(out)
    assert record["success"] is True
    llm = record["llm"]
    assert (llm["rejected_units"], llm["rejected_replies"], llm["repairs"]) == (2, 0, 1)
    assert llm["rejected_by_cause"] == {"dry_run": 1, "gate": 1}
    events = list(read_session(out / "session.jsonl"))
    rejected = [e for e in events if e["event"] == "rejected"]
    assert [(e["unit"], e["node"], e["kind"], e["cause"], e["repair"]) for e in rejected] == [
        ("node2.execute", 2, "execute", "dry_run", 1),
        ("node3.finished", 3, "finished", "gate", 1),
    ]
    (repair,) = [e["request"]["messages"][-1]["content"] for e in events
                 if e["event"] == "llm" and e["stage"] == "repair_code"]  # fmt: skip
    for e in rejected:  # the event carries the cause the repair prompt carries
        assert e["text"] and e["text"] in repair and e["reason"] in execute_line + gate_line
        assert e["stage"] == "code" and e["attempt"] == 0 and e["max_repairs"] == 2


def test_a_dry_run_out_of_time_is_a_budget_rejection() -> None:
    from lan2cb.bt import tree_from_data
    from lan2cb.planner.codegen import CodeGenerator
    from lan2cb.planner.dialogue import Dialogue, PlannerStats, Rejection, RepairFailed
    from lan2cb.prompts import PromptBook
    from lan2cb.sandbox.results import CallResult

    class Slow:  # a sandbox whose dry runs run out of time (whatever its message says)
        packs = ()
        limits = RunLimits()

        def load(self, *args: object, **kw: object) -> None:
            pass

        def unload(self, unit_id: str) -> None:
            pass

        def dry_run(self, unit_id: str, state: dict) -> CallResult:
            return CallResult(unit_id, "error", error="Timeout", message="took too long")

    unit = "```python\n# node 1 finished\ndef finished(state, memory):\n    return True\n```"
    llm = ScriptedProvider.from_responses([("code", unit), ("repair_code", unit)])
    seen: list[Rejection] = []
    stats = PlannerStats()
    dialogue = Dialogue(llm, PromptBook(), stats, max_repairs=1, on_reject=seen.append)
    gen = CodeGenerator(dialogue, "mission", "world", Slow())  # type: ignore[arg-type]
    gen.mission_written = True
    tree = tree_from_data({"idx": 1, "node_type": "Action", "task_name": "wait",
                           "action_type": "visit_points", "robot_ids": [0]})  # fmt: skip
    with pytest.raises(RepairFailed):
        gen.units_for(tree, [tree], {"time": 0.0})
    assert [(r.unit, r.cause, r.repairing) for r in seen] == [
        ("node1.finished", "budget", True), ("node1.execute", "missing", True),
        ("node1.finished", "budget", False), ("node1.execute", "missing", False),
    ]  # fmt: skip
    assert stats.rejected_by_cause == {"budget": 2, "missing": 2} and stats.rejected_units == 4
    assert "took too long" in seen[0].reason and "Timeout" in seen[0].text
    assert seen[-1].to_data()["repair"] is None


def test_a_server_that_keeps_failing_ends_the_run_cleanly(tmp_path: Path) -> None:
    with FakeOpenAI() as fake:
        for _ in range(10):
            fake.add_error(500)
        result = runner.invoke(
            app,
            ["run", str(DATASET / MISSIONS[0]), "--out", str(tmp_path), "--no-gif",
             "--model", "openai/gpt-4.1", "--base-url", fake.base_url],
            env={"OPENAI_API_KEY": "sk-test-key"},
        )  # fmt: skip
    assert result.exit_code == 1, result.output
    assert "Traceback" not in result.output
    record = result_of(tmp_path)
    assert record["stop_reason"] == "llm_error" and "gave up" in record["message"]
    assert "sk-test-key" not in (tmp_path / "session.jsonl").read_text()


def test_budget_ends_the_run_cleanly(tmp_path: Path) -> None:
    result = runner.invoke(
        app,
        ["run", str(DATASET / MISSIONS[0]), "--out", str(tmp_path), "--no-gif", "--max-calls", "3"],
    )
    assert result.exit_code == 1
    record = result_of(tmp_path)
    assert record["stop_reason"] == "budget"
    assert "budget reached: 3 calls (--max-calls 3)" in record["message"]


@pytest.mark.parametrize(
    ("reply", "reason"),
    [
        ('{"tasks": [{"id": 1}, {"id": 2}], "dependencies": [{"task": 2, "after": 1}]}',
         "after: must be a list of task ids, got 1"),
        ('{"tasks": [{"id": 1}, {"id": 2}], "dependencies": [{"task": 2, "after": [[1, 2]]}]}',
         "task ids must be integers, got [1, 2]"),
        ('{"tasks": [{"id": 1}, "fly"], "dependencies": []}', "tasks[1]: each task must be an object"),
        ('{"tasks": [{"id": 1}], "dependencies": [{"task": {"id": 1}, "after": [{"id": 1}]}]}',
         'task ids must be integers, got {"id": 1}'),
        ('{"tasks": [{"id": true}], "dependencies": []}', "integer 'id'"),
        ('{"tasks": [{"id": 1}], "dependencies": "none"}', "dependencies: must be a list"),
    ],
)  # fmt: skip
def test_odd_dependency_replies_become_repair_reasons(reply: str, reason: str) -> None:
    from lan2cb.errors import ValidationError
    from lan2cb.planner.analysis import parse_dependencies

    with pytest.raises(ValidationError) as info:
        parse_dependencies(reply)
    assert reason in str(info.value)


def test_replies_cut_off_at_the_output_limit_are_repaired(tmp_path: Path) -> None:
    mission = MISSIONS[0]
    exchanges = reference_exchanges(mission, tmp_path)
    stages = [e["stage"] for e in exchanges]
    cut = {stages.index("tree"), stages.index("code")}
    with FakeOpenAI() as fake:
        for i, e in enumerate(exchanges):
            text = e["response"]["text"]
            if i in cut:
                fake.add_reply(text[: len(text) // 2], usage=(100, 50), finish_reason="length")
            fake.add_reply(text, usage=(100, 50))
        _, record = run_mission(
            load_mission(DATASET / mission), live_provider(fake), tmp_path / "live",
            oracle=DATASET / mission / "oracle.py", gif=False,
        )  # fmt: skip
        assert fake.pending == 0
    assert record["success"] is True
    assert (record["llm"]["errors"], record["llm"]["repairs"]) == (2, 2)
    events = [e for e in read_session(tmp_path / "live" / "session.jsonl") if e["event"] == "llm"]
    repairs = [e for e in events if e["stage"].startswith("repair_")]
    assert [e["stage"] for e in repairs] == ["repair_tree", "repair_code"]
    for e in repairs:
        assert "cut off at the output limit" in e["request"]["messages"][-1]["content"]


def test_code_that_keeps_failing_ends_the_run_with_its_cause(tmp_path: Path) -> None:
    mission = MISSIONS[0]
    bad = "```python\n# node 2 execute\ndef execute(state, lib, memory):\n    return 1 / 0\n```"
    responses = [
        (s, t)
        for s, t in load_script(DATASET / mission / "reference.yaml")[1]
        if s in ("standardise", "dependencies", "tree")
    ]
    responses += [("code", bad), ("repair_code", bad), ("repair_code", bad)]
    _, record = run_mission(
        load_mission(DATASET / mission), ScriptedProvider.from_responses(responses),
        tmp_path / "run", oracle=DATASET / mission / "oracle.py", gif=False,
    )  # fmt: skip
    assert record["success"] is False and record["stop_reason"] == "error"
    message = record["message"]
    assert "node2.execute: running it on the current state failed: ZeroDivisionError: " in message
    assert "(line 3)" in message and "mission_finished: this unit is missing" in message
    assert "Traceback" not in message
    # every rejection of every answer is an event; the last answer's say no repair is left
    from lan2cb.planner.dialogue import rejection_line

    rejected = [e for e in read_session(tmp_path / "run" / "session.jsonl")
                if e["event"] == "rejected"]  # fmt: skip
    assert [e["repair"] for e in rejected if e["unit"] == "node2.execute"] == [1, 2, None]
    last = next(e for e in reversed(rejected) if e["unit"] == "node2.execute")
    assert rejection_line(last).startswith("node 2 execute rejected: running it on the current")
    assert rejection_line(last).endswith("(line 3); no repairs left")
    llm = record["llm"]
    assert llm["rejected_units"] == len(rejected) and llm["rejected_by_cause"]["dry_run"] == 3
