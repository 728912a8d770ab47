"""The ``lan2cb`` command line: the Typer app, exit statuses, consoles and what the commands share.

Exit status: 0 success, 1 ran but failed (also when a unit fault decided the outcome: a node failed
because its unit faulted, or the mission-finish unit faulted), 2 bad input (one clear line per
problem, no traceback), 130 interrupted (SIGINT or SIGTERM: the run stops within a second or two
and its folder is still written, result.json and report.html included).
"""

from __future__ import annotations

import os
import re
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, ClassVar

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn
from typer.core import TyperCommand, TyperGroup

from .. import __version__
from ..errors import Lan2cbError, ValidationError
from ..llm.redact import known_secrets, redact
from ..textsafe import terminal_safe
from ..wording import plural

if TYPE_CHECKING:
    from ..llm.base import Request, Response
    from ..runtime.stopping import StopRequest
    from ..viz.live import LiveView

_IMPORTED = time.perf_counter()


class HelpGroup(TyperGroup):
    """A group whose list of commands gives each command's first sentence whole, wrapped (not
    cut to the line with ``...``)."""

    def format_commands(self, ctx: Any, formatter: Any) -> None:
        rows = []
        for name in self.list_commands(ctx):
            cmd = self.get_command(ctx, name)
            if cmd is not None and not cmd.hidden:
                rows.append((name, cmd.get_short_help_str(limit=10_000)))
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)


HELP_SETTINGS: dict[str, Any] = {
    "cls": HelpGroup,
    "rich_markup_mode": None,
    "context_settings": {"max_content_width": 120},
}
"""How every ``lan2cb`` (sub)app prints its help: click's plain layout, which wraps each
option's help in a column beside it at the terminal's width (up to 120; at 80 columns every
word is still whole) and shows no type for a flag, and the commands' first sentences whole.
Typer's rich panels cut long words at 80 columns (``lib.<pack>.<membe…``) and gave every flag
a ``<bool>`` type."""

app = typer.Typer(
    name="lan2cb",
    help="Language to Collective Behavior: natural-language missions for robot teams.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    **HELP_SETTINGS,
)

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130

MAX_WALL_HELP = (
    "Stop a run after this many wall-clock seconds (stop reason max_wall; result.json and the "
    "report are still written; default 600, 0 for no limit)."
)


class SafeConsole(Console):
    """A console whose printed text is terminal-safe: control characters in it (from a unit's
    exception message, an LLM reply, a file name) are shown escaped (``\\x1b``, ``\\u202e``; see
    :func:`lan2cb.textsafe.terminal_safe`), never sent to the terminal; and secret-free: the
    secrets of the environment (read when the console is made), in clear or escaped, and
    anything shaped like a key are printed as ``[REDACTED]`` (:func:`lan2cb.llm.redact.redact`;
    a give-up message may repeat a reply, a unit's error may hold a key it joined)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.secrets = known_secrets()

    def print(self, *objects: Any, **kwargs: Any) -> None:
        safe = (
            redact(terminal_safe(o), self.secrets) if isinstance(o, str) else o for o in objects
        )
        super().print(*safe, **kwargs)


def _err() -> Console:
    return SafeConsole(stderr=True, highlight=False, soft_wrap=True)


def _out() -> Console:
    return SafeConsole(highlight=False, soft_wrap=True)


def fail_bad_input(error: Lan2cbError) -> typer.Exit:
    """Print a user error, one line per problem, and return the exit for status 2."""
    console = _err()
    if isinstance(error, ValidationError):
        for problem in error.problems:
            console.print(f"error: {problem}", markup=False)
    else:
        console.print(f"error: {error}", markup=False)
    return typer.Exit(EXIT_BAD_INPUT)


def _version(value: bool) -> None:
    if value:
        _out().print(f"lan2cb {__version__}")
        raise typer.Exit()


_STARTED_KEY = "lan2cb.started"
_process_started: float | None = None
"""When this process started (``time.perf_counter()`` clock), set by the ``lan2cb`` program
(:func:`lan2cb.cli.main`) for the first command; None: the command starts the clock."""


def note_process_start() -> None:
    """Date the first command of this process from the process's start (interpreter and imports
    included: its whole wall time), or, where that is unknown, from this module's import."""
    global _process_started
    age = _process_age()
    _process_started = _IMPORTED if age is None else time.perf_counter() - age


