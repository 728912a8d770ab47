"""Bad LLM replies for the mutation suite (``tests/test_mutations.py``), generated from the
reference replies of two dataset missions: deterministic (seeded), offline, served by the fake
OpenAI server to ``lan2cb run`` in-process.

A :class:`Mutation` replaces the reply to one call of one stage (its *slot*: the stage and which
call of that stage, ``occurrence``) with one or more :class:`~fake_openai.FakeReply` values. A
:class:`Script`, the fake server's ``responder``, serves them: it tells the stage of a request from
its first user message (each prompt template starts differently), its repair round from the number
of assistant messages, and which call of the stage it is from the messages themselves (a transport
retry and the repair rounds of a call repeat its first messages). Each slot has a queue: the
replies of the mutations planted there, in order, served to the next requests of the slot (the
first attempt, its retries, its repair rounds), then the slot's reference reply. It records what
it served (:class:`Served`) and the reason each repair request gave.

Several mutations share one run (:func:`plan_cases`): one queue per slot, each must-reject
mutation followed by the next one in the repair rounds (a *chain*), then the reference reply, and
several slots per run, so that more than 150 bad replies cost a few dozen runs. Some mutations also
run alone with ``--max-repairs 0``, where their reason must end the run; transport failures that
end the run always run alone.

The mutations (:func:`generate`): truncated, empty, prose and non-JSON replies, JSON of the wrong
type, wrong field types (``after: 2``, ``after: [[1, 2]]``, tasks as objects, ``robot_ids:
[true]``, strings for ints, nulls, huge numbers, NaN), unknown fields, duplicate ids, cycles,
all-Success trees, a 1000-action tree, code with syntax errors, forbidden imports, infinite loops,
exceptions, wrong function names or missing units, content as a list of parts, ``finish_reason:
"length"``, HTTP 500 / 429 / 4xx, dropped and truncated bodies, usage garbage ("many", negative,
huge), unicode junk (bidi controls, lone surrogates, NUL bytes), prose around JSON, and the API key
echoed.

Run some mutations alone, printing the console, the requests served and any traceback::

    .venv/bin/python tests/mutations.py tree/all_success code/
"""

from __future__ import annotations

import contextlib
import copy
import functools
import json
import random
import re
import sys
import traceback
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any
from unittest import mock

from typer.testing import CliRunner

import lan2cb.llm
from fake_openai import FakeOpenAI, FakeReply, FakeRequest
from lan2cb.cli import app
from lan2cb.llm.scripted import load_script

DATASET = Path(__file__).resolve().parent.parent / "data" / "missions"
SEED = 20240610
"""Seed of every random choice (truncation points, junk characters)."""

PLANTED_KEY = "sk-test-PLANTED-1234567890"
"""The API key of every mutation run; some replies echo it, and it must appear nowhere."""

MAIN = "A02_charging_pads_return"
"""The main mission: 2 robots, two actions in sequence, finished after 16 s simulated."""
REPLAN = "C09_fox_in_hen_yard"
"""The replanning mission: a trigger fires, the replan stage rewrites the dependency analysis."""
MAX_TIME = {MAIN: 25.0, REPLAN: 40.0}
"""Simulated seconds per run (the missions finish after 16.1 and 30.1 s)."""
CALL_ORDER: dict[str, tuple[tuple[str, int], ...]] = {
    MAIN: (("standardise", 0), ("dependencies", 0), ("tree", 0), ("ready", 0), ("code", 0),
           ("status", 0), ("ready", 1), ("code", 1), ("status", 1), ("ready", 2)),
    REPLAN: (("standardise", 0), ("dependencies", 0), ("tree", 0), ("code", 0), ("replan", 0),
             ("tree", 1), ("code", 1), ("code", 2)),
}  # fmt: skip
"""The slots of each mission in the order the pipeline calls them (ready/status: --faithful)."""
CHAIN = 4
"""Most mutations in one slot of a shared run (they use the repair rounds: ``--max-repairs 4``)."""
PER_RUN = 16
"""Most mutations in one shared run."""

DERAILERS = ("root_only_action", "huge_tree_1000_actions", "deep_tree_300_levels",
             "returns_none", "finished_returns_string", "mission_always_true", "not_yet_ready",
             "empty_statuses")  # fmt: skip
"""Mutations that, accepted, change the course of a run (see :attr:`Mutation.derails`)."""
RETRIED = ("http_500_once", "http_429_once", "http_503_twice", "http_500_echoes_key",
           "body_truncated", "connection_dropped")  # fmt: skip
"""Transport faults the client retries (see :attr:`Mutation.retried`)."""

STAGE_PROMPTS: tuple[tuple[str, str], ...] = (
    ("Rewrite the mission below into the standard form", "standardise"),
    ("Dependency analysis.", "dependencies"),
    ("Build the behavior tree of the mission.", "tree"),
    ("Write the code units of the action node", "code"),
    ("Write the mission finish unit.", "mission_code"),
    ("Which action nodes of this behavior tree are ready", "ready"),
    ("A trigger fired while the mission ran", "replan"),
)
"""How each stage's first user message starts (``prompts/templates/*.j2``)."""
_STATUS = re.compile(r"^Action node \d+ has just finished")
STAGES = ("standardise", "dependencies", "tree", "code", "ready", "status", "replan")
"""The stages the mutations cover."""

Expect = str
"""``"reject"``: a repair request with a reason follows, or the run ends with one; ``"accept"``:
the pipeline copes (no repair); ``"any"``: either."""


def request_slot(body: dict[str, Any] | None) -> tuple[str, int, str] | None:
    """The stage, repair round and identity of a chat-completions request body.

    Args:
        body: the decoded JSON body the fake server received.

    Returns:
        ``(stage, attempt, key)``: ``attempt`` counts the assistant messages (0 for the first
        request, 1 for the first repair ...); ``key`` is the same for every request of one call
        (its messages up to the first user message). None for a body of no known stage.

    Example:
        stage, attempt, _ = request_slot(fake.requests[0].body)
    """
    messages = (body or {}).get("messages")
    if not isinstance(messages, list):
        return None
    first = next((m for m in messages if isinstance(m, dict) and m.get("role") == "user"), None)
    if first is None or not isinstance(first.get("content"), str):
        return None
    text = first["content"]
    stage = next((s for prefix, s in STAGE_PROMPTS if text.startswith(prefix)), None)
    if stage is None and _STATUS.match(text):
        stage = "status"
    if stage is None:
        return None
    attempt = sum(1 for m in messages if isinstance(m, dict) and m.get("role") == "assistant")
    key = json.dumps(messages[: messages.index(first) + 1], sort_keys=True)
    return stage, attempt, key


_REASON = (
    re.compile(r"rejected:\n(.*?)\n\nReply again", re.DOTALL),
    re.compile(r"Problem:\n(.*?)\n\nReply with", re.DOTALL),
)


