"""The run report: ``report.html``, one self-contained page per run folder (no network).

The page shows the mission text, the metrics and the oracle's verdict, the behavior tree's statuses
over simulated time (a Gantt chart coloured like the paper's figures: idle grey, running blue,
finished green, failed red; amber for a node stopped while running at the end of the run) and the
final tree, the animation, every generated code unit, the LLM
exchanges (folded) and the run's events (starts, triggers, finishes, replans, faults). Generated
code and LLM text are untrusted: everything is HTML-escaped, the page has no scripts and its
Content-Security-Policy forbids any network fetch; images are embedded as data URIs. The page is
also terminal-safe (``cat report.html`` cannot drive a terminal): control characters in it (an
exception message's ESC or BEL, a U+202E bidi override) are written as visible escapes (``\\x1b``,
``\\u202e``; :func:`lan2cb.textsafe.terminal_safe`), Windows line ends as plain newlines.
"""

from __future__ import annotations

import base64
import json
import re
import tempfile
from collections import defaultdict
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import yaml
from jinja2 import Environment, PackageLoader, StrictUndefined

from ..errors import Lan2cbError
from ..llm.redact import known_secrets, redact
from ..runtime.session import read_session
from ..textsafe import terminal_safe
from ..world.io import parse_yaml
from .palette import legend_entries
from .report_metrics import metrics_view
from .report_tree import build_timeline, ids_text, tree_view

REPORT_NAME = "report.html"
"""The report's file name inside a run folder."""

_EVENT_TEXT = {
    "deploy": "unit {unit} deployed",
    "start": "node {node} started: {task} (robots {robots})",
    "trigger": "node {node}: trigger fired ({task})",
    "finish": "node {node} finished: {task}",
    "replan": "replan after node {node}: {outcome}",
    "fault": "unit {unit} (node {node}): {error}: {message}{line}",
    "node_failed": "node {node} failed: {reason}",
    "rejected": "{stage}: {what} rejected ({cause}): {reason}",
    "skipped": "not run this step: {units} ({message})",
    "fleet_fault": "fleet: {message}",
    "stuck": "{message}",
    "gate_failure": "unit {unit} ({kind}) rejected by the code gate: {problems}",
    "llm_error": "LLM error in stage {stage}: {message}",
    "error": "{reason}: {message}",
    "mission_finished": "the mission-finish condition fired",
    "run_end": "run ended: {reason}",
}
__all__ = ["REPORT_NAME", "environment", "load_run", "write_report"]


def environment() -> Environment:
    """The Jinja2 environment of the report templates (strict, autoescaping HTML).

    Returns:
        An environment loading ``lan2cb/viz/templates``.

    Example:
        html = environment().get_template("report.html.j2").render(**context)
    """
    return Environment(
        loader=PackageLoader("lan2cb.viz", "templates"),
        undefined=StrictUndefined,
        autoescape=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )


def event_text(event: dict[str, Any]) -> str | None:
    """A run event's line as the report lists it (``node 2 started: ...``); None for the
    events the report leaves out (LLM exchanges, configuration, shield records...)."""
    template = _EVENT_TEXT.get(str(event.get("event")))
    if template is None:
        return None
    fields = defaultdict(str, {k: str(v) for k, v in event.items()})
    fields["robots"] = ids_text(list(event.get("robots") or []))
    fields["line"] = f" (line {event['line']})" if event.get("line") else ""
    fields["what"] = str(event.get("unit") or event.get("kind") or "reply")
    fields["units"] = ", ".join(map(str, event.get("units") or []))
    return template.format_map(fields)


