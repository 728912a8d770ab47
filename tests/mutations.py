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
several slots per run, so that more than 400 bad replies cost a few dozen runs. Some mutations also
run alone with ``--max-repairs 0``, where their reason must end the run; transport failures that
end the run always run alone. Mutations that need more ``lan2cb run`` options
(:attr:`Mutation.options`: ``--no-template``, ``--max-cost``) share runs only among themselves.

The mutations (:func:`mutation_catalog.generate`): truncated, empty, prose and non-JSON replies, JSON of the wrong
type, wrong field types (``after: 2``, ``after: [[1, 2]]``, tasks as objects, ``robot_ids:
[true]``, strings for ints, nulls, huge numbers, NaN), unknown fields, duplicate ids, cycles,
all-Success trees, a 1000-action tree, code with syntax errors, forbidden imports, infinite loops,
exceptions, wrong function names or missing units, content as a list of parts, ``finish_reason:
"length"``, HTTP 500 / 429 / 4xx, dropped and truncated bodies, usage garbage ("many", negative,
huge), unicode junk (bidi controls, lone surrogates, NUL bytes), prose around JSON, and the API key
echoed; and (:mod:`mutation_faults`) 5,000-digit, 20-digit, ``1e400``, ``-1`` and NaN numbers in
every integer field, nesting 150 and 300 deep, 300,000-character strings, the key JSON-, Python-
and URL-escaped or joined at run time, bad code block headers, trees against the rules (also
replanned, also under ``--faithful --no-template``), ready lists driving a robot twice, and
provider bodies of the wrong shape or with 400-digit usage counts (also under ``--max-cost``).

The runs write code per batch of ready actions (``--code ready``, the paper's call order, on which
the slots are defined); the default whole-tree mode calls the same code stage, once
(``tests/test_code_modes.py``).

Run some mutations alone, printing the console, the requests served and any traceback::

    .venv/bin/python tests/mutations.py tree/all_success code/
"""

from __future__ import annotations

import contextlib
import functools
import json
import re
import sys
import traceback
from collections import deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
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
CHAIN = 6
"""Most mutations in one slot of a shared run (they use the repair rounds: ``--max-repairs 6``)."""
PER_RUN = 32
"""Most mutations in one shared run."""

DERAILERS = ("root_only_action", "huge_tree_1000_actions", "deep_tree_300_levels",
             "returns_none", "finished_returns_string", "mission_always_true", "not_yet_ready",
             "empty_statuses", "finished_returns_2_64")  # fmt: skip
"""Mutations that, accepted, change the course of a run (see :attr:`Mutation.derails`)."""
RETRIED = ("http_500_once", "http_429_once", "http_503_twice", "http_500_echoes_key",
           "body_truncated", "connection_dropped",
           # a body of the wrong shape (tests/mutation_faults.py) is a server fault, retried
           "message_number", "message_list", "message_null", "message_string", "choices_empty",
           "choices_object", "choices_null", "body_list", "body_null")  # fmt: skip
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

FENCED = re.compile(r"```python\n(.*?)```", re.DOTALL)
"""A fenced Python block of a code reply."""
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
        options: more ``lan2cb run`` options (``--no-template``, ``--max-cost 5``); only
            mutations with the same options share a run.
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
    options: tuple[str, ...] = ()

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
    units = [b for b in FENCED.findall(refs["code"][0]) if "def mission_finished(" in b]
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
        options: more ``lan2cb run`` options (those of its mutations).
    """

    id: str
    mission: str
    faithful: bool
    max_repairs: int
    mutations: list[Mutation] = field(default_factory=list)
    options: tuple[str, ...] = ()

    def args(self, out: Path, base_url: str) -> list[str]:
        """The ``lan2cb run`` arguments."""
        args = ["run", str(DATASET / self.mission), "--out", str(out), "--no-gif",
                "--model", "openai/gpt-4.1", "--base-url", base_url,
                "--max-time", f"{MAX_TIME[self.mission]:g}", "--max-wall", "30",
                "--max-repairs", str(self.max_repairs), "--code", "ready"]  # fmt: skip
        return [*args, *(["--faithful"] if self.faithful else []), *self.options]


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


def _stop(run: Case, order: dict[tuple[str, int], int]) -> int:
    """The place of the first slot ``run`` cannot hold (a derailing chain's slot and later)."""
    return min((order[o.slot] for o in run.mutations if o.derails), default=len(order))


def _fits(run: Case, chain: list[Mutation], order: dict[tuple[str, int], int]) -> bool:
    """Whether ``chain`` may join ``run``: room left, its slot free, and no derailing chain with
    a slot called later than another's (``order``: each slot's place in the call order). A run
    joined by a ready/status chain becomes ``--faithful``."""
    at = order[chain[0].slot]
    taken = [order[o.slot] for o in run.mutations]
    stop = _stop(run, order)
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
    slots: dict[tuple[str, tuple[str, ...]], dict[tuple[str, int], list[Mutation]]] = {}
    for m in mutations:
        if m.solo or m.fatal:
            cases.append(Case(f"alone-{m.id}", m.mission, m.faithful, 0, [m], m.options))
        else:
            slots.setdefault((m.mission, m.options), {}).setdefault(m.slot, []).append(m)
    for (mission, options), by_slot in slots.items():
        order = {slot: i for i, slot in enumerate(CALL_ORDER[mission])}
        chains = [c for pool in by_slot.values() for c in _chains(pool)]
        # the chains that derail a run first, latest slots first (their company: earlier slots),
        # then the faithful ones, then the rest
        chains.sort(key=lambda c: (not c[-1].derails, -order[c[0].slot] if c[-1].derails else 0,
                                   not any(m.faithful for m in c)))  # fmt: skip
        runs: list[Case] = []
        for chain in chains:
            faithful = any(m.faithful for m in chain)
            # the run a derailing chain restricts most first: the others stay for later slots
            fitting = sorted((r for r in runs if _fits(r, chain, order)),
                             key=lambda r: (r.faithful != faithful, _stop(r, order)))  # fmt: skip
            home = next(iter(fitting), None)
            if home is None:
                home = Case("", mission, faithful, CHAIN, options=options)
                runs.append(home)
            home.faithful = home.faithful or faithful
            home.mutations.extend(chain)
        tag = "".join(o.strip("-") + "-" for o in options if o.startswith("--"))
        for i, run in enumerate(runs):
            kind = "faithful" if run.faithful else "plain"
            run.id = f"shared-{mission.split('_')[0]}-{tag}{kind}-{i:02d}"
        cases += runs
    return cases


def main(argv: list[str]) -> int:
    """Run the mutations whose ids start with one of ``argv``, each alone (``--max-repairs 0``
    for solo ones, else 2), and print each run's console, the requests served and any traceback.
    """
    import tempfile

    from mutation_catalog import generate

    for m in [m for m in generate() if any(m.id.startswith(a) for a in argv)]:
        case = Case(m.id, m.mission, m.faithful, 0 if m.solo else 2, [m], m.options)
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