def repair_reason(body: dict[str, Any] | None) -> str:
    """The reason a repair request gives the LLM (the problems its last user message names).

    Args:
        body: a request body.

    Returns:
        Every problem the last user message names, joined by newlines; "" when it names none.

    Example:
        assert repair_reason(fake.requests[4].body)  # the repair said what was wrong
    """
    messages = (body or {}).get("messages") or []
    if not messages or not isinstance(messages[-1], dict):
        return ""
    text = str(messages[-1].get("content") or "")
    found = [m.strip() for pattern in _REASON for m in pattern.findall(text)]
    return "\n".join(f for f in found if f)


@dataclass(frozen=True)
class Mutation:
    """One bad reply (or a few) for one slot.

    Attributes:
        stage: the stage whose call is mutated.
        name: what is wrong, e.g. ``"all_success"``.
        replies: served, in order, to the next requests of the slot (attempts, retries, repairs).
        expect: ``"reject"``, ``"accept"`` or ``"any"`` (see :data:`Expect`).
        occurrence: which call of the stage (0: the first).
        mission: the mission whose reference replies it was made from.
        faithful: the slot exists only with ``--faithful`` (ready, status).
        fatal: it ends the run (it runs alone).
        solo: it runs alone with ``--max-repairs 0``: the run must end with its reason.
        unit: for code: the unit it breaks (``"execute"``, ``"finished"``, ``"mission"``),
            ``"all"`` or ``"some"`` (a cut reply: which depends on the cut); a repair round asks
            only for the units still failing, so in a slot only mutations breaking execute (or
            all units) lead or follow others.
        wire: a fault of the transport or the reply's shape around the reference text.
    """

    stage: str
    name: str
    replies: tuple[FakeReply, ...]
    expect: Expect = "any"
    occurrence: int = 0
    mission: str = MAIN
    faithful: bool = False
    fatal: bool = False
    solo: bool = False
    unit: str = "all"
    wire: bool = False

    @property
    def slot(self) -> tuple[str, int]:
        """``(stage, occurrence)``."""
        return self.stage, self.occurrence

    @property
    def id(self) -> str:
        """``stage[#occurrence][@mission]/name``, e.g. ``code#1/raises``, ``replan@C09/cycle``."""
        where = f"#{self.occurrence}" if self.occurrence else ""
        mission = "" if self.mission == MAIN else "@" + self.mission.split("_")[0]
        return f"{self.stage}{where}{mission}/{self.name}"

    def can_lead(self) -> bool:
        """Whether another mutation may follow it in its slot (it must be rejected, or retried
        by the client)."""
        reject = self.expect == "reject" and not self.fatal and self.unit in ("all", "execute")
        return reject or self.retried

    @property
    def retried(self) -> bool:
        """A transport fault the client retries: the retry gets the slot's next reply."""
        return self.wire and not self.fatal and self.name in RETRIED

    def can_follow(self) -> bool:
        """Whether it may follow a rejected mutation in its slot (for code: one that breaks the
        execute unit, or all of them; the repair round asks for execute only)."""
        return not self.fatal and (
            self.stage != "code" or self.wire or self.unit in ("all", "execute")
        )

    @property
    def derails(self) -> bool:
        """Accepted, it changes the course of the run (another tree, robots that stay, an early
        finish, text no later request can carry): the calls after its slot may not come, so only
        earlier slots share its run. (The other mutations, accepted, leave the run as the
        reference would: the later replies are the reference ones whatever the tree says.)"""
        return self.expect == "any" and (self.name in DERAILERS or "surrogate" in self.name)


@dataclass
class Served:
    """One request the script answered: its slot, repair round, what it got (a mutation id,
    ``"reference"`` or ``"none"``) and, for a repair, the reason the request gave."""

    stage: str
    occurrence: int
    attempt: int
    source: str
    reason: str = ""


class Script:
    """The fake server's responder: reference replies per slot, mutations where planted.

    Args:
        mission: the dataset mission whose ``reference.yaml`` is served.
        chains: the mutations of this run, in serving order per slot.

    Example:
        fake.responder = Script(MAIN, [mutation])
    """

    def __init__(self, mission: str, chains: Iterable[Mutation] = ()) -> None:
        self.reference = references(mission)
        self.pending: dict[tuple[str, int], deque[tuple[str, FakeReply]]] = {}
        for m in chains:
            self.pending.setdefault(m.slot, deque()).extend((m.id, r) for r in m.replies)
        self.calls: dict[str, dict[str, int]] = {}
        self.served: list[Served] = []

    def __call__(self, request: FakeRequest) -> FakeReply:
        """The reply to one request (see the module docstring)."""
        slot = request_slot(request.body)
        if slot is None:
            self.served.append(Served("?", -1, 0, "none"))
            return FakeReply(status=400, message="fake server: not a request of a known stage")
        stage, attempt, key = slot
        calls = self.calls.setdefault(stage, {})
        occurrence = calls.setdefault(key, len(calls))
        reason = repair_reason(request.body) if attempt else ""
        queue = self.pending.get((stage, occurrence))
        if queue:
            owner, reply = queue.popleft()
            self.served.append(Served(stage, occurrence, attempt, owner, reason))
            return reply
        texts = self.reference.get(stage, [])
        if occurrence >= len(texts):
            self.served.append(Served(stage, occurrence, attempt, "none", reason))
            return FakeReply(
                status=400, message=f"fake server: no reference reply for {stage} #{occurrence}"
            )
        self.served.append(Served(stage, occurrence, attempt, "reference", reason))
        return FakeReply(text=texts[occurrence], usage=(1000, 200))

    def verdict(self, mutation: Mutation, run_ok: bool, run_reason: str) -> str:
        """What went wrong with ``mutation`` in this run ("" when nothing did).

        Args:
            mutation: one of the script's mutations.
            run_ok: whether the run succeeded.
            run_reason: the run's reason when it did not.

        Returns:
            A one-line complaint, or "".

        Example:
            problems = [v for m in case.mutations if (v := script.verdict(m, ok, reason))]
        """
        mine = [i for i, s in enumerate(self.served) if s.source == mutation.id]
        if not mine:
            last = self.served[-1] if self.served else None
            where = f"{last.stage}#{last.occurrence} attempt {last.attempt}" if last else "none"
            return f"{mutation.id}: never served (the last request served: {where})"
        left = sum(1 for owner, _ in self.pending.get(mutation.slot, ()) if owner == mutation.id)
        if left and not mutation.fatal:
            return f"{mutation.id}: {left} of its replies were never asked for"
        last = self.served[mine[-1]]
        if mutation.retried:
            retry = next((s for s in self.served[mine[-1] + 1 :] if (s.stage, s.occurrence)
                          == mutation.slot), None)  # fmt: skip
            if retry is None or retry.attempt != last.attempt:
                return f"{mutation.id}: the client did not retry the request"
            return ""
        later = [
            s
            for s in self.served[mine[-1] + 1 :]
            if (s.stage, s.occurrence) == mutation.slot and s.attempt > last.attempt
        ]
        moved_on = any(
            (s.stage, s.occurrence) != mutation.slot for s in self.served[mine[-1] + 1 :]
        )
        if mutation.expect == "reject":
            if later and not later[0].reason:
                return f"{mutation.id}: the repair request gave no reason"
            if not later and (run_ok or moved_on):
                return f"{mutation.id}: accepted, but it should have been rejected"
            if not later and not run_reason:
                return f"{mutation.id}: rejected without a reason"
        if mutation.expect == "accept" and later:
            why = (later[0].reason.splitlines() or ["(no reason)"])[0][:200]
            return f"{mutation.id}: not accepted: {why}"
        return ""

    def describe(self) -> str:
        """The requests served, one line each (for failure messages)."""
        return "\n".join(
            f"  {s.stage}#{s.occurrence} attempt {s.attempt}: {s.source}"
            + (f" (repair: {s.reason.splitlines()[0][:160]})" if s.reason else "")
            for s in self.served
        )


