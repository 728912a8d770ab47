"""A key is redacted in any form it takes, on every way out of a run (issue 21, item 2).

:func:`~lan2cb.llm.redact.redact` finds a known secret in clear and JSON-, Python-, URL- and
HTML-escaped, character by character and in mixtures; the writers of a run (``result.json``,
``report.html``, the plan files, ``session.jsonl``, the MCAP export, the console) redact what they
write, so a key decoded from a reply, or joined by a code unit at run time and raised in an
exception, reaches no file and not the console, the give-up messages included.
"""

from __future__ import annotations

import html
import json
import urllib.parse
from collections import Counter
from pathlib import Path

import pytest

import mutations as mut
from fake_openai import FakeReply
from lan2cb.llm.redact import (
    FORMS_PREFIX,
    REDACTED,
    may_hold_secret,
    redact,
    redact_data,
    secret_pattern,
)
from lan2cb.runtime.session import SessionLog, read_session

KEY = "sk-test-PLANTED-1234567890"
TAIL = "PLANTED-1234567890"
"""The part of the key no escaped form of its first characters hides."""
JOINED = "'sk-' + 'test-' + 'PLANTED-' + '1234567890'"
"""Python that joins the key at run time (no part of the source is the key)."""


def forms(key: str) -> dict[str, str]:
    """The key in clear and in every escaped form the redaction covers (whole-key encodings)."""
    return {
        "clear": key,
        "json_first": f"\\u{ord(key[0]):04x}" + key[1:],
        "json_all": "".join(f"\\u{ord(c):04x}" for c in key),
        "json_upper_hex": "".join(f"\\u{ord(c):04X}" for c in key),
        "python_x": "".join(f"\\x{ord(c):02x}" for c in key),
        "python_U": "".join(f"\\U{ord(c):08x}" for c in key),
        "python_octal": "".join(f"\\{ord(c):03o}" for c in key),
        "python_name": "\\N{LATIN SMALL LETTER S}" + key[1:],
        "doubled_backslash": "\\\\u0073" + key[1:],
        "url_lower": "".join(f"%{b:02x}" for b in key.encode()),
        "url_upper": urllib.parse.quote(key, safe="").replace("-", "%2D"),
        "url_twice": "".join(f"%25{b:02X}" for b in key.encode()),
        "html_decimal": "".join(f"&#{ord(c)};" for c in key),
        "html_hex": "".join(f"&#x{ord(c):x};" for c in key),
    }


def mixtures(key: str) -> list[str]:
    """The key with its characters in different forms, one after another."""
    encoders = [
        lambda c: c,
        lambda c: f"\\u{ord(c):04x}",
        lambda c: f"\\x{ord(c):02X}",
        lambda c: f"%{ord(c):02x}",
        lambda c: f"&#{ord(c)};",
        lambda c: f"&#X{ord(c):X};",
        lambda c: f"\\{ord(c):o}",
    ]
    return [
        "".join(encoders[(i * step + shift) % len(encoders)](c) for i, c in enumerate(key))
        for step in (1, 2, 3)
        for shift in range(len(encoders))
    ]


# -- redact(): each form and mixtures --------------------------------------------------------------


@pytest.mark.parametrize("form", list(forms(KEY)))
def test_each_form_of_the_key_is_replaced_whole(form: str) -> None:
    text = f"before {forms(KEY)[form]} after"
    assert redact(text, [KEY]) == f"before {REDACTED} after"
    assert may_hold_secret(text, [KEY])


def test_mixtures_of_forms_are_replaced_whole() -> None:
    for text in mixtures(KEY):
        assert redact(f"<{text}>", [KEY]) == f"<{REDACTED}>", text


def test_keys_with_quotes_non_ascii_and_astral_characters() -> None:
    odd = 'quo"te/\\back<&>-é-€-😀-0123'
    for text in (
        json.dumps(odd),  # \" \\ and \u escapes
        json.dumps(odd, ensure_ascii=False),
        ascii(odd),  # \xe9 \u20ac \U0001f600
        repr(odd),
        html.escape(odd),  # &quot; &lt; &amp; ...
        urllib.parse.quote(odd, safe=""),  # UTF-8 bytes %C3%A9 ...
        json.dumps(odd).replace("\\", "\\\\"),  # a JSON text inside JSON text
    ):
        assert REDACTED in redact(text, [odd]) and "0123" not in redact(text, [odd]), text


def test_text_without_the_key_is_left_alone() -> None:
    text = 'path C:\\sk\\ 100% & "sk-" ok \\u0073k-nothing %73k &#115;k-test-PLANTED-12'
    assert redact(text, [KEY]) == text
    assert not may_hold_secret("plain prose without hints", [KEY])
    assert redact("", [KEY]) == "" and redact("x", []) == "x"


def test_one_cached_regex_per_secret_set() -> None:
    first = secret_pattern([KEY, "tok_PLANTED_abcdefghij"])
    assert first is secret_pattern(["tok_PLANTED_abcdefghij", KEY])  # the same set, any order
    assert secret_pattern(["short"]) is None
    assert first is not None and first.search("\\x73k-test-PLANTED-1234567890")


