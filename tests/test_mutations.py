"""The mutation suite: more than 400 generated bad LLM replies, across every stage, served by the
fake OpenAI server to ``lan2cb run`` in-process (``tests/mutations.py`` makes them and groups
them into runs).

Every run must end cleanly: no traceback, exit status 0 or 1, a ``result.json`` with a stop
reason and, when the run did not succeed, a reason (``message``, ``stop_message`` or ``verdict``)
that the console shows too; the planted API key appears in no file of the run folder and not on
the console, in clear or escaped (JSON, Python, URL, HTML). Every mutation must be served, and
handled as its kind says: a bad reply is sent back for repair with a reason (or ends the run with
one), a fault the pipeline can absorb (a retried HTTP error, usage garbage, content as a list of
parts) is absorbed.
"""

from __future__ import annotations

import collections
import json
import re
import unicodedata
from pathlib import Path

import pytest

import mutation_catalog as catalog
import mutation_faults as faults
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


_ESCAPED = re.compile(
    r"\\+u([0-9a-fA-F]{4})|\\+U([0-9a-fA-F]{8})|\\+x([0-9a-fA-F]{2})|\\+([0-7]{3})"
    r"|\\+N\{([A-Z0-9 -]{1,60})\}|%([0-9a-fA-F]{2})|&#(\d{1,7});|&#[xX]([0-9a-fA-F]{1,6});"
    r"|&(amp);"
)
"""One escaped character: JSON and Python ``\\u0073`` ``\\U00000073`` ``\\x73`` ``\\163``
``\\N{...}`` (any number of backslashes), URL ``%73``, HTML ``&#115;`` ``&#x73;`` ``&amp;``."""


def _unescaped_char(match: re.Match[str]) -> str:
    hexa = match.group(1) or match.group(2) or match.group(3) or match.group(6)
    try:
        if hexa:
            return chr(int(hexa, 16))
        if match.group(4):
            return chr(int(match.group(4), 8))
        if match.group(5):
            return unicodedata.lookup(match.group(5))
        if match.group(7):
            return chr(int(match.group(7)))
        if match.group(8):
            return chr(int(match.group(8), 16))
    except (KeyError, ValueError):
        return match.group(0)
    return "&"


def unescaped(text: str) -> str:
    """``text`` with every escaped character of :data:`_ESCAPED` decoded, until none is left
    (``%2573`` and ``&amp;#115;`` too): a key in any such form is then in clear."""
    for _ in range(4):
        decoded = _ESCAPED.sub(_unescaped_char, text)
        if decoded == text:
            break
        text = decoded
    return text


def holds_secret(text: str, secret: str) -> bool:
    """Whether ``text`` holds ``secret`` in clear or escaped (see :func:`unescaped`)."""
    return secret in text or secret in unescaped(text)


def _leaks(folder: Path, secret: str) -> list[str]:
    """The files under ``folder`` that hold ``secret``, in clear or escaped."""
    return sorted(
        str(p.relative_to(folder))
        for p in folder.rglob("*")
        if p.is_file() and holds_secret(p.read_bytes().decode("utf-8", "replace"), secret)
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
    if holds_secret(run.output, mut.PLANTED_KEY):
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


def test_the_suite_covers_every_stage_with_400_mutations() -> None:
    assert len(MUTATIONS) >= 400
    assert len({m.id for m in MUTATIONS}) == len(MUTATIONS)
    by_stage = collections.Counter(m.stage for m in MUTATIONS)
    assert set(by_stage) == set(mut.STAGES)
    assert all(n >= 15 for n in by_stage.values()), by_stage
    planned = [m.id for c in CASES for m in c.mutations]
    assert sorted(planned) == sorted(m.id for m in MUTATIONS)  # each in exactly one run
    for name in ("all_success", "robot_ids_true", "cycle", "after_int", "after_nested",
                 "huge_tree_1000_actions", "content_list", "finish_length_cut", "http_500_once",
                 "http_429_once", "usage_many", "key_echoed", "infinite_loop",
                 "forbidden_import", "missing_execute", "wrong_function_name",
                 "parallel_same_robot_faithful_no_template", "two_drivers", "header_5000_digits",
                 "raises_joined_key", "key_url_encoded", "usage_400_digits_max_cost",
                 "cached_negative", "returns_robot_2_64"):  # fmt: skip
        assert any(m.name == name for m in MUTATIONS), name
    if faults.BODY_REPLIES:
        for name in ("message_number", "message_list", "message_null", "choices_empty",
                     "choices_object", "key_escaped_in_body"):  # fmt: skip
            assert any(m.name == name for m in MUTATIONS), name
    # issue 21's shapes at every JSON stage: huge numbers, depth, long strings, escaped keys
    for stage in ("dependencies", "tree", "replan", "ready", "status"):
        names = " ".join(m.name for m in MUTATIONS if m.stage == stage)
        for shape in ("5000_digits", "5000_digit", "20_digits", "nested_150", "nested_300",
                      "300k_chars", "key_escaped", "given_up"):  # fmt: skip
            assert shape in names, (stage, shape)
    replanned = " ".join(
        m.name for m in MUTATIONS if (m.mission, m.slot) == (mut.REPLAN, ("tree", 1))
    )
    for shape in ("idx_5000_digits", "idx_past_id_range", "idx_duplicate", "parallel_same_robot"):
        assert shape in replanned, shape  # the tree after a replan
    assert not set(faults.PENDING_PRODUCT_FIXES) & {m.id for m in MUTATIONS}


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