def _process_age() -> float | None:
    """Seconds since this process started (Linux ``/proc``; None elsewhere)."""
    try:
        with open("/proc/self/stat", "rb") as f:
            stat = f.read()
        start_ticks = int(stat[stat.rindex(b")") + 2 :].split()[19])  # field 22, starttime
        return max(
            0.0, time.clock_gettime(time.CLOCK_BOOTTIME) - start_ticks / os.sysconf("SC_CLK_TCK")
        )
    except (OSError, ValueError, IndexError, AttributeError):
        return None


def command_started(ctx: typer.Context) -> float:
    """When the command of ``ctx`` started (``time.perf_counter()`` clock)."""
    return float(ctx.meta.get(_STARTED_KEY, _IMPORTED))


@app.callback()
def main(
    ctx: typer.Context,
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version.")
    ] = False,
) -> None:
    """Language to Collective Behavior."""
    global _process_started
    ctx.meta[_STARTED_KEY] = (
        _process_started if _process_started is not None else time.perf_counter()
    )
    _process_started = None


def _progress(console: Console) -> Progress:
    return Progress(
        SpinnerColumn(),
        TextColumn("{task.description}", markup=False),
        BarColumn(),
        TextColumn("{task.completed:.1f}/{task.total:.0f} s simulated"),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    )


class Steps:
    """Says what a command is doing where it would otherwise be quiet (starting the sandbox
    worker, waiting for the LLM, drawing the GIF): on a terminal as a spinner's text (the
    description of the command's progress display once it has one: a terminal shows one live
    display at a time), elsewhere as one plain line per step.

    Example:
        steps = Steps(console)
        steps("loading the mission...")
        with _progress(console) as progress:
            steps.show_in(progress, progress.add_task("running", total=60))
            ...
        steps.stop()
    """

    def __init__(self, console: Console) -> None:
        self.console = console
        self.terminal = console.is_terminal
        self.current = ""
        self._spinner: Any = None  # a rich Status
        self._progress: Progress | None = None
        self._task: Any = None

    def __call__(self, text: str) -> None:
        """Show ``text`` (``starting the sandbox worker...``) as the current step."""
        self.current = text
        self._show(text)

    def aside(self, text: str) -> None:
        """Show ``text`` (``LLM call 4: code...``) until :meth:`back`: a wait within the current
        step."""
        self._show(text)

    def back(self) -> None:
        """Show the current step again after an :meth:`aside` (on a terminal; elsewhere the
        line of the step was printed already)."""
        if self.terminal and self.current:
            self._show(self.current)

    def _show(self, text: str) -> None:
        if not self.terminal:
            _say(self.console, text)
            return
        from rich.text import Text

        shown = terminal_safe(text)
        if self._progress is not None:
            self._progress.update(self._task, description=shown)
        elif self._spinner is None:
            self._spinner = self.console.status(Text(shown))
            self._spinner.start()
        else:
            self._spinner.update(Text(shown))

    def show_in(self, progress: Progress, task: Any) -> None:
        """Show the next steps as the description of ``task`` in ``progress`` (started after
        :meth:`stop` ended the spinner: one live display at a time)."""
        self.stop()
        self._progress, self._task = progress, task

    def stop(self) -> None:
        """End the spinner (or leave the progress display alone from now on)."""
        if self._spinner is not None:
            self._spinner.stop()
            self._spinner = None
        self._progress = self._task = None


SIMULATING = "simulating..."


def run_steps(
    steps: Callable[[str], None], *, gif: bool, stop: StopRequest
) -> Callable[[dict[str, Any]], None]:
    """A session observer that tells ``steps`` what a run does between its events: the sandbox
    worker starts after the ``config`` event, the simulation after ``run_start``, the GIF is
    drawn after ``run_end`` (when one is drawn: ``gif`` and no stop request)."""

    def show(event: dict[str, Any]) -> None:
        kind = event.get("event")
        if kind == "config":
            steps("starting the sandbox worker...")
        elif kind == "run_start":
            steps(SIMULATING)
        elif kind == "run_end" and gif and not stop.requested:
            steps("drawing replay.gif...")

    return show


