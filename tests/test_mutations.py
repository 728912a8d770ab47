"""The mutation suite: more than 150 generated bad LLM replies, across every stage, served by the
fake OpenAI server to ``lan2cb run`` in-process (``tests/mutations.py`` makes them and groups
them into runs).

Every run must end cleanly: no traceback, exit status 0 or 1, a ``result.json`` with a stop
reason and, when the run did not succeed, a reason (``message``, ``stop_message`` or ``verdict``)
that the console shows too; the planted API key appears in no file of the run folder and not on
the console. Every mutation must be served, and handled as its kind says: a bad reply is sent
back for repair with a reason (or ends the run with one), a fault the pipeline can absorb (a
retried HTTP error, usage garbage, content as a list of parts) is absorbed.
"""

from __future__ import annotations

import collections
import json
from pathlib import Path

import pytest

import mutation_catalog as catalog
import mutations as mut

MUTATIONS = catalog.generate()
CASES = mut.plan_cases(MUTATIONS)


def _reasons(record: dict) -> list[str]:
    return [
        str(record[k]).strip()
        for k in ("message", "stop_message", "verdict")
        if isinstance(record.get(k), str) and record[k].strip()
    ]


def _shown(reason: str, output: str) -> bool:
    """Whether the console shows ``reason`` (its first line, whitespace aside)."""
    first = " ".join(reason.splitlines()[0].split())[:100]
    return first in " ".join(output.split())


def _leaks(folder: Path, secret: str) -> list[str]:
    """The files under ``folder`` whose bytes contain ``secret``."""
    needle = secret.encode()
    return sorted(
        str(p.relative_to(folder))
        for p in folder.rglob("*")
        if p.is_file() and needle in p.read_bytes()
    )


def problems_of(run: mut.Run) -> list[str]:
    """Everything wrong with one run and its mutations (empty when all is well)."""
    problems: list[str] = []
    if run.crash:
        problems.append(f"crashed:\n{run.crash}")
    if run.exit_code not in (0, 1):
        problems.append(f"exit status {run.exit_code}, not 0 or 1")
    if "Traceback" in run.output:
        problems.append("a traceback on the console")
    if mut.PLANTED_KEY in run.output:
        problems.append("the API key on the console")
    leaked = _leaks(run.out, mut.PLANTED_KEY) if run.out.is_dir() else []
    if leaked:
        problems.append(f"the API key in {', '.join(leaked)}")
    record = run.record
    ok, reason = False, ""
    if record is None:
        problems.append("no readable result.json")
    else:
        if not isinstance(record.get("stop_reason"), str) or not record["stop_reason"]:
            problems.append(f"result.json has no stop_reason: {record.get('stop_reason')!r}")
        success = record.get("success")
        ok = bool(success if success is not None else record.get("mission_finished"))
        reasons = _reasons(record)
        reason = reasons[0] if reasons else ""
        if not ok and not reasons:
            problems.append("the run failed without a reason in result.json")
        elif not ok and not any(_shown(r, run.output) for r in reasons):
            problems.append(f"the reason is not on the console: {reason[:200]!r}")
        if ok != (run.exit_code == 0) and not run.crash:
            problems.append(f"exit status {run.exit_code} but success is {ok}")
    for m in run.case.mutations:
        verdict = run.script.verdict(m, ok, reason)
        if verdict:
            problems.append(verdict)
        if m.solo and ok and m.expect == "reject":
            problems.append(f"{m.id}: alone with --max-repairs 0, the run still succeeded")
    return problems


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_mutated_replies_end_cleanly(case: mut.Case, tmp_path: Path) -> None:
    run = mut.run_case(case, tmp_path / "run")
    problems = problems_of(run)
    if case.id.startswith("control-"):
        record = run.record or {}
        if record.get("success") is not True or run.exit_code != 0:
            problems.append(f"the control run failed: {_reasons(record)} (the harness is broken)")
    assert not problems, (
        f"{case.id} ({len(case.mutations)} mutations: {', '.join(m.id for m in case.mutations)})\n"
        + "\n".join(problems)
        + f"\nrequests served:\n{run.script.describe()}\nconsole:\n{run.output[-3000:]}"
    )


def test_the_suite_covers_every_stage_with_150_mutations() -> None:
    assert len(MUTATIONS) >= 150
    assert len({m.id for m in MUTATIONS}) == len(MUTATIONS)
    by_stage = collections.Counter(m.stage for m in MUTATIONS)
    assert set(by_stage) == set(mut.STAGES)
    assert all(n >= 15 for n in by_stage.values()), by_stage
    planned = [m.id for c in CASES for m in c.mutations]
    assert sorted(planned) == sorted(m.id for m in MUTATIONS)  # each in exactly one run
    for name in ("all_success", "robot_ids_true", "cycle", "after_int", "after_nested",
                 "huge_tree_1000_actions", "content_list", "finish_length_cut", "http_500_once",
                 "http_429_once", "usage_many", "key_echoed", "infinite_loop",
                 "forbidden_import", "missing_execute", "wrong_function_name"):  # fmt: skip
        assert any(m.name == name for m in MUTATIONS), name


def test_the_mutations_are_deterministic() -> None:
    def fingerprint(ms: list[mut.Mutation]) -> list[str]:
        return [
            json.dumps([m.id, [(r.text, r.content, r.status, r.usage) for r in m.replies]])
            for m in ms
        ]

    assert fingerprint(catalog.generate()) == fingerprint(MUTATIONS)
    assert fingerprint(catalog.generate(seed=1)) != fingerprint(MUTATIONS)


def test_the_script_tells_stages_attempts_and_retries_apart() -> None:
    def body(first: str, *, assistants: int = 0) -> dict:
        messages = [{"role": "system", "content": "s"}, {"role": "user", "content": first}]
        for _ in range(assistants):
            messages += [{"role": "assistant", "content": "x"}, {"role": "user", "content": "r"}]
        return {"messages": messages}

    tree = body("Build the behavior tree of the mission. ...")
    assert mut.request_slot(tree)[:2] == ("tree", 0)
    assert mut.request_slot(body("Build the behavior tree of the mission. ...", assistants=2))[
        :2
    ] == ("tree", 2)
    assert mut.request_slot(body("Action node 3 has just finished (Success). ..."))[0] == "status"
    assert mut.request_slot(body("What is the weather?")) is None
    assert mut.request_slot(None) is None
    bad = mut.Mutation("tree", "x", (mut.FakeReply(status=500), mut.FakeReply(text="bad")))
    script = mut.Script(mut.MAIN, [bad])
    request = mut.FakeRequest("/v1/chat/completions", {}, tree)
    assert script(request).status == 500
    assert script(request).text == "bad"  # a retry: the same call, the next reply
    assert script(request).text == mut.references(mut.MAIN)["tree"][0]
    other = mut.FakeRequest("/v1/chat/completions", {}, body("Build the behavior tree of it."))
    assert script(other).status == 400  # a second tree call: the reference has only one
    assert [s.source for s in script.served] == ["tree/x", "tree/x", "reference", "none"]