def test_a_long_token_is_found_by_its_first_characters_in_any_form() -> None:
    token = "eyJhbGciOiJIUzI1NiJ9." + "abcdefghij" * 100  # a 1,021-character token
    escaped = "".join(f"\\u{ord(c):04x}" for c in token[:80]) + token[80:]
    assert redact(f'{{"t": "{escaped}", "n": 1}}', [token]) == f'{{"t": "{REDACTED}", "n": 1}}'
    assert redact(f"<{urllib.parse.quote(token[:70])}{token[70:]}>", [token]) == f"<{REDACTED}>"
    long, prefix = secret_pattern([token]), secret_pattern([token[:FORMS_PREFIX]])
    assert long is not None and prefix is not None  # the regex grows no further past the prefix
    assert len(long.pattern) <= len(prefix.pattern) + 50


def test_redact_data_finds_forms_in_every_string() -> None:
    data = {"a": [forms(KEY)["json_all"]], forms(KEY)["url_upper"]: ("x", forms(KEY)["html_hex"])}
    assert redact_data(data, [KEY]) == {"a": [REDACTED], REDACTED: ["x", REDACTED]}


def test_session_log_redacts_escaped_forms(tmp_path: Path) -> None:
    path = tmp_path / "session.jsonl"
    with SessionLog(path, secrets=[KEY]) as log:
        for name, text in forms(KEY).items():
            log.write("note", name=name, text=f"said {text}!")
        log.write("tick", tick=1, note="100% \\n & clean")
    raw = path.read_text(encoding="utf-8")
    assert TAIL not in raw
    events = list(read_session(path))
    assert all(e["text"] == f"said {REDACTED}!" for e in events[:-1])
    assert events[-1]["note"] == "100% \\n & clean"


# -- end to end: lan2cb run with the key in another form, or joined by a unit ---------------------


def _escaped(text: str) -> str:
    """``text`` written into JSON text with its first character as a ``\\u`` escape."""
    return f"\\u{ord(text[0]):04x}" + text[1:]


def _leaks(folder: Path, key: str, output: str) -> list[str]:
    """Where the key shows, in clear or in any escaped form: files of the run folder (every one,
    hidden ones and ``plan/`` included) and ``console``."""
    found = []
    needles = [f.encode() for f in forms(key).values()] + [TAIL.encode()]
    for p in sorted(folder.rglob("*")):
        if p.is_file():
            data = p.read_bytes()
            found += [f"{p.relative_to(folder)}: {n.decode()}" for n in needles if n in data]
    found += [f"console: {n.decode()}" for n in needles if n in output.encode()]
    return found


def _run(mutations: list[mut.Mutation], tmp_path: Path, *, repairs: int = 2) -> mut.Run:
    faithful = any(m.faithful for m in mutations)
    case = mut.Case("forms", mut.MAIN, faithful, repairs, mutations)
    run = mut.run_case(case, tmp_path / "run", env={"OPENAI_API_KEY": KEY})
    assert not run.crash, run.crash
    assert run.record is not None, run.output
    return run


def _json_stage(stage: str, change: object, occurrence: int = 0) -> str:
    data = json.loads(mut.references(mut.MAIN)[stage][occurrence])
    change(data)  # type: ignore[operator]
    return json.dumps(data).replace("KEYHERE", _escaped(KEY))


def _code(stmt: str, occurrence: int = 0) -> str:
    """The reference code reply with ``stmt`` as the first statement of the first execute unit."""
    ref = mut.references(mut.MAIN)["code"][occurrence]
    head = "def execute(state, lib, memory):\n"
    return ref.replace(head, head + "    " + stmt.replace("\n", "\n    ") + "\n", 1)


def _tree_action(data: dict) -> None:
    data["children"][0]["task_name"] += " KEYHERE"


def _dependency(data: dict) -> None:
    data["tasks"][0]["description"] += " (auth KEYHERE)"


def _reply(stage: str, text: str, expect: mut.Expect = "accept", *, n: int = 1) -> mut.Mutation:
    replies = tuple(FakeReply(text=text) for _ in range(n))
    faithful = stage in ("ready", "status")
    return mut.Mutation(stage, f"forms_{stage}", replies, expect, 0, mut.MAIN, faithful=faithful)


def test_json_escaped_keys_in_assumptions_dependencies_and_tree_reach_no_file(
    tmp_path: Path,
) -> None:
    standardise = mut.references(mut.MAIN)["standardise"][0].replace(
        "Assumptions:\n", f"Assumptions:\n- auth: {_escaped(KEY)} (from the server)\n", 1
    )
    run = _run(
        [
            _reply("standardise", standardise),
            _reply("dependencies", _json_stage("dependencies", _dependency)),
            _reply("tree", _json_stage("tree", _tree_action)),
        ],
        tmp_path,
    )
    assert run.exit_code == 0, run.output
    assert _leaks(run.out, KEY, run.output) == []
    assert f"auth: {REDACTED}" in run.output  # the assumption, on the console
    assert f"auth: {REDACTED}" in (run.out / "result.json").read_text(encoding="utf-8")
    assert REDACTED in (run.out / "plan" / "bt.json").read_text(encoding="utf-8")
    assert REDACTED in (run.out / "report.html").read_text(encoding="utf-8")