def observers(*seen: Callable[[dict[str, Any]], None]) -> Callable[[dict[str, Any]], None]:
    """One session observer that passes each event to every one of ``seen``, in order."""

    def show(event: dict[str, Any]) -> None:
        for observer in seen:
            observer(event)

    return show


class AnnouncedProvider:
    """A provider that tells ``steps`` of each call before making it (``LLM call 2: tree...``;
    the wait for an LLM's answer is the longest of a run's start-up). Anything else is the
    wrapped provider's.

    Example:
        provider = AnnouncedProvider(make_provider("openai/gpt-4.1"), steps)
    """

    def __init__(self, inner: Any, steps: Steps) -> None:
        self.inner = inner
        self.model: str = inner.model
        self.calls = 0
        self._steps = steps

    def __getattr__(self, name: str) -> Any:
        if name == "inner":  # not set yet (a copy being made): no recursion
            raise AttributeError(name)
        return getattr(self.inner, name)

    def complete(self, request: Request) -> Response:
        """Say the call, then make it with the wrapped provider."""
        self.calls += 1
        if self._steps.current != SIMULATING:  # the planner calls once the worker is up
            self._steps.current = "planning..."
        self._steps.aside(f"LLM call {self.calls}: {request.stage}...")
        try:
            return self.inner.complete(request)
        finally:
            self._steps.back()


ON_OFF = ("on", "off")
"""The values of ``lan2cb run``'s ``--template`` and ``--faithful``."""


def on_off(option: str, value: str) -> bool:
    """The setting an ``on|off`` option's ``value`` names (either case).

    Raises:
        Lan2cbError: ``value`` is neither (one line: ``--template takes on or off, got 'x'``).
    """
    if value.lower() not in ON_OFF:
        raise Lan2cbError(f"{option} takes {' or '.join(ON_OFF)}, got {value!r}")
    return value.lower() == "on"


def new_spellings(
    args: list[str], options: tuple[str, ...], note: Callable[[str], None]
) -> list[str]:
    """``args`` with the old flag spellings of the ``on|off`` ``options`` written the new way,
    each told to ``note`` once: ``--no-X`` is ``--X off``, and ``--X`` alone (last, or followed
    by an option or an existing path, as in ``--faithful data/missions/A01``) is ``--X on``.
    Nothing after ``--`` is changed."""
    out: list[str] = []
    told: set[str] = set()

    def tell(old: str, new: str) -> None:
        if old not in told:
            told.add(old)
            note(f"note: {old} is deprecated; write {new}")

    for i, arg in enumerate(args):
        if arg == "--":
            out += args[i:]
            break
        name = "--" + arg[len("--no-") :] if arg.startswith("--no-") else None
        if name in options:
            tell(arg, f"{name} off")
            out += [name, "off"]
        elif arg in options:
            nxt = args[i + 1] if i + 1 < len(args) else None
            if nxt is None or nxt.startswith("-") or os.path.exists(nxt):
                tell(f"{arg} without a value", f"{arg} on")
                out += [arg, "on"]
            else:
                out.append(arg)
        else:
            out.append(arg)
    return out


ADDRESS = re.compile(r"^(\[[0-9A-Fa-f:.]+\]|[\w.-]*):\d+$|^\d+$")
"""A ``--live`` value: ``HOST:PORT``, ``[IPv6]:PORT``, ``:PORT`` or ``PORT``."""


RAY_ADDRESS = re.compile(r"^(auto|local|ray://\S+)$|" + ADDRESS.pattern)
"""A ``--ray`` value: ``local``, ``auto``, ``ray://HOST:PORT`` or an :data:`ADDRESS`."""