def _events_view(events: list[dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for e in events:
        text = event_text(e)
        if text is None:
            continue
        t = e.get("t")
        out.append(
            {
                "t": f"{float(t):g}" if isinstance(t, int | float) else "",
                "kind": str(e["event"]),
                "text": text,
                "detail": str(e.get("traceback") or ""),
            }
        )
    return out


def _llm_view(events: list[dict[str, Any]]) -> list[dict[str, Any]]:
    seen: dict[str, str] = {}
    out = []
    for e in (e for e in events if e.get("event") == "llm"):
        req, resp = e.get("request") or {}, e.get("response") or {}
        usage = resp.get("usage") or {}
        n = len(out) + 1
        messages = []
        for k, m in enumerate(req.get("messages") or []):
            content = str(m.get("content", "")) if isinstance(m, dict) else str(m)
            role = str(m.get("role", "?")) if isinstance(m, dict) else "?"
            messages.append({"role": role, "content": content, "same_as": seen.get(content, "")})
            seen.setdefault(content, f"exchange {n}, message {k + 1}")
        meta = req.get("meta") or {}
        out.append(
            {
                "n": n,
                "stage": str(e.get("stage", "?")),
                "messages": messages,
                "meta": ", ".join(f"{k} {v}" for k, v in meta.items())
                if isinstance(meta, dict)
                else "",
                "text": str(resp.get("text", "")),
                "input": usage.get("input_tokens", "?"),
                "output": usage.get("output_tokens", "?"),
                "estimated": bool(usage.get("estimated")),
                "model": str(resp.get("model", "")),
                "finish": str(resp.get("finish_reason", "")),
                "latency": resp.get("latency_s"),
            }
        )
    return out


_ASSUMPTIONS = re.compile(r"^\s*#*\s*\**assumptions\b", re.IGNORECASE)


def _without_assumptions(text: str, assumptions: list[str]) -> str:
    """The standardised mission without its Assumptions section when the page lists the
    assumptions anyway (the section's extent as :func:`lan2cb.planner.analysis.parse_assumptions`
    reads it: its heading, then bullets, indented continuations and blank lines)."""
    lines = text.splitlines()
    start = next((k for k, line in enumerate(lines) if _ASSUMPTIONS.match(line)), None)
    if not assumptions or start is None:
        return text
    end, heading, items = start + 1, 0, False
    for line in lines[start + 1 :]:
        stripped = line.strip()
        if stripped and stripped[0] in "-*•":
            items = True
        elif stripped and not (items and line[:1].isspace()):
            if items or heading >= 3:
                break
            heading += 1
        end += 1
    note = f"Assumptions: {len(assumptions)}, listed under Assumptions on this page"
    return "\n".join([*lines[:start], note, *([""] if end < len(lines) else []), *lines[end:]])


def _data_uri(path: Path, mime: str) -> str:
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _picture(run_dir: Path, mission: dict[str, Any]) -> dict[str, str] | None:
    gif = run_dir / "replay.gif"
    if gif.is_file():
        return {"uri": _data_uri(gif, "image/gif"), "caption": "replay.gif: the run animation"}
    traj_path = run_dir / "trajectory.npz"
    if not traj_path.is_file() or not isinstance(mission.get("world"), dict):
        return None
    from ..sim import Trajectory
    from ..world import world_from_data
    from .picture import save_run_picture

    traj = Trajectory.load(traj_path)
    if len(traj) == 0:
        return None
    world = world_from_data(mission["world"])
    with tempfile.TemporaryDirectory() as tmp:
        png = save_run_picture(
            world,
            traj.robots,
            traj.objects[-1],
            Path(tmp) / "run.png",
            title=str(mission.get("id", "")),
        )
        uri = _data_uri(png, "image/png")
    return {"uri": uri, "caption": "robot trails and final object positions (no replay.gif)"}


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise Lan2cbError(f"{path}: cannot be read ({exc})") from None


def _read_json(path: Path) -> Any:
    """A run folder's JSON file; a damaged one is one line (a Lan2cbError), never a traceback."""
    try:
        return json.loads(_read_text(path))
    except (ValueError, RecursionError) as exc:
        raise Lan2cbError(f"{path}: not valid JSON ({str(exc)[:200]})") from None


def load_run(run_dir: Path) -> dict[str, Any]:
    """Everything the report shows, read from a run folder, as template variables.

    Args:
        run_dir: the run folder (``result.json``, ``session.jsonl``, ``mission.yaml``, ``plan/``,
            ``trajectory.npz``, ``replay.gif``; all but one of the first two may be missing).

    Returns:
        The template context: ``title``, ``mission``, ``metrics``, ``timeline``, ``tree``,
        ``picture``, ``units``, ``llm``, ``events``, ``legend``, ``analysis``, ``bt_json``.

    Raises:
        Lan2cbError: ``run_dir`` has neither ``result.json`` nor ``session.jsonl``.

    Example:
        context = load_run(Path("runs/C01"))
    """
    run_dir = Path(run_dir)
    result_path, session_path = run_dir / "result.json", run_dir / "session.jsonl"
    if not result_path.is_file() and not session_path.is_file():
        raise Lan2cbError(f"{run_dir} is not a run folder: it has no result.json or session.jsonl")
    record = _read_json(result_path) if result_path.is_file() else {}
    record = record if isinstance(record, dict) else {}
    events = list(read_session(session_path)) if session_path.is_file() else []
    mission_path = run_dir / "mission.yaml"
    try:
        mission = parse_yaml(_read_text(mission_path)) if mission_path.is_file() else {}
    except yaml.YAMLError as exc:
        raise Lan2cbError(f"{mission_path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    mission = mission if isinstance(mission, dict) else {}
    bt_path = run_dir / "plan" / "bt.json"
    tree = _read_json(bt_path) if bt_path.is_file() else None
    if tree is None:
        tree = next((e["tree"] for e in reversed(events) if e.get("event") == "tree"), None)
    end = record.get("sim_time_s")
    if not isinstance(end, int | float):
        end = max(
            (float(e["t"]) for e in events if isinstance(e.get("t"), int | float)), default=0.0
        )
    analysis = next((e for e in events if e.get("event") == "analysis"), {})
    plan_dir = run_dir / "plan"
    units = [  # the final plan's units, then those of nodes a replan replaced
        {
            "name": p.relative_to(plan_dir).as_posix(),
            "source": p.read_text(encoding="utf-8", errors="replace"),
        }
        for p in [*sorted(plan_dir.glob("*.py")), *sorted(plan_dir.glob("superseded/*.py"))]
    ]
    name = str(record.get("mission") or mission.get("id") or run_dir.name)
    assumptions = [str(a) for a in analysis.get("assumptions") or record.get("assumptions") or []]
    return {
        "title": f"lan2cb run: {name}",
        "run_name": run_dir.name,
        "mission": {
            "id": name,
            "description": str(mission.get("description") or "").strip(),
            "category": str(mission.get("category") or ""),
        },
        "analysis": _without_assumptions(str(analysis.get("mission_text") or ""), assumptions),
        "assumptions": assumptions,
        "metrics": metrics_view(record, mission, events),
        "timeline": build_timeline(events, float(end)),
        "tree": tree_view(tree) if isinstance(tree, dict) else None,
        "bt_json": json.dumps(tree, indent=1) if tree is not None else "",
        "picture": _picture(run_dir, mission),
        "units": units,
        "llm": _llm_view(events),
        "events": _events_view(events),
        "legend": legend_entries(),
    }


def write_report(run_dir: Path, *, secrets: Iterable[str] | None = None) -> Path:
    """Write ``run_dir/report.html``, one self-contained page (no network, no scripts), with
    every secret redacted from the rendered page, in clear or escaped (the page repeats fault
    messages, give-up messages and LLM text; :func:`lan2cb.llm.redact.redact`).

    Args:
        run_dir: the run folder to report on.
        secrets: the secret values to redact; the environment's when None.

    Returns:
        The path of the written ``report.html``.

    Raises:
        Lan2cbError: ``run_dir`` is not a run folder.

    Example:
        path = write_report(Path("runs/C01_herd_switch_pen"))
    """
    run_dir = Path(run_dir)
    html = environment().get_template("report.html.j2").render(**load_run(run_dir))
    html = terminal_safe(html.replace("\r\n", "\n"))  # no raw control characters in the file
    html = redact(html, known_secrets() if secrets is None else secrets)
    out = run_dir / REPORT_NAME
    out.write_text(html, encoding="utf-8")
    return out