def test_a_key_a_unit_joins_at_run_time_reaches_no_file(tmp_path: Path) -> None:
    late = f"if state.time > 0.5:\n    raise RuntimeError('auth failed: ' + {JOINED})"
    run = _run([_reply("code", _code(late))], tmp_path)
    record = run.record or {}
    assert record.get("faults"), run.output  # the unit raised while the run went on
    assert _leaks(run.out, KEY, run.output) == []
    assert f"auth failed: {REDACTED}" in json.dumps(record)
    assert f"auth failed: {REDACTED}" in run.output
    assert f"auth failed: {REDACTED}" in (run.out / "report.html").read_text(encoding="utf-8")


def test_a_key_in_a_rejected_unit_and_its_give_up_message_reaches_no_file(tmp_path: Path) -> None:
    bad = _code(f"raise RuntimeError('auth failed: ' + {JOINED})")
    run = _run([_reply("code", bad, "reject", n=2)], tmp_path, repairs=1)
    record = run.record or {}
    why = str(record.get("stop_message") or record.get("message"))
    assert "code still failing" in why, run.output  # the code stage gave up
    assert _leaks(run.out, KEY, run.output) == []
    assert f"auth failed: {REDACTED}" in why
    assert f"auth failed: {REDACTED} (line 3))" in run.output


@pytest.mark.parametrize("stage", ["dependencies", "tree", "ready", "status"])
def test_give_up_messages_of_json_stages_hold_no_key(stage: str, tmp_path: Path) -> None:
    text = {
        "dependencies": '{"tasks": "KEYHERE", "dependencies": []}',
        "tree": '{"idx": "KEYHERE", "node_type": "Sequence", "children": []}',
        "ready": '{"ready": ["KEYHERE"]}',
        "status": '{"statuses": {"1": "KEYHERE"}}',
    }[stage].replace("KEYHERE", _escaped(KEY))
    run = _run([_reply(stage, text, "reject", n=2)], tmp_path, repairs=1)
    record = run.record or {}
    assert run.exit_code != 0 and record.get("message"), run.output
    assert _leaks(run.out, KEY, run.output) == []


def test_the_mcap_export_redacts_every_form(tmp_path: Path) -> None:
    pytest.importorskip("mcap_ros2.writer")
    from mcap.reader import make_reader

    from lan2cb.ros2.recording import export_mcap

    run = _run([], tmp_path)
    session = run.out / "session.jsonl"
    # a session log written where the key was not known (or by hand): every form in clear JSON
    with session.open("a", encoding="utf-8") as f:
        for name, text in forms(KEY).items():
            event = {"event": "fault", "seq": 9000, "t": 1.0, "unit": name, "message": text}
            f.write(json.dumps(event) + "\n")
        tree = {"idx": 0, "node_type": "Action", "status": "Running", "task_name": KEY}
        f.write(json.dumps({"event": "tree", "t": 1.0, "tree": tree, "text": KEY}) + "\n")
    out = tmp_path / "run.mcap"
    export_mcap(run.out, out, secrets=[KEY])
    with out.open("rb") as stream:
        reader = make_reader(stream)
        texts = [(c.topic, m.data) for _, c, m in reader.iter_messages()]
        texts += [("metadata", json.dumps(m.metadata).encode()) for m in reader.iter_metadata()]
    needles = [f.encode() for f in forms(KEY).values()] + [TAIL.encode()]
    assert [n for n in needles if any(n in t for _, t in texts)] == []
    # each fault on /lan2cb/events (its session line) and /log (its report line), the tree on
    # /lan2cb/status and /tree; no other message and not the metadata holds a secret
    redacted = Counter(topic for topic, t in texts if REDACTED.encode() in t)
    faults = len(forms(KEY))
    assert redacted == {"/lan2cb/events": faults, "/log": faults, "/lan2cb/status": 1, "/tree": 1}


def test_requests_are_redacted_before_they_are_sent() -> None:
    """A repair request quotes a unit's error, which may hold a key the unit joined at run time:
    the provider (and the manual provider's request files) never see it."""
    from lan2cb.llm.base import Message, Request, Response, Usage
    from lan2cb.llm.redact import RedactingProvider

    secret = "sk-live-0123456789abcdefXYZ"
    seen: list[Request] = []

    class Recorder:
        model = "recorder"

        def complete(self, request: Request) -> Response:
            seen.append(request)
            return Response("ok", Usage(1, 1, False), 0.0, self.model, request.stage)

    quoted = f"node 3 execute raised ValueError: bad key {secret}"
    request = Request("repair_code", (Message("system", "s"), Message("user", quoted)))
    RedactingProvider(Recorder(), secrets=[secret]).complete(request)
    assert secret not in seen[0].messages[1].content
    assert "[REDACTED]" in seen[0].messages[1].content
    plain = Request("code", (Message("user", "nothing secret"),))
    RedactingProvider(Recorder(), secrets=[secret]).complete(plain)
    assert seen[1] is plain