def bare_values(
    args: list[str], defaults: dict[str, str], values: dict[str, re.Pattern[str]] | None = None
) -> list[str]:
    """``args`` with a value after each option of ``defaults`` given bare (its default: ``--live``
    alone is ``--live 127.0.0.1:8765``); a value is the next argument when it looks like one:
    it matches the option's pattern in ``values``, by default an address (:data:`ADDRESS`).
    Nothing after ``--`` is changed."""
    out: list[str] = []
    for i, arg in enumerate(args):
        if arg == "--":
            out += args[i:]
            break
        out.append(arg)
        if arg in defaults:
            nxt = args[i + 1] if i + 1 < len(args) else None
            if nxt is None or not (values or {}).get(arg, ADDRESS).match(nxt):
                out.append(defaults[arg])
    return out


class OldSpellings(TyperCommand):
    """A command whose ``on|off`` options (:attr:`on_off`, e.g. ``("--template",
    "--faithful")``) still take the flag spellings they had (``--no-template``, a bare
    ``--faithful``), each with a one-line deprecation note on stderr naming the new spelling
    (see :func:`new_spellings`). Make one with :func:`on_off_command`."""

    on_off: ClassVar[tuple[str, ...]] = ()
    bare: ClassVar[dict[str, str]] = {}
    """Options whose value may be left out, with the value then (:func:`bare_values`)."""
    bare_match: ClassVar[dict[str, re.Pattern[str]]] = {}
    """What a value of a :attr:`bare` option looks like, if not an address (:func:`bare_values`)."""

    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:
        def note(line: str) -> None:
            if not ctx.resilient_parsing:
                _err().print(line, markup=False)

        args = bare_values(list(args), self.bare, self.bare_match)
        return super().parse_args(ctx, new_spellings(args, self.on_off, note))


def on_off_command(
    *options: str,
    bare: dict[str, str] | None = None,
    bare_match: dict[str, re.Pattern[str]] | None = None,
) -> type[TyperCommand]:
    """The command class (``@app.command(cls=...)``) for a command with these ``on|off``
    options whose old flag spellings still work (:class:`OldSpellings`) and the options of
    ``bare`` whose value may be left out (``bare_match``: what their values look like, if not
    an address)."""
    return type(
        "OnOffCommand",
        (OldSpellings,),
        {"on_off": tuple(options), "bare": bare or {}, "bare_match": bare_match or {}},
    )


LIVE_DEFAULT = "127.0.0.1:8765"
LIVE_BARE = {"--live": LIVE_DEFAULT}
LIVE_HELP = (
    "Serve the run live to Foxglove over its WebSocket protocol at HOST:PORT (default "
    f"{LIVE_DEFAULT}; port 0 = any free port) and print the address to open; needs the live "
    "extra."
)
SPEED_HELP = "With --live: times real time (default 1; 0 = as fast as it goes)."


def open_live(
    address: str | None, world: Any, speed: float, console: Console, pace: str | None = None
) -> LiveView | None:
    """The live view of ``--live ADDRESS`` (None without it), its address printed (with
    ``pace``, or the speed, in brackets).

    Raises:
        Lan2cbError: a bad address or speed, no ``foxglove-sdk``, or the address is in use (one
            line each).
    """
    if address is None:
        return None
    if not speed >= 0:
        raise Lan2cbError(f"--speed must be 0 or more, got {speed:g}")
    from ..viz.live import LiveView, parse_address

    try:
        host, port = parse_address(address)
        view = LiveView(world, host, port, speed=speed)
    except (ValueError, OSError) as exc:
        raise Lan2cbError(f"--live: {exc}") from None
    pace = pace or ("as fast as it goes" if speed == 0 else f"{speed:g}x real time")
    console.print(f"live view: {view.url} ({pace}); in Foxglove: Open connection -> Foxglove "
                  f"WebSocket -> {view.url}, or {view.app_url()}", markup=False)  # fmt: skip
    return view


FORCE_HELP = (
    "Replace the earlier run in a non-empty --out (only a folder lan2cb wrote: nothing else is "
    "deleted)."
)