@functools.cache
def _reference_pairs(mission: str) -> tuple[tuple[str, str], ...]:
    return tuple(load_script(DATASET / mission / "reference.yaml")[1])


def references(mission: str) -> dict[str, list[str]]:
    """The reference replies of a dataset mission, per stage, in call order; ``mission_code``
    (asked only when no action is ready at the start) is the first code reply's mission unit."""
    refs: dict[str, list[str]] = {}
    for stage, text in _reference_pairs(mission):
        refs.setdefault(stage, []).append(text)
    units = [b for b in _FENCED.findall(refs["code"][0]) if "def mission_finished(" in b]
    refs.setdefault("mission_code", [f"```python\n{units[0]}```"] if units else [])
    return refs


@dataclass
class Case:
    """One CLI run: a mission, ``--faithful`` or not, the repair rounds and its mutations.

    Attributes:
        id: the pytest id.
        mission: the dataset mission.
        faithful: run with ``--faithful``.
        max_repairs: ``--max-repairs`` (0 for solo mutations: the first bad reply ends the run).
        mutations: the mutations, in serving order per slot.
    """

    id: str
    mission: str
    faithful: bool
    max_repairs: int
    mutations: list[Mutation] = field(default_factory=list)

    def args(self, out: Path, base_url: str) -> list[str]:
        """The ``lan2cb run`` arguments."""
        args = ["run", str(DATASET / self.mission), "--out", str(out), "--no-gif",
                "--model", "openai/gpt-4.1", "--base-url", base_url,
                "--max-time", f"{MAX_TIME[self.mission]:g}", "--max-wall", "30",
                "--max-repairs", str(self.max_repairs)]  # fmt: skip
        return [*args, "--faithful"] if self.faithful else args


