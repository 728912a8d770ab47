"""The ``lan2cb`` command line: the Typer app, exit statuses, consoles and what the commands share.

Exit status: 0 success, 1 ran but failed (also when a unit fault decided the outcome: a node failed
because its unit faulted, or the mission-finish unit faulted), 2 bad input (one clear line per
problem, no traceback), 130 interrupted (SIGINT or SIGTERM: the run stops within a second or two
and its folder is still written, result.json and report.html included).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from .. import __version__
from ..errors import Lan2cbError, ValidationError
from ..llm.redact import known_secrets, redact
from ..textsafe import terminal_safe

if TYPE_CHECKING:
    from ..runtime.stopping import StopRequest

app = typer.Typer(
    name="lan2cb",
    help="Language to Collective Behavior: natural-language missions for robot teams.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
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


@app.callback()
def main(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version.")
    ] = False,
) -> None:
    """Language to Collective Behavior."""


def _progress(console: Console) -> Progress:
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.1f}/{task.total:.0f} s simulated"),
        TimeElapsedColumn(),
        console=console,
        transient=True,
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


def _report(console: Console, record: dict, target: Path) -> None:
    """The end of a run on the console: how it ended and why (every failure names its reason),
    the LLM usage, the oracle's verdict and the run folder."""
    if record.get("assumptions"):
        _say(console, "assumptions (values the mission text left open):")
        for item in record["assumptions"]:
            _say(console, f"  - {item}")
    reason = record.get("stop_message") or record.get("message")
    why = f" ({reason})" if reason else ""
    started = record.get("started", True)
    if record["mission_finished"]:
        verdict = "mission finished"
    elif record.get("stop_reason") == "interrupted":  # "stopped: interrupted by SIGINT ..."
        verdict = (
            f"stopped: {reason}"
            if (reason or "").startswith("interrupted")
            else f"stopped: interrupted{why}"
        )
    elif not started:
        verdict = f"the run never started: {record['stop_reason']}{why}"
    else:
        verdict = f"stopped: {record['stop_reason']}{why}"
    if started:
        _say(
            console,
            f"{verdict} after {record['sim_time_s']:.1f} s simulated ({record['ticks']} ticks, "
            f"{record['wall_s']:.1f} s wall); faults {record['faults']}, replans "
            f"{record['replans']}",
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
        _say(console, verdict)
    llm = record.get("llm") or {}
    if llm.get("calls"):
        cost = llm.get("cost_usd")
        cost_text = "unknown cost" if cost is None else f"${cost:.4f}"
        basis = f" ({llm['cost_basis']})" if llm.get("cost_basis") else ""
        _say(
            console,
            f"LLM: {llm['calls']} calls, {llm['input_tokens']} input + {llm['output_tokens']} output "
            f"tokens{' (estimated)' if llm.get('tokens_estimated') else ''}, {cost_text}{basis}; "
            f"errors {llm['errors']}, repairs {llm['repairs']}{_rejections(llm)}",
        )
    if record.get("success") is not None:
        _say(
            console,
            f"oracle: {'success' if record['success'] else 'failure'}: {record.get('verdict', '')}",
        )
    if record.get("gif_skipped"):
        _say(console, f"replay.gif {record['gif_skipped']}")
    _say(console, f"run folder: {target}")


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