def _default_out(name: str) -> Path:
    from datetime import datetime

    base = Path("runs") / f"{name}-{datetime.now().strftime('%Y%m%d-%H%M%S')}"
    path, n = base, 1
    while path.exists():  # two runs of one mission in the same second
        n += 1
        path = base.with_name(f"{base.name}-{n}")
    return path


def _stop_signals(ctx: typer.Context) -> StopRequest:
    """Route SIGINT/SIGTERM to a stop request until the command ends (see
    :mod:`lan2cb.runtime.stopping`; once a signal came they stay routed, so a second Ctrl-C
    cannot raise while the interpreter exits)."""
    from ..runtime.stopping import stop_on_signals

    return ctx.with_resource(stop_on_signals(linger=True))


def _given(ctx: typer.Context, name: str) -> bool:
    """True if the option ``name`` was given on the command line (not its default)."""
    source = ctx.get_parameter_source(name)
    return source is not None and source.name not in ("DEFAULT", "DEFAULT_MAP")


def _wall_limit(value: float | None, *, manual: bool) -> float | None:
    """The executive's wall-clock limit from ``--max-wall`` (None: no limit)."""
    from ..runtime.executive import DEFAULT_MAX_WALL_S

    if value is None:
        return None if manual else DEFAULT_MAX_WALL_S
    return None if value == 0 else float(value)


def _say(console: Console, text: str) -> None:
    """Print one line of text that may hold untrusted parts (a unit's error message, an LLM's
    words, the oracle's verdict), terminal-safe and without markup."""
    console.print(terminal_safe(text), markup=False)


def _report(
    console: Console,
    record: dict,
    target: Path,
    *,
    started: float | None = None,
    replayed: dict | None = None,
) -> None:
    """The end of a run on the console: how it ended and why (every failure names its reason),
    the LLM usage, the oracle's verdict and the run folder.

    ``started``: when the command started (:func:`command_started`): the line of the verdict
    ends with the command's whole wall time (start-up, planning, simulation, GIF), beside the
    simulation's own. ``replayed``: the ``llm`` block of the recorded run a replay re-ran (no
    LLM was called: the LLM line says so, with what the recording used)."""
    if record.get("assumptions"):
        _say(console, "assumptions (values the mission text left open):")
        for item in record["assumptions"]:
            _say(console, f"  - {item}")
    reason = record.get("stop_message") or record.get("message")
    why = f" ({reason})" if reason else ""
    if record["mission_finished"]:
        verdict = "mission finished"
    elif record.get("stop_reason") == "interrupted":  # "stopped: interrupted by SIGINT ..."
        verdict = (
            f"stopped: {reason}"
            if (reason or "").startswith("interrupted")
            else f"stopped: interrupted{why}"
        )
    elif not record.get("started", True):
        verdict = f"the run never started: {record['stop_reason']}{why}"
    else:
        verdict = f"stopped: {record['stop_reason']}{why}"
    whole = "" if started is None else f"; command {time.perf_counter() - started:.1f} s wall"
    if record.get("started", True):
        _say(
            console,
            f"{verdict} after {record['sim_time_s']:.1f} s simulated "
            f"({plural(record['ticks'], 'tick')}, simulation {record['wall_s']:.1f} s wall); "
            f"faults {record['faults']}, replans {record['replans']}{whole}",
        )
        from ..runtime.outcome import fault_lines

        for line in fault_lines(record.get("fault_list") or []):
            _say(console, f"  {line}")
        if record.get("fault_decided"):
            _say(
                console,
                "a unit fault decided the outcome (a node failed, or mission_finished could no "
                "longer fire): the run counts as failed",
            )
    else:
        _say(console, verdict + whole)
    llm = record.get("llm") or {}
    if replayed is not None:
        recorded = replayed or llm
        made = (
            f"; the recorded run made {plural(recorded['calls'], 'call')}, "
            f"{_cost_text(recorded.get('cost_usd'))}"
            if recorded.get("calls")
            else ""
        )
        _say(console, f"LLM: none called (replayed{made})")
    elif llm.get("calls"):
        basis = f" ({llm['cost_basis']})" if llm.get("cost_basis") else ""
        _say(
            console,
            f"LLM: {plural(llm['calls'], 'call')}, {llm['input_tokens']} input + "
            f"{llm['output_tokens']} output tokens"
            f"{' (estimated)' if llm.get('tokens_estimated') else ''}, "
            f"{_cost_text(llm.get('cost_usd'))}{basis}; errors {llm['errors']}, repairs "
            f"{llm['repairs']}{_rejections(llm)}",
        )
    if record.get("success") is not None:
        _say(
            console,
            f"oracle: {'success' if record['success'] else 'failure'}: {record.get('verdict', '')}",
        )
    if record.get("gif_skipped"):
        _say(console, f"replay.gif {record['gif_skipped']}")
    _say(console, f"run folder: {target}")