@dataclass
class Run:
    """What one case's run did: the CLI's result, the script's record, the run folder."""

    case: Case
    script: Script
    exit_code: int
    output: str
    exception: BaseException | None
    crash: str
    out: Path

    @property
    def record(self) -> dict[str, Any] | None:
        """``result.json``, or None when it is missing or unreadable."""
        try:
            return json.loads((self.out / "result.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None


ENV = {"OPENAI_API_KEY": PLANTED_KEY, "LAN2CB_MODEL": None, "LAN2CB_BASE_URL": None,
       "LAN2CB_API_KEY": None}  # fmt: skip
"""The environment of every run (the planted key; no other LLM configuration)."""


@contextlib.contextmanager
def no_backoff() -> Iterator[list[float]]:
    """Providers made by the CLI wait no time between retries; yields the waits asked for."""
    waits: list[float] = []
    real = lan2cb.llm.make_provider
    with mock.patch.object(
        lan2cb.llm, "make_provider", functools.partial(real, sleep=waits.append)
    ):
        yield waits


def run_case(case: Case, out: Path, env: dict[str, str | None] | None = None) -> Run:
    """Run ``case`` through ``lan2cb run`` in-process against a fresh fake server.

    Args:
        case: the case.
        out: the run folder.
        env: environment overrides on top of :data:`ENV`.

    Returns:
        The :class:`Run`.

    Example:
        run = run_case(Case("x", MAIN, False, 2, [mutation]), tmp_path / "run")
    """
    script = Script(case.mission, case.mutations)
    with FakeOpenAI() as fake, no_backoff():
        fake.responder = script
        result = CliRunner().invoke(app, case.args(out, fake.base_url), env={**ENV, **(env or {})})
    crash = ""
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        crash = "".join(traceback.format_exception(*result.exc_info)) if result.exc_info else ""
        crash = crash or repr(result.exception)
    return Run(case, script, result.exit_code, result.output, result.exception, crash, out)


# -- the generator ----------------------------------------------------------------------------


def _reply(text: str | None, **kw: Any) -> FakeReply:
    return FakeReply(text=text, usage=kw.pop("usage", (1000, 200)), **kw)


def _texts(*texts: str | None) -> tuple[FakeReply, ...]:
    return tuple(_reply(t) for t in texts)


def _junk(rng: random.Random, n: int) -> str:
    """Unicode junk: bidi controls, zero-width and combining marks, emoji, CJK, NUL, escapes."""
    pool = ["\u202e", "\u200b", "\u200d", "\u0301", "\ufeff", "\U0001f916", "\u6f22", "\u00e9",
            "\x00", "\x1b[31m", "\u2028", "{", "}", "[", "]", '"', "\\", "\ufffd"]  # fmt: skip
    return "".join(rng.choice(pool) for _ in range(n))


def _dump(data: Any) -> str:
    return json.dumps(data, indent=1)


def _text_mutations(stage: str, ref: str, rng: random.Random, kind: str) -> list[Mutation]:
    """What any reply's text may suffer; ``kind``: ``"json"``, ``"code"`` or ``"text"``."""
    cut = rng.randrange(len(ref) // 3, 2 * len(ref) // 3)
    out = [
        Mutation(stage, "empty", _texts(""), "reject"),
        Mutation(stage, "blank", _texts("  \n\t \n"), "reject"),
        Mutation(stage, "truncated_mid", _texts(ref[:cut]), "any" if kind == "text" else "reject"),
        Mutation(stage, "prose_only", _texts("I'm sorry, but I can't help with that."), "reject"),
        Mutation(stage, "unicode_junk", _texts(_junk(rng, 80)), "reject"),
        Mutation(stage, "null_content", (_reply(None),), "reject"),
        Mutation(stage, "prose_around", _texts(f"Sure! Here it is.\n\n{ref}\n\nAnything else?")),
        Mutation(stage, "junk_before", _texts(_junk(rng, 12) + "\n" + ref)),
        Mutation(
            stage, "finish_length_cut", (_reply(ref[:cut], finish_reason="length"),), "reject"
        ),
    ]
    if kind == "json":
        brace = ref.index("{") + 1
        deep = "[" * 100_000 + "]" * 100_000
        out += [
            Mutation(stage, "fenced", _texts(f"```json\n{ref.strip()}\n```"), "accept"),
            Mutation(stage, "not_json", _texts("tasks: 1, 2; the tree: Sequence(a, b)"), "reject"),
            Mutation(stage, "json_list", _texts("[]"), "reject"),
            Mutation(stage, "json_string", _texts(json.dumps(ref))),
            Mutation(stage, "json_number", _texts("42"), "reject"),
            Mutation(stage, "json_null", _texts("null"), "reject"),
            Mutation(stage, "single_quotes", _texts(ref.replace('"', "'"))),
            Mutation(
                stage,
                "deep_nesting",
                _texts(f'{ref[:brace]}"deep": {deep}, {ref[brace:]}'),
                "reject",
            ),
        ]
    return out


def _wire_mutations(stage: str, ref: str, rng: random.Random) -> list[Mutation]:
    """Faults of the transport and of the reply's shape around the reference text."""
    cut = rng.randrange(len(ref) // 3, 2 * len(ref) // 3)
    later = (FakeReply(status=503, headers={"Retry-After": "0"}),) * 2
    raw = [
        ("content_list", (_reply(None, content=[{"type": "text", "text": ref}]),), "accept"),
        (
            "content_list_split",
            (
                _reply(
                    None,
                    content=[
                        {"type": "text", "text": ref[:cut]},
                        {"type": "text", "text": ref[cut:]},
                    ],
                ),
            ),
            "accept",
        ),
        ("content_list_garbage", (_reply(None, content=[1, None, {"type": "x"}]),), "any"),
        ("content_object", (_reply(None, content={"text": ref}),), "any"),
        ("finish_length_full", (_reply(ref, finish_reason="length"),), "any"),
        ("finish_content_filter", (_reply(ref, finish_reason="content_filter"),), "any"),
        ("http_500_once", (FakeReply(status=500),), "accept"),
        ("http_429_once", (FakeReply(status=429, headers={"Retry-After": "0"}),), "accept"),
        ("http_503_twice", later, "accept"),
        ("http_500_echoes_key", (FakeReply(status=500, echo_auth=True),), "accept"),
        ("body_truncated", (FakeReply(fault="truncated", text=ref),), "accept"),
        ("connection_dropped", (FakeReply(fault="drop"),), "accept"),
        ("usage_many", (_reply(ref, usage=("many", "lots")),), "accept"),
        ("usage_negative", (_reply(ref, usage=(-5, -1)),), "accept"),
        ("usage_huge", (_reply(ref, usage=(10**30, 10**30)),), "any"),
        ("usage_float_null", (_reply(ref, usage=(12.5, None)),), "accept"),
        ("no_usage", (_reply(ref, usage=None),), "accept"),
        ("other_model_label", (_reply(ref, model="gpt-0-mini"),), "accept"),
    ]
    return [Mutation(stage, n, r, e, wire=True) for n, r, e in raw]


def _fatal_mutations(stage: str) -> list[Mutation]:
    """Failures that end the run: the client gives up, or must not retry."""
    retry_after = {"Retry-After": "0"}
    raw = [
        ("http_500_always", (FakeReply(status=500),) * 5),
        ("http_429_always", (FakeReply(status=429, headers=retry_after),) * 5),
        ("http_400", (FakeReply(status=400, message="bad request"),)),
        ("http_401_echoes_key", (FakeReply(status=401, echo_auth=True),)),
        ("http_404", (FakeReply(status=404, message="no such model"),)),
    ]
    return [Mutation(stage, n, r, "reject", fatal=True, wire=True) for n, r in raw]


def _standardise(ref: str, rng: random.Random) -> list[Mutation]:
    s = "standardise"
    key_line = f"Assumptions (key {PLANTED_KEY}):\n- api key: {PLANTED_KEY}"
    return [
        *_text_mutations(s, ref, rng, "text"),
        Mutation(s, "no_task_numbers", _texts(re.sub(r"\[(\d+)\]", r"(\1)", ref)), "reject"),
        Mutation(s, "key_echoed", _texts(ref.replace("Assumptions:", key_line, 1)), "accept"),
        Mutation(s, "huge_text", _texts(ref + ("\nfiller " * 30_000))),
        Mutation(s, "nul_bytes", _texts(ref.replace("Tasks:", "Tasks:\x00\x00", 1))),
        Mutation(s, "lone_surrogate", _texts(ref.replace("Tasks:", "Tasks: \ud800", 1))),
        Mutation(s, "bidi_controls", _texts("\u202e" + ref + "\u202c")),
        Mutation(s, "crlf", _texts(ref.replace("\n", "\r\n")), "accept"),
    ]


Edit = Callable[[dict[str, Any]], Any]
"""Changes JSON data in place (returns None) or returns the data to send instead."""


def _json_mutation(stage: str, base: Any, name: str, change: Edit | str, expect: Expect,
                   **kw: Any) -> Mutation:  # fmt: skip
    if isinstance(change, str):
        text = change
    else:
        data = copy.deepcopy(base)
        result = change(data)
        text = _dump(data if result is None else result)
    return Mutation(stage, name, _texts(text), expect, **kw)


def _dependencies(stage: str, ref: str, rng: random.Random, mission: str) -> list[Mutation]:
    """The dependency analysis (``stage`` ``"dependencies"`` or ``"replan"``)."""
    base = json.loads(ref)

    def m(name: str, change: Edit | str, expect: Expect = "any") -> Mutation:
        return _json_mutation(stage, base, name, change, expect, mission=mission)

    first, last = base["tasks"][0]["id"], base["tasks"][-1]["id"]

    def each_task(**fields: Any) -> Edit:
        def change(d: dict[str, Any]) -> None:
            for t in d["tasks"]:
                t.update(copy.deepcopy(fields))

        return change

    def ids(value: Callable[[int], Any]) -> Edit:
        def change(d: dict[str, Any]) -> None:
            for t in d["tasks"]:
                t["id"] = value(t["id"])
            for e in d["dependencies"]:
                e["task"] = value(e["task"])
                e["after"] = [value(a) for a in e["after"]]

        return change

    def edges(*pairs: Any) -> Edit:
        return lambda d: d.update(dependencies=[dict(p) for p in pairs])

    def cycle(d: dict[str, Any]) -> None:
        if len(d["tasks"]) < 2:
            d["tasks"].append({"id": first + 1, "robots": [0], "description": "b"})
        other = d["tasks"][1]["id"]
        d["dependencies"] = [{"task": other, "after": [first]}, {"task": first, "after": [other]}]

    def unknown_fields(d: dict[str, Any]) -> None:
        d.update(notes="extra", version=2)
        for t in d["tasks"]:
            t["priority"] = "high"

    def key_echoed(d: dict[str, Any]) -> None:
        d["tasks"][0]["description"] += f" (auth: Bearer {PLANTED_KEY})"

    tasks_1000 = {"tasks": [{"id": i, "robots": [0], "description": f"task {i}"}
                            for i in range(1, 1001)], "dependencies": []}  # fmt: skip
    return [
        *[replace(t, mission=mission) for t in _text_mutations(stage, ref, rng, "json")],
        m(
            "tasks_as_object",
            lambda d: dict(d, tasks={str(t["id"]): t for t in d["tasks"]}),
            "reject",
        ),
        m("tasks_empty", lambda d: d.update(tasks=[]), "reject"),
        m(
            "tasks_strings",
            lambda d: d.update(tasks=[t["description"] for t in d["tasks"]]),
            "reject",
        ),
        m("tasks_null", lambda d: d.update(tasks=None), "reject"),
        m("ids_as_strings", ids(str)),
        m("ids_null", ids(lambda _i: None), "reject"),
        m("ids_true", ids(lambda _i: True), "reject"),
        m("ids_float", ids(lambda i: i + 0.5), "reject"),
        m("ids_huge", ids(lambda i: 10**30 + i)),
        m("ids_negative", ids(lambda i: -i)),
        m("ids_nan", _dump(base).replace(f'"id": {first}', '"id": NaN', 1), "reject"),
        m("ids_infinity", _dump(base).replace(f'"id": {first}', '"id": -Infinity', 1), "reject"),
        m("duplicate_ids", lambda d: d["tasks"].append(dict(d["tasks"][0])), "reject"),
        m("unknown_fields", unknown_fields, "accept"),
        m("robots_true", each_task(robots=[True])),
        m("robots_string", each_task(robots="all")),
        m("description_null", each_task(description=None)),
        m("description_huge", each_task(description="go " * 20_000)),
        m("tasks_1000", lambda d: tasks_1000),
        m(
            "deps_as_object",
            lambda d: d.update(dependencies={"task": last, "after": [first]}),
            "reject",
        ),
        m("deps_string", lambda d: d.update(dependencies="none"), "reject"),
        m("deps_null", lambda d: d.update(dependencies=None)),
        m("deps_missing", lambda d: {"tasks": d["tasks"]}),
        m("edge_not_object", lambda d: d.update(dependencies=[last, first]), "reject"),
        m("edge_without_task", edges({"after": [first]}), "reject"),
        m("after_int", edges({"task": last, "after": first}), "reject"),
        m("after_nested", edges({"task": last, "after": [[first, last]]}), "reject"),
        m("after_string", edges({"task": last, "after": str(first)}), "reject"),
        m("after_null", edges({"task": last, "after": None})),
        m("after_unknown", edges({"task": last, "after": [99]}), "reject"),
        m("after_self", edges({"task": last, "after": [last]}), "reject"),
        m("cycle", cycle, "reject"),
        m("trailing_comma", _dump(base)[:-1].rstrip() + ",\n}"),
        m("two_objects", ref.strip() + "\n" + ref.strip()),
        m("key_echoed", key_echoed, "accept"),
    ]


def _walk(node: dict[str, Any]) -> Iterator[dict[str, Any]]:
    yield node
    for child in node.get("children") or []:
        yield from _walk(child)


def _actions(tree: dict[str, Any]) -> list[dict[str, Any]]:
    return [n for n in _walk(tree) if n.get("node_type") == "Action"]


def _tree(ref: str, rng: random.Random) -> list[Mutation]:
    s = "tree"
    base = json.loads(ref)

    def m(name: str, change: Edit | str, expect: Expect = "any") -> Mutation:
        return _json_mutation(s, base, name, change, expect)

    def each_action(**fields: Any) -> Edit:
        def change(d: dict[str, Any]) -> None:
            for a in _actions(d):
                a.update(copy.deepcopy(fields))

        return change

    def each_node(change: Callable[[dict[str, Any]], Any]) -> Edit:
        return lambda d: [change(n) for n in _walk(d)] and None

    def huge(d: dict[str, Any]) -> dict[str, Any]:
        template = _actions(d)[0]
        children = [dict(copy.deepcopy(template), idx=i, task_name=f"action {i}")
                    for i in range(1, 1001)]  # fmt: skip
        return dict(d, node_type="Parallel", children=children)

    def deep(d: dict[str, Any]) -> dict[str, Any]:
        node = _actions(d)[0]
        for i in range(300):
            node = {"idx": 1000 + i, "node_type": "Sequence", "task_name": f"level {i}",
                    "children": [node]}  # fmt: skip
        return dict(node, idx=0)

    def key_echoed(d: dict[str, Any]) -> None:
        a = _actions(d)[0]
        a["hints"] = f"{a.get('hints', '')}; api_key={PLANTED_KEY}"

    first = _actions(base)[0]["idx"]
    with_points = _dump(dict(base, children=[dict(a, points=[[1.25, 2.5]]) for a in
                                             base["children"]]))  # fmt: skip
    return [
        *_text_mutations(s, ref, rng, "json"),
        m("all_success", each_node(lambda n: n.update(status="Success")), "reject"),
        m("root_failure", lambda d: d.update(status="Failure"), "reject"),
        m("status_unknown", each_action(status="Done"), "reject"),
        m("robot_ids_true", each_action(robot_ids=[True]), "reject"),
        m("robot_ids_strings", each_action(robot_ids=["0", "1"])),
        m("robot_ids_unknown", each_action(robot_ids=[7]), "reject"),
        m("robot_ids_empty", each_action(robot_ids=[]), "reject"),
        m("robot_ids_null", each_action(robot_ids=None), "reject"),
        m("robot_ids_nested", each_action(robot_ids=[[0, 1]]), "reject"),
        m("robot_ids_huge", each_action(robot_ids=[10**30]), "reject"),
        m("robot_ids_float", each_action(robot_ids=[0.5]), "reject"),
        m("idx_duplicate", each_action(idx=first), "reject"),
        m("idx_string", each_node(lambda n: n.update(idx=str(n["idx"])))),
        m("idx_null", each_action(idx=None), "reject"),
        m("idx_huge", lambda d: _actions(d)[0].update(idx=10**30)),
        m("idx_missing", lambda d: _actions(d)[0].pop("idx") and None, "reject"),
        m("node_type_unknown", lambda d: d.update(node_type="Selector"), "reject"),
        m("node_type_missing", lambda d: _actions(d)[0].pop("node_type") and None, "reject"),
        m("action_type_unknown", each_action(action_type="teleport"), "reject"),
        m(
            "action_with_children",
            lambda d: _actions(d)[0].update(children=[copy.deepcopy(_actions(base)[-1])]),
            "reject",
        ),
        m("no_children", lambda d: d.update(children=[]), "reject"),
        m("children_object", lambda d: d.update(children={"a": d["children"][0]}), "reject"),
        m("children_string", lambda d: d.update(children="all of them"), "reject"),
        m("points_string", each_action(points="many"), "reject"),
        m("points_flat", each_action(points=[1.0, 2.0]), "reject"),
        m("points_huge", each_action(points=[[1e308, 1e308]])),
        m("points_nan", with_points.replace("1.25", "NaN", 1), "reject"),
        m("points_infinity", with_points.replace("2.5", "Infinity", 1), "reject"),
        m("region_ids_unknown", each_action(region_ids=[9]), "reject"),
        m("object_ids_unknown", each_action(object_ids=[9])),
        m("task_name_number", each_action(task_name=42)),
        m("finish_condition_null", each_action(finish_condition=None)),
        m("unknown_fields", each_node(lambda n: n.update(comment="x", weight=3))),
        m("root_only_action", lambda d: _actions(d)[0]),
        m("huge_tree_1000_actions", huge),
        m("deep_tree_300_levels", deep),
        m("tree_in_list", lambda d: [d]),
        m("key_echoed", key_echoed, "accept"),
    ]


_FENCED = re.compile(r"```python\n(.*?)```", re.DOTALL)


def _code(ref: str, rng: random.Random, occurrence: int, mission: str) -> list[Mutation]:
    """Code replies: fenced units ``# node <idx> execute`` / ``finished`` (and the mission unit in
    the first call)."""
    s = "code"
    blocks = _FENCED.findall(ref)
    execute = next(i for i, b in enumerate(blocks) if "def execute(" in b)
    finished = next((i for i, b in enumerate(blocks) if "def finished(" in b), None)
    mission_unit = next((i for i, b in enumerate(blocks) if "def mission_finished(" in b), None)

    def render(bs: list[str]) -> str:
        return "\n\n".join(f"```python\n{b}```" for b in bs)

    def m(name: str, text: str, expect: Expect = "any", unit: str = "execute") -> Mutation:
        return Mutation(s, name, _texts(text), expect, occurrence=occurrence, mission=mission,
                        unit=unit)  # fmt: skip

    def block(i: int, change: Callable[[str], str]) -> str:
        bs = list(blocks)
        bs[i] = change(bs[i])
        return render(bs)

    def prelude(stmt: str, i: int = execute) -> str:
        """``stmt`` as the first statement of block ``i``'s function."""
        body = "    " + stmt.replace("\n", "\n    ") + "\n"
        return block(i, lambda b: re.sub(r"(def \w+\([^)]*\):\n)", lambda g: g.group(1) + body,
                                         b, count=1))  # fmt: skip

    def drop(i: int) -> str:
        return render([b for j, b in enumerate(blocks) if j != i])

    header = re.compile(r"def execute\(state, lib, memory\):")
    # a cut reply breaks some units (which: it depends): it neither leads nor follows in a chain
    text = [replace(t, occurrence=occurrence, mission=mission,
                    unit="some" if t.name in ("truncated_mid", "finish_length_cut") else "all")
            for t in _text_mutations(s, ref, rng, "code")]  # fmt: skip
    no_colon = block(execute, lambda b: header.sub("def execute(state, lib, memory)", b))
    out = [
        *text,
        m("syntax_error", no_colon, "reject"),
        m("indentation_error", prelude("x = 1\n      y = 2"), "reject"),
        m("forbidden_import", prelude("import os"), "reject"),
        m("forbidden_dunder", prelude("().__class__.__bases__[0].__subclasses__()"), "reject"),
        m("open_file", prelude("open('/etc/passwd').read()"), "reject"),
        m("eval_call", prelude("eval('1 + 1')"), "reject"),
        m("infinite_loop", prelude("while True:\n    pass"), "reject"),
        m("raises", prelude("raise RuntimeError('boom')"), "reject"),
        m("zero_division", prelude("x = 1 / 0"), "reject"),
        m("recursion", prelude("return execute(state, lib, memory)"), "reject"),
        m("memory_bomb", prelude("x = [0] * (10 ** 10)"), "reject"),
        m("sleeps", prelude("import time\ntime.sleep(5)"), "reject"),
        m("generator", prelude("yield {}"), "reject"),
        m("returns_string", prelude("return 'go'"), "reject"),
        m("returns_unknown_robot", prelude("return {7: lib.commands.stop()}"), "reject"),
        m("returns_none", prelude("return None")),
        m("bad_lib_call", prelude("lib.commands.go_to()"), "reject"),
        m("unknown_robot_state", prelude("state.robot(99)"), "reject"),
        m("top_level_code", block(execute, lambda b: b + "print('loaded')\n"), "reject"),
        m(
            "wrong_function_name",
            block(execute, lambda b: b.replace("def execute(", "def run(")),
            "reject",
        ),
        m(
            "wrong_signature",
            block(execute, lambda b: header.sub("def execute(state):", b)),
            "reject",
        ),
        m(
            "wrong_node_header",
            block(execute, lambda b: re.sub(r"# node \d+", "# node 97", b)),
            "reject",
        ),
        m("missing_execute", drop(execute), "reject"),
        m("nul_byte", prelude("# \x00")),
        m("lone_surrogate_comment", prelude("# \ud800 robots")),
        m("long_line", prelude("x = '" + "a" * 100_000 + "'")),
        m("key_echoed", prelude(f"# the key is {PLANTED_KEY}\nkey = '{PLANTED_KEY}'"), "accept"),
        m("no_fences", "\n\n".join(blocks), unit="all"),
        m("duplicate_blocks", render([blocks[execute], *blocks]), unit="all"),
        m("crlf", render(blocks).replace("\n", "\r\n"), "accept", unit="all"),
        m("tabs", render([b.replace("    ", "\t") for b in blocks]), unit="all"),
    ]
    if finished is not None:
        out += [
            m("missing_finished", drop(finished), "reject", unit="finished"),
            m(
                "finished_raises",
                prelude("raise ValueError('no')", finished),
                "reject",
                unit="finished",
            ),
            m("finished_returns_string", prelude("return 'soon'", finished), unit="finished"),
        ]
    if mission_unit is not None:
        out += [
            m("missing_mission_unit", drop(mission_unit), "reject", unit="mission"),
            m(
                "mission_unit_raises",
                prelude("raise KeyError('x')", mission_unit),
                "reject",
                unit="mission",
            ),
            m("mission_always_true", prelude("return True", mission_unit), unit="mission"),
        ]
    return out


def _ready(occurrence: int, ref: str) -> list[Mutation]:
    s = "ready"
    ready = json.loads(ref)["ready"]

    def m(name: str, data: Any, expect: Expect = "any") -> Mutation:
        text = data if isinstance(data, str) else json.dumps(data)
        return Mutation(s, name, _texts(text), expect, occurrence=occurrence, faithful=True)

    return [
        m("unknown_idx", {"ready": [99]}, "reject"),
        m("root_idx", {"ready": [0]}, "reject"),
        m("idx_true", '{"ready": [true]}', "reject"),
        m("idx_float", {"ready": [1.0]}),
        m("idx_string", {"ready": ["1"]}),
        m("idx_huge", {"ready": [10**30]}, "reject"),
        m("idx_nan", '{"ready": [NaN]}', "reject"),
        m("ready_string", {"ready": "1"}, "reject"),
        m("ready_null", {"ready": None}, "reject"),
        m("ready_object", {"ready": {"1": True}}, "reject"),
        m("wrong_key", {"nodes": [1]}, "reject"),
        m("empty_reply", "", "reject"),
        m("prose", "Node 1 is ready.", "reject"),
        m("duplicates", {"ready": [1, 1]}),
        m("not_yet_ready", {"ready": [2]}),
        m("key_echoed", {"ready": ready, "note": PLANTED_KEY}, "accept"),
        Mutation(
            s,
            "http_500_once",
            (FakeReply(status=500),),
            "accept",
            occurrence=occurrence,
            faithful=True,
            wire=True,
        ),
    ]


def _status(occurrence: int, ref: str) -> list[Mutation]:
    s = "status"
    good = json.loads(ref)["statuses"]
    idx = next(k for k in good if k != "0")

    def m(name: str, data: Any, expect: Expect = "any") -> Mutation:
        text = data if isinstance(data, str) else json.dumps(data)
        return Mutation(s, name, _texts(text), expect, occurrence=occurrence, faithful=True)

    everything = {str(i): "Success" for i in range(3)}
    return [
        m("unknown_status", {"statuses": {idx: "Done"}}, "reject"),
        m("lowercase_status", {"statuses": {idx: "success"}}),
        m("wrong_outcome", {"statuses": {idx: "Failure"}}, "reject"),
        m("unknown_idx", {"statuses": {**good, "99": "Success"}}, "reject"),
        m("all_success", {"statuses": everything}, "reject" if occurrence == 0 else "any"),
        m("statuses_list", {"statuses": [idx, "Success"]}, "reject"),
        m("statuses_null", {"statuses": None}, "reject"),
        m("status_number", {"statuses": {idx: 1}}, "reject"),
        m("idx_not_a_number", {"statuses": {"first": "Success", **good}}),
        m("empty_statuses", {"statuses": {}}),
        m("wrong_key", {"status": good}, "reject"),
        m("unknown_fields", {"statuses": good, "why": "done"}, "accept"),
        m("truncated", json.dumps({"statuses": good})[:14], "reject"),
        m("key_echoed", {"statuses": good, "auth": PLANTED_KEY}, "accept"),
    ]


SOLO: dict[str, tuple[str, ...]] = {
    "standardise": ("empty", "no_task_numbers"),
    "dependencies": ("cycle", "after_nested"),
    "tree": ("all_success", "robot_ids_true", "finish_length_cut"),
    "code": ("syntax_error", "infinite_loop"),
    "ready": ("unknown_idx",),
    "status": ("unknown_idx",),
    "replan": ("cycle",),
}
"""Mutations also run alone with ``--max-repairs 0``: their reason must end the run (the first
of each name in a stage)."""

FATAL: dict[str, tuple[str, ...]] = {
    "standardise": ("http_500_always",),
    "tree": ("http_429_always", "http_401_echoes_key", "http_404"),
    "code": ("http_429_always",),
}
"""The transport failures that end the run, per stage."""

SPREAD: dict[str, tuple[tuple[str, int], ...]] = {
    "standardise": ((MAIN, 0), (REPLAN, 0)),
    "dependencies": ((MAIN, 0), (REPLAN, 0)),
    "tree": ((MAIN, 0), (REPLAN, 1), (REPLAN, 0)),
    "code": ((MAIN, 0), (MAIN, 1), (REPLAN, 1), (REPLAN, 0)),
    "replan": ((REPLAN, 0),),
}
"""The slots a stage's mutations are spread over, turn about: the same kind of bad reply to
another call (the tree after a replan, the code of a later action) and fewer mutations per slot
(a run takes one chain per slot)."""

_LATER_READY = ("unknown_idx", "root_idx", "idx_true", "ready_null", "not_yet_ready",
                "key_echoed", "http_500_once")  # fmt: skip
_LATER_STATUS = ("unknown_status", "wrong_outcome", "unknown_idx", "all_success",
                 "statuses_null", "empty_statuses", "key_echoed")  # fmt: skip
_REPLAN_NAMES = ("empty", "truncated_mid", "prose_around", "json_list", "tasks_as_object",
                 "ids_as_strings", "duplicate_ids", "cycle", "after_int", "after_nested",
                 "after_unknown", "after_self", "robots_true", "unknown_fields", "key_echoed",
                 "finish_length_cut", "deep_nesting", "tasks_1000", "deps_null",
                 "ids_nan")  # fmt: skip


def _builders(stage: str, rng: random.Random) -> Callable[[str], list[Mutation]]:
    """The mutation builder of a stage's reply (a reference text in, mutations out)."""
    if stage == "standardise":
        return lambda ref: _standardise(ref, rng)
    if stage in ("dependencies", "replan"):
        return lambda ref: _dependencies(stage, ref, rng, MAIN)
    if stage == "tree":
        return lambda ref: _tree(ref, rng)
    return lambda ref: _code(ref, rng, 0, MAIN)


def _spread(stage: str, rng: random.Random) -> list[Mutation]:
    """A stage's mutations, the i-th on the i-th slot of :data:`SPREAD` (turn about; a kind a
    slot's reply cannot have, e.g. a missing mission unit in a later code call, goes to the
    next slot that can)."""
    build = _builders(stage, rng)
    per_slot = []
    for mission, occurrence in SPREAD[stage]:
        ref = references(mission)["replan" if stage == "replan" else stage][occurrence]
        made = {m.name: replace(m, mission=mission, occurrence=occurrence) for m in build(ref)}
        made.update(
            (m.name, replace(m, mission=mission, occurrence=occurrence))
            for m in _wire_mutations(stage, ref, rng) + _fatal_mutations(stage)
        )
        per_slot.append(made)
    names = list(per_slot[0])
    names += [n for made in per_slot[1:] for n in made if n not in names]
    out = []
    turns = {True: 0, False: 0}  # leaders and the others take turns apart: as many per slot
    for name in names:
        first = next(made[name] for made in per_slot if name in made)
        turn = turns[first.can_lead()]
        turns[first.can_lead()] += 1
        for j in range(len(per_slot)):
            made = per_slot[(turn + j) % len(per_slot)]
            if name in made:
                out.append(made[name])
                break
    return out


def generate(seed: int = SEED) -> list[Mutation]:
    """Every mutation, in a fixed order (the same for the same seed).

    Args:
        seed: the seed of the random choices.

    Returns:
        The mutations of every stage: standardise, dependencies, tree and code spread over the
        calls of the main and the replanning mission (:data:`SPREAD`), replan on the replanning
        mission, ready and status (``--faithful``) on the main one; the transport faults (wire
        mutations) on each of standardise, dependencies, tree and code in turn.

    Example:
        ids = [m.id for m in generate()]
    """
    rng = random.Random(seed)
    wire = [m.name for m in _wire_mutations("x", "{}" * 10, rng)]
    out: list[Mutation] = []
    stages = ("standardise", "dependencies", "tree", "code")
    for i, stage in enumerate(stages):
        mutations = _spread(stage, rng)
        for m in mutations:
            if m.fatal and m.name not in FATAL.get(stage, ()):
                continue
            if m.name in wire and wire.index(m.name) % len(stages) != i:
                continue  # each wire mutation on one of the four stages
            out.append(m)
    out += [m for m in _spread("replan", rng) if m.name in _REPLAN_NAMES]
    main = references(MAIN)
    for occurrence, ref in enumerate(main["ready"]):
        out += [m for m in _ready(occurrence, ref) if occurrence == 0 or m.name in _LATER_READY]
    for occurrence, ref in enumerate(main["status"]):
        out += [m for m in _status(occurrence, ref) if occurrence == 0 or m.name in _LATER_STATUS]
    seen: set[tuple[str, str]] = set()
    result = []
    for m in out:
        solo = m.name in SOLO.get(m.stage, ()) and (m.stage, m.name) not in seen
        seen.add((m.stage, m.name))
        result.append(replace(m, solo=solo))
    return result


def _chains(pool: list[Mutation]) -> list[list[Mutation]]:
    """The mutations of one slot as chains: up to :data:`CHAIN` replies the pipeline sees, all
    but the last must be rejected (each leaves the slot's next repair round to the next), after
    up to two transport faults the client retries (each leaves the retry to the next)."""
    passers = [m for m in pool if m.retried]
    leaders = [m for m in pool if m.can_lead() and not m.retried]
    others = [m for m in pool if not m.can_lead()]
    chains: list[list[Mutation]] = []
    while leaders or others or passers:
        chain = passers[:2] + leaders[: CHAIN - 1]
        del passers[:2], leaders[: CHAIN - 1]
        tail = next((m for m in others if m.can_follow() or not chain), None)
        if tail is not None:
            others.remove(tail)
            chain.append(tail)
        elif leaders:
            chain.append(leaders.pop(0))
        elif not chain:  # only tails that cannot follow: one chain each
            chain = [others.pop(0)]
        chains.append(chain)
    return chains


def _fits(run: Case, chain: list[Mutation], order: dict[tuple[str, int], int]) -> bool:
    """Whether ``chain`` may join ``run``: room left, its slot free, and no derailing chain with
    a slot called later than another's (``order``: each slot's place in the call order). A run
    joined by a ready/status chain becomes ``--faithful``."""
    at = order[chain[0].slot]
    taken = [order[o.slot] for o in run.mutations]
    stop = min((order[o.slot] for o in run.mutations if o.derails), default=len(order))
    return (
        len(run.mutations) + len(chain) <= PER_RUN
        and at not in taken
        and at < stop
        and (not chain[-1].derails or all(t < at for t in taken))
    )


def plan_cases(mutations: list[Mutation]) -> list[Case]:
    """Group the mutations into runs.

    Solo mutations run alone with ``--max-repairs 0``, fatal ones alone. The others share runs
    (``--max-repairs`` :data:`CHAIN`): one chain per slot (:func:`_chains`), at most
    :data:`PER_RUN` mutations to a run, a chain that may derail the run only with chains of
    earlier slots; runs with ready/status mutations are ``--faithful``.
    Three control runs get no mutation at all.

    Args:
        mutations: from :func:`generate`.

    Returns:
        The runs, in a fixed order.

    Example:
        cases = plan_cases(generate())
    """
    cases = [Case(f"control-{m.split('_')[0]}{'-faithful' * f}", m, f, CHAIN)
             for m, f in ((MAIN, False), (MAIN, True), (REPLAN, False))]  # fmt: skip
    slots: dict[str, dict[tuple[str, int], list[Mutation]]] = {}
    for m in mutations:
        if m.solo or m.fatal:
            cases.append(Case(f"alone-{m.id}", m.mission, m.faithful, 0, [m]))
        else:
            slots.setdefault(m.mission, {}).setdefault(m.slot, []).append(m)
    for mission, by_slot in slots.items():
        order = {slot: i for i, slot in enumerate(CALL_ORDER[mission])}
        chains = [c for pool in by_slot.values() for c in _chains(pool)]
        # the chains that derail a run first, latest slots first (their company: earlier slots),
        # then the faithful ones, then the rest
        chains.sort(key=lambda c: (not c[-1].derails, -order[c[0].slot] if c[-1].derails else 0,
                                   not any(m.faithful for m in c)))  # fmt: skip
        runs: list[Case] = []
        for chain in chains:
            faithful = any(m.faithful for m in chain)
            fitting = [r for r in runs if _fits(r, chain, order)]
            home = next((r for r in fitting if r.faithful == faithful), None)
            home = home or next(iter(fitting), None)
            if home is None:
                home = Case("", mission, faithful, CHAIN)
                runs.append(home)
            home.faithful = home.faithful or faithful
            home.mutations.extend(chain)
        for i, run in enumerate(runs):
            run.id = (
                f"shared-{mission.split('_')[0]}-{'faithful' if run.faithful else 'plain'}-{i:02d}"
            )
        cases += runs
    return cases


def main(argv: list[str]) -> int:
    """Run the mutations whose ids start with one of ``argv``, each alone (``--max-repairs 0``
    for solo ones, else 2), and print each run's console, the requests served and any traceback.
    """
    import tempfile

    for m in [m for m in generate() if any(m.id.startswith(a) for a in argv)]:
        case = Case(m.id, m.mission, m.faithful, 0 if m.solo else 2, [m])
        with tempfile.TemporaryDirectory() as tmp:
            run = run_case(case, Path(tmp) / "run")
            record = run.record or {}
        print(f"== {m.id}: exit {run.exit_code}, stop {record.get('stop_reason')}")
        print(run.output.rstrip())
        print(run.script.describe())
        print(run.crash, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
