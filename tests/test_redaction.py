"""Secrets never reach a run folder or the console: a server (or proxy) that echoes the API key in
its replies, at every stage, gets it redacted before any stage parses the reply
(:class:`~lan2cb.llm.redact.RedactingProvider`), and the session log redacts every event
(:class:`~lan2cb.runtime.session.SessionLog`)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import mutation_catalog as catalog
import mutations as mut
from lan2cb.errors import LLMError
from lan2cb.llm import make_provider
from lan2cb.llm.base import Message, Request, Response, Usage
from lan2cb.llm.redact import REDACTED, RedactingProvider, redact_data, secret_values
from lan2cb.mission import load_mission
from lan2cb.planner.pipeline import PipelineOptions, run_mission
from lan2cb.runtime import session as session_module
from lan2cb.runtime.session import SessionLog, read_session

SECRET = "PLANTED-s3cret-0123456789"
"""Not shaped like a key: only its exact value can redact it."""


class Stub:
    """A provider answering every request with ``text`` (or raising ``error``)."""

    def __init__(self, text: str = "", finish: str | None = "stop", error: str = "") -> None:
        self.model = "stub/model"
        self.text, self.finish, self.error = text, finish, error
        self._secrets = ("provider-own-key-42424242",)

    def complete(self, request: Request) -> Response:
        if self.error:
            raise LLMError(self.error, model=self.model, stage=request.stage, status=500)
        return Response(self.text, Usage(1, 1, False), 0.0, self.model, request.stage, self.finish)


REQUEST = Request("tree", (Message("user", "hi"),))


def test_redacting_provider_redacts_the_reply_the_finish_reason_and_errors() -> None:
    text = f'{{"hints": "key {SECRET}; own provider-own-key-42424242; Bearer abcdefgh12345"}}'
    provider = RedactingProvider(Stub(text, finish=f"stop {SECRET}"), secrets=[SECRET])
    reply = provider.complete(REQUEST)
    assert SECRET not in reply.text and "provider-own-key-42424242" not in reply.text
    assert reply.text.count(REDACTED) == 3
    assert json.loads(reply.text)  # still the same JSON
    assert reply.finish_reason == f"stop {REDACTED}"
    assert provider.model == "stub/model"
    failing = RedactingProvider(Stub(error=f"HTTP 500: you sent {SECRET}"), secrets=[SECRET])
    with pytest.raises(LLMError) as info:
        failing.complete(REQUEST)
    assert SECRET not in str(info.value) and info.value.status == 500


def test_a_clean_reply_is_passed_on_untouched() -> None:
    inner = Stub('{"ready": [1]}')
    reply = RedactingProvider(inner, secrets=[SECRET]).complete(REQUEST)
    assert reply.text == '{"ready": [1]}'
    assert RedactingProvider(inner).complete(REQUEST) == inner.complete(REQUEST)


def test_redacting_provider_reads_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MY_LAB_PROXY_TOKEN", SECRET)
    reply = RedactingProvider(Stub(f"echo {SECRET}")).complete(REQUEST)
    assert reply.text == f"echo {REDACTED}"


def test_redact_data_redacts_keys_too() -> None:
    data = {SECRET: [SECRET, 1, None, {"k": (SECRET,)}], "n": 2.5}
    assert redact_data(data, [SECRET]) == {
        REDACTED: [REDACTED, 1, None, {"k": [REDACTED]}],
        "n": 2.5,
    }
    assert secret_values([SECRET, "short", 7, SECRET + "x"]) == (SECRET + "x", SECRET)


def test_session_log_redacts_every_string_of_every_event(tmp_path: Path) -> None:
    odd = 'quo"te\\back-é-0123456789'  # escaped differently inside a JSON line
    path = tmp_path / "session.jsonl"
    with SessionLog(path, secrets=[SECRET, odd]) as log:
        log.write("analysis", mission_text=f"robots; {SECRET}", dependencies={"tasks": [odd]})
        log.write("deploy", unit="node1.execute", source=f"# {SECRET}\ndef execute(s, l, m):\n")
        log.write("tree", tree={"hints": f"Bearer {'x' * 20}", SECRET: 1}, text="sk-abcdef123456")
        log.write("tick", tick=3, t=0.15, positions=[[1.0, 2.0]])
        log.write("llm_error", message="HTTP 401:\nsk-proj-abcdef123456 is not valid")
    raw = path.read_bytes()
    assert SECRET.encode() not in raw and b"sk-" not in raw and b"xxxxxxxxxx" not in raw
    events = list(read_session(path))
    assert [e["event"] for e in events] == ["analysis", "deploy", "tree", "tick", "llm_error"]
    assert events[4]["message"] == f"HTTP 401:\n{REDACTED} is not valid"
    assert events[0]["mission_text"] == f"robots; {REDACTED}"
    assert events[0]["dependencies"] == {"tasks": [REDACTED]}
    assert events[1]["source"].startswith(f"# {REDACTED}\n")
    assert events[2]["tree"] == {"hints": f"Bearer {REDACTED}", REDACTED: 1}
    assert events[3]["positions"] == [[1.0, 2.0]] and events[3]["seq"] == 3


def test_session_log_redacts_only_events_that_may_hold_a_secret(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls: list[object] = []
    real = session_module.redact_data

    def counting(data: object, secrets: object = ()) -> object:
        calls.append(data)
        return real(data, secrets)  # type: ignore[arg-type]

    monkeypatch.setattr(session_module, "redact_data", counting)
    with SessionLog(tmp_path / "session.jsonl", secrets=[SECRET]) as log:
        for i in range(200):
            log.write("shield", tick=i, t=i * 0.05, interventions={"0": i}, note="ok")
        assert calls == []
        log.write("error", message=f"echo {SECRET}")
    assert len(calls) == 1


def test_session_log_reads_the_environment_when_opened(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("CORP_GATEWAY_KEY", SECRET)
    with SessionLog(tmp_path / "session.jsonl") as log:
        log.write("error", message=f"gateway said {SECRET}")
    assert SECRET not in (tmp_path / "session.jsonl").read_text()


# -- end to end: a server that echoes the key in every stage's reply -------------------------


def _with_key(stage: str, ref: str, key: str) -> str:
    """The reference reply of ``stage`` with ``key`` in a comment, a string or a description."""
    if stage == "standardise":
        return ref.replace("Assumptions:", f"Assumptions (key {key}):", 1)
    if stage == "code":
        return ref.replace("):\n", f"):\n    # {key}\n    token = '{key}'\n", 1)
    data = json.loads(ref)
    if stage in ("dependencies", "replan"):
        data["tasks"][0]["description"] += f" (auth {key})"
    elif stage == "tree":
        action = catalog.tree_actions(data)[0]
        action["hints"] = f"{action.get('hints', '')}; key={key}"
    else:  # ready, status
        data["note"] = key
    return json.dumps(data)


def _echoing(mission: str, key: str, *, faithful: bool, error_first: bool) -> list[mut.Mutation]:
    """One mutation per call of ``mission``: its reference reply carrying ``key`` (the first one
    after an HTTP 500 that echoes the request's auth header); ready/status calls with
    ``faithful``."""
    out = []
    for stage, texts in mut.references(mission).items():
        if stage == "mission_code" or (stage in ("ready", "status") and not faithful):
            continue
        for occurrence, ref in enumerate(texts):
            replies = (mut.FakeReply(text=_with_key(stage, ref, key)),)
            if error_first and not out:
                replies = (mut.FakeReply(status=500, echo_auth=True), *replies)
            out.append(mut.Mutation(stage, "echo", replies, "accept", occurrence, mission,
                                    faithful=stage in ("ready", "status")))  # fmt: skip
    return out


def _leaks(folder: Path, secret: str) -> list[str]:
    return sorted(
        str(p.relative_to(folder))
        for p in folder.rglob("*")
        if p.is_file() and secret.encode() in p.read_bytes()
    )


@pytest.mark.parametrize(
    ("mission", "variable", "key"),
    [
        (mut.MAIN, "OPENAI_API_KEY", "sk-test-PLANTED-1234567890"),
        (mut.MAIN, "OPENAI_API_KEY", "PLANTED-not-key-shaped-0123456789"),
        (mut.MAIN, "MY_LAB_PROXY_TOKEN", "tok_PLANTED_abcdefghij"),
        (mut.REPLAN, "OPENAI_API_KEY", "PLANTED-replanning-0123456789"),
    ],
    ids=["sk-key", "plain-key", "proxy-token", "replan"],
)
def test_a_key_echoed_in_every_reply_reaches_no_file(
    mission: str, variable: str, key: str, tmp_path: Path
) -> None:
    echoes = _echoing(
        mission, key, faithful=mission == mut.MAIN, error_first=variable == "OPENAI_API_KEY"
    )
    case = mut.Case("echo", mission, any(m.faithful for m in echoes), 2, echoes)
    env = {"OPENAI_API_KEY": "sk-other-0000000000", variable: key}
    run = mut.run_case(case, tmp_path / "run", env=env)
    assert not run.crash, run.crash
    assert run.exit_code == 0, run.output
    assert (run.record or {}).get("success") is True
    assert not [v for m in echoes if (v := run.script.verdict(m, True, ""))], run.script.describe()
    assert key not in run.output
    assert _leaks(run.out, key) == []
    assert REDACTED in (run.out / "plan" / "bt.json").read_text()
    units = [p.read_text() for p in (run.out / "plan").rglob("*.py")]
    assert any(f"token = '{REDACTED}'" in u for u in units)
    events = list(read_session(run.out / "session.jsonl"))
    kinds = {e["event"] for e in events if REDACTED in json.dumps(e)}
    assert {"llm", "analysis", "tree", "run_start", "deploy"} <= kinds


def test_a_key_only_the_provider_knows_is_redacted_too(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    key = "PLANTED-only-in-the-provider-777777"
    for name in ("OPENAI_API_KEY", "LAN2CB_API_KEY", "LAN2CB_MODEL", "LAN2CB_BASE_URL"):
        monkeypatch.delenv(name, raising=False)
    echoes = _echoing(mut.MAIN, key, faithful=False, error_first=False)
    script = mut.Script(mut.MAIN, echoes)
    with mut.FakeOpenAI() as fake:
        fake.responder = script
        provider = make_provider("openai/gpt-4.1", base_url=fake.base_url, timeout_s=10,
                                 sleep=lambda _s: None, env={"OPENAI_API_KEY": key})  # fmt: skip
        out = tmp_path / "run"
        # per-batch code calls: the script's slots are defined on that call order
        _, record = run_mission(load_mission(mut.DATASET / mut.MAIN), provider, out, gif=False,
                                options=PipelineOptions(code="ready"))  # fmt: skip
    assert record["mission_finished"] is True
    assert _leaks(out, key) == []
    assert REDACTED in (out / "plan" / "bt.json").read_text()