def _cost_text(cost: float | None) -> str:
    return "unknown cost" if cost is None else f"${cost:.4f}"


def _rejections(llm: dict) -> str:
    """The LLM line's ", units rejected 3 (dry run 2, gate 1)" (empty when none was)."""
    count = llm.get("rejected_units") or 0
    if not count:
        return ""
    causes = llm.get("rejected_by_cause") or {}
    detail = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in causes.items() if v)
    return f", units rejected {count}" + (f" ({detail})" if detail else "")


def live_lines(console: Console) -> Callable[[dict[str, Any]], None]:
    """The session observer of ``lan2cb run``: one console line as it happens for every rejected
    code unit or reply (``node 2 execute rejected: ...; asking the model to repair (1 of 2)``)
    and every node a unit fault failed, and the robots found stuck (``4 robots stuck (no progress
    for 5 s): robot 12 at (3.10, 4.00), 2.10 m short of (5.20, 4.00) for 5.0 s, blocked by
    robots 7, 8; ...``)."""
    from ..planner.dialogue import rejection_line

    def show(event: dict[str, Any]) -> None:
        kind = event.get("event")
        if kind == "rejected":
            _say(console, rejection_line(event))
        elif kind == "stuck":
            _say(console, f"at {float(event.get('t', 0.0)):.2f} s: {event.get('message', '')}")
        elif kind == "node_failed":
            reason = " ".join(str(event.get("reason", "")).split())
            if len(reason) > 300:
                reason = reason[:297].rstrip() + "..."
            _say(
                console,
                f"node {event.get('node')} failed at {float(event.get('t', 0.0)):.2f} s: {reason}",
            )

    return show


def run_ok(record: dict) -> bool:
    """Whether a run's record is a success for the exit status: the oracle's verdict (or, with no
    oracle, mission_finished), and no fault decided the outcome."""
    ok = record["success"] if record.get("success") is not None else record["mission_finished"]
    return bool(ok) and not record.get("fault_decided")


LLM_TIMEOUT_HELP = (
    "Longest time of one LLM call, retries and waits included; a server that stalls or trickles "
    "bytes then fails the call with a one-line reason"
)


def check_llm_timeout(value: float) -> None:
    """Refuse an ``--llm-timeout`` that is not a positive number of seconds."""
    if not value > 0:
        raise Lan2cbError(f"--llm-timeout must be more than 0 seconds, got {value:g}")


def check_code_mode(value: str, both: bool = False) -> None:
    """Refuse a ``--code`` that is not a code mode (``both`` too, for bench)."""
    from ..planner.codegen import CODE_MODES

    allowed = (*CODE_MODES, "both") if both else CODE_MODES
    if value not in allowed:
        raise Lan2cbError(f"--code takes {' or '.join(allowed)}, got {value!r}")


PACK_HELP = (
    "A behavior pack (a .py file, a package folder or a module name) whose members units call as "
    "lib.<pack>.<member>; repeatable. Added to the mission's packs: and the installed ones."
)


def check_packs(specs: list[str] | None) -> list[str]:
    """The ``--pack`` values, each loaded once to check it (a :class:`PackError` names the bad
    one); relative paths are made absolute, since runs may start elsewhere."""
    from ..behaviors.packs import absolute_spec, load_pack

    out = []
    for spec in specs or []:
        load_pack(spec)
        out.append(absolute_spec(spec, None))
    return out
