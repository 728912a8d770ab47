"""The Metrics block of the run report: ``result.json`` as readable tables for the template.

The run's counts are key/value rows in groups (Run, Execution, LLM); the sandbox's hardening report
is a Sandbox group with readable labels (which protections were on, the resource limits); the CPU
time each code unit used (``unit_times``) is a group of its own, one row per unit, slowest first,
with the unit's node (from the session's ``deploy`` and ``tree`` events). Any other value that is a
dict or a list is a nested table or list, never JSON. The assumptions are not repeated here (the
Mission section lists them). Values the page shows as HTML are :class:`markupsafe.Markup` built
with ``Markup.format``, which escapes every value put in, so model text stays escaped.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from typing import Any

from markupsafe import Markup

from .palette import status_colors

__all__ = ["fmt", "metrics_view", "nested", "seconds_text"]

_METRICS = (  # (group, label, "" = result.json or "llm" = its llm record, key, unit)
    ("Run", "mission", "", "mission", ""),
    ("Run", "model", "", "model", ""),
    ("Run", "template", "", "template", ""),
    ("Run", "faithful", "", "faithful", ""),
    ("Run", "seed", "", "seed", ""),
    ("Run", "oracle", "", "oracle", ""),
    ("Execution", "mission finished", "", "mission_finished", ""),
    ("Execution", "stop reason", "", "stop_reason", ""),
    ("Execution", "stop message", "", "stop_message", ""),
    ("Execution", "simulated time", "", "sim_time_s", " s"),
    ("Execution", "ticks", "", "ticks", ""),
    ("Execution", "wall time", "", "wall_s", " s"),
    ("Execution", "faults", "", "faults", ""),
    ("Execution", "code-gate failures", "", "gate_failures", ""),
    ("Execution", "replans", "", "replans", ""),
    ("LLM", "LLM calls", "llm", "calls", ""),
    ("LLM", "input tokens", "llm", "input_tokens", ""),
    ("LLM", "cached input tokens", "llm", "cached_input_tokens", ""),
    ("LLM", "output tokens", "llm", "output_tokens", ""),
    ("LLM", "LLM errors", "llm", "errors", ""),
    ("LLM", "repairs", "llm", "repairs", ""),
    ("LLM", "rejected units", "llm", "rejected_units", ""),
    ("LLM", "rejected replies", "llm", "rejected_replies", ""),
    ("LLM", "rejected by cause", "llm", "rejected_by_cause", ""),
)
_SHOWN = frozenset({k for _, _, src, k, _ in _METRICS if not src}) | {
    "shield",
    "llm",
    "success",
    "verdict",
    "final_statuses",
    "unit_times",
    "sandbox",
    "assumptions",  # listed once, in the Mission section
}
_EXECUTION = frozenset({"started", "message", "fault_list", "fault_decided", "gif_skipped"})
_STAGE_KEYS = ("calls", "errors", "input_tokens", "output_tokens", "cost_usd", "latency_s")
_MAX_DEPTH = 8
_UNIT = re.compile(r"^node(\d+)\.(\w+)$")

_RLIMITS = {  # resource name: (label, value text)
    "RLIMIT_AS": ("address space", "bytes"),
    "RLIMIT_DATA": ("data segment", "bytes"),
    "RLIMIT_STACK": ("stack", "bytes"),
    "RLIMIT_FSIZE": ("file writes", "bytes"),
    "RLIMIT_CORE": ("core dumps", "bytes"),
    "RLIMIT_MSGQUEUE": ("POSIX message queues", "bytes"),
    "RLIMIT_NOFILE": ("open files", "count"),
    "RLIMIT_NPROC": ("processes and threads", "count"),
    "RLIMIT_CPU": ("CPU time", "seconds"),
}


def fmt(value: Any) -> str:
    """A scalar as page text: booleans as yes/no, None as a dash, floats to 6 digits.

    Args:
        value: the value (a dict or list is shown as ``nested`` shows it, as plain text).

    Returns:
        The text.

    Example:
        fmt(0.1 + 0.2)  # -> "0.3"
    """
    if isinstance(value, bool):
        return "yes" if value else "no"
    if value is None:
        return "—"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, dict):
        return ", ".join(f"{k} {fmt(v)}" for k, v in value.items()) or "none"
    if isinstance(value, list):
        return ", ".join(fmt(v) for v in value) or "none"
    return str(value)


def seconds_text(seconds: float) -> str:
    """A duration with a unit that suits it (µs, ms or s, three significant digits).

    Example:
        seconds_text(0.020201)  # -> "20.2 ms"
    """
    s = float(seconds)
    if s == 0:
        return "0 s"
    if abs(s) < 1e-3:
        return f"{s * 1e6:.3g} µs"
    if abs(s) < 1:
        return f"{s * 1e3:.3g} ms"
    return f"{s:.3g} s"


def _bytes_text(n: int) -> str:
    for unit, size in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n} B"


def nested(value: Any, depth: int = 0) -> Markup | str:
    """A value as page content: a dict as a key/value table, a list of scalars as a list, a list
    of records as a table (few keys) or a list of key/value tables, a scalar as :func:`fmt` text.

    Args:
        value: the value (JSON data).
        depth: the nesting depth so far (deeper than 8 is shown as plain text).

    Returns:
        Escaped markup for a dict or list, plain text (escaped by the template) otherwise.

    Example:
        nested({"accel": 85, "warnings": []})
    """
    if not isinstance(value, dict | list) or not value:
        return fmt(value)
    if depth >= _MAX_DEPTH:
        return fmt(value)
    if isinstance(value, dict):
        rows = Markup("").join(
            Markup("<tr><th>{}</th><td>{}</td></tr>").format(k, nested(v, depth + 1))
            for k, v in value.items()
        )
        return Markup('<table class="kv" style="margin:0">{}</table>').format(rows)
    if all(isinstance(v, dict) for v in value):
        keys = list(dict.fromkeys(k for v in value for k in v))
        if len(keys) <= 4:
            head = Markup("").join(Markup("<th>{}</th>").format(k) for k in keys)
            body = Markup("").join(
                Markup("<tr>{}</tr>").format(
                    Markup("").join(
                        Markup("<td>{}</td>").format(nested(v.get(k, ""), depth + 1)) for k in keys
                    )
                )
                for v in value
            )
            return Markup('<table style="margin:0"><tr>{}</tr>{}</table>').format(head, body)
    items = Markup("").join(Markup("<li>{}</li>").format(nested(v, depth + 1)) for v in value)
    return Markup('<ul style="margin:0;padding-left:18px">{}</ul>').format(items)


def _on(report: dict[str, Any], key: str, detail: str = "") -> str:
    if key not in report:
        return "not reported"
    return ("on" + (f", {detail}" if detail else "")) if report[key] else "off"


def _rlimits(limits: Any) -> Markup | str:
    """The resource limits in a few lines: the set ones, then those set to 0 (none allowed)."""
    if not isinstance(limits, dict) or not limits:
        return nested(limits)
    lines: list[Markup | str] = []
    zeros: list[str] = []
    for name, value in limits.items():
        label, kind = _RLIMITS.get(str(name), (str(name).removeprefix("RLIMIT_").lower(), ""))
        if isinstance(value, bool) or not isinstance(value, int):
            lines.append(Markup("{} {}").format(label, nested(value, 1)))
        elif value == 0:
            zeros.append(label)
        elif value < 0:
            lines.append(f"{label} unlimited")
        else:
            text = {"bytes": _bytes_text(value), "seconds": f"{value} s"}.get(kind, str(value))
            lines.append(f"{label} {text}")
    if zeros:
        lines.append("none allowed: " + ", ".join(zeros))
    return Markup("<br>").join(lines)


def _user(report: dict[str, Any]) -> str:
    before, uid, gid = report.get("uid_before"), report.get("uid"), report.get("gid")
    now = f"uid {uid}" + (f", gid {gid}" if gid is not None else "")
    if before == 0:
        return f"started as root, dropped to {now}" if report.get("uid_drop") else "runs as root"
    return f"not started as root (uid {before})" if before is not None else now


_SANDBOX: tuple[tuple[str, tuple[str, ...], Callable[[dict[str, Any]], Any]], ...] = (
    # (label, the report keys the row shows, its value)
    (
        "system-call filter (seccomp)",
        ("seccomp", "seccomp_denied"),
        lambda r: _on(r, "seccomp", f"{r.get('seccomp_denied', 0)} system calls refused"),
    ),
    (
        "file-system rules (Landlock)",
        ("landlock", "landlock_abi"),
        lambda r: _on(r, "landlock", f"ABI {r['landlock_abi']}" if r.get("landlock_abi") else ""),
    ),
    ("no new privileges", ("no_new_privs",), lambda r: _on(r, "no_new_privs")),
    ("user", ("uid_before", "uid", "gid", "uid_drop"), _user),
    ("imports after hardening", ("imports_after_drop",), lambda r: fmt(r["imports_after_drop"])),
    ("namespaces (bubblewrap)", ("bwrap",), lambda r: _on(r, "bwrap")),
    (
        "network isolated",
        ("network_isolated",),
        lambda r: {True: "yes", False: "no"}.get(r["network_isolated"], "unknown"),
    ),
    ("resource limits", ("rlimits",), lambda r: _rlimits(r["rlimits"])),
    ("warnings", ("warnings",), lambda r: nested(r["warnings"]) if r["warnings"] else "none"),
    ("library errors", ("lib_errors",), lambda r: nested(r["lib_errors"])),
)


def _sandbox_rows(report: dict[str, Any]) -> list[tuple[str, Markup | str]]:
    rows: list[tuple[str, Markup | str]] = []
    used: set[str] = set()
    for label, keys, value in _SANDBOX:
        if keys[0] in report or (label == "user" and "uid" in report):
            rows.append((label, value(report)))
            used.update(keys)
    rows += [(k.replace("_", " "), nested(v)) for k, v in report.items() if k not in used]
    return rows


def _walk(node: Any) -> Iterator[dict[str, Any]]:
    stack = [node]
    while stack:
        n = stack.pop()
        if isinstance(n, dict):
            yield n
            stack.extend(reversed(n.get("children") or []))


def _unit_nodes(events: list[dict[str, Any]]) -> dict[str, tuple[Any, str]]:
    """Each deployed unit's node and the node's task at the time (the last deployment wins)."""
    tasks: dict[Any, str] = {}
    out: dict[str, tuple[Any, str]] = {}
    for e in events:
        if e.get("event") in ("tree", "run_start") and isinstance(e.get("tree"), dict):
            tasks = {n.get("idx"): str(n.get("task_name") or "") for n in _walk(e["tree"])}
        elif e.get("event") == "deploy" and e.get("unit") is not None:
            out[str(e["unit"])] = (e.get("node"), tasks.get(e.get("node"), ""))
    return out


def _unit_time(value: Any) -> tuple[float | None, float | None, Any]:
    """(CPU seconds, wall seconds, calls) of a ``unit_times`` entry: seconds, or a record."""
    if isinstance(value, bool):
        return None, None, None
    if isinstance(value, int | float):
        return float(value), None, None
    if not isinstance(value, dict):
        return None, None, None

    def num(*keys: str) -> float | None:
        v = next((value[k] for k in keys if k in value), None)
        return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else None

    return num("cpu_s", "cpu", "seconds", "s"), num("wall_s", "wall"), value.get("calls")


def _unit_rows(times: dict[str, Any], events: list[dict[str, Any]]) -> list[tuple[Markup, Any]]:
    nodes = _unit_nodes(events)
    parsed = {str(u): _unit_time(v) for u, v in times.items()}
    total = sum(cpu for cpu, _, _ in parsed.values() if cpu is not None)
    rows: list[tuple[Markup, Any]] = []
    order = sorted(parsed, key=lambda u: -(parsed[u][0] or parsed[u][1] or 0.0))
    for unit in order:
        cpu, wall, calls = parsed[unit]
        node, task = nodes.get(unit, (None, ""))
        match = _UNIT.match(unit)
        if node is None and match:
            node = int(match.group(1))
        if unit == "mission_finished":
            where = "the mission-finish condition"
        else:
            where = f"node {node}" + (f": {task}" if task else "") if node is not None else ""
        label = Markup("<code>{}</code>").format(unit)
        if where:
            label += Markup('<br><span class="muted small">{}</span>').format(where)
        parts = []
        if cpu is not None:
            share = f" ({cpu / total:.0%})" if total > 0 else ""
            parts.append(Markup('{} CPU<span class="muted small">{}</span>').format(
                seconds_text(cpu), share
            ))  # fmt: skip
        if wall is not None:
            parts.append(Markup("{} wall").format(seconds_text(wall)))
        if calls is not None:
            parts.append(Markup("{} calls").format(fmt(calls)))
        if cpu is None and wall is None and calls is None:
            parts.append(Markup("{}").format(nested(times[unit])))
        rows.append((label, Markup("<br>").join(parts)))
    if len(parsed) > 1 and total > 0:
        rows.append((Markup("<b>total</b>"), Markup("<b>{} CPU</b>").format(seconds_text(total))))
    return rows


def metrics_view(
    record: dict[str, Any], mission: dict[str, Any], events: list[dict[str, Any]]
) -> dict[str, Any]:
    """The Metrics block for the template.

    Args:
        record: ``result.json``.
        mission: ``mission.yaml`` (for its category).
        events: the session log (for each unit's node).

    Returns:
        ``{"groups": [(title, [(label, value)])], "verdict", "finals", "stages"}``; a label or
        value is text or escaped :class:`~markupsafe.Markup`.

    Example:
        view = metrics_view(json.loads(Path("runs/C01/result.json").read_text()), {}, [])
    """
    llm = record.get("llm") if isinstance(record.get("llm"), dict) else {}
    est = " (estimated)" if llm.get("tokens_estimated") else ""
    groups: dict[str, list[tuple[Any, Any]]] = {
        "Run": [],
        "Execution": [],
        "LLM": [],
        "Sandbox": [],
        "CPU time per unit": [],
    }
    for group, label, src, key, unit in _METRICS:
        data = llm if src else record
        if key not in data or (isinstance(data[key], dict | list) and not data[key]):
            continue
        if isinstance(data[key], dict | list):
            groups[group].append((label, nested(data[key])))
            continue
        value = fmt(data[key]) + (unit if data[key] is not None else "")
        groups[group].append((label, value + (est if key.endswith("tokens") else "")))
    if mission.get("category"):
        groups["Run"].insert(1, ("category", str(mission["category"])))
    for k, v in record.items():
        if k not in _SHOWN and not (isinstance(v, dict | list) and not v):  # not "fault list: none"
            groups["Execution" if k in _EXECUTION else "Run"].append(
                (k.replace("_", " "), nested(v))
            )
    if isinstance(record.get("shield"), dict):
        shield = ", ".join(f"{k} {v}" for k, v in record["shield"].items()) or "none"
        groups["Execution"].append(("shield interventions", shield))
    if "cost_usd" in llm:
        basis = f" ({llm['cost_basis']})" if llm.get("cost_basis") else ""
        groups["LLM"].append(("cost", f"${float(llm['cost_usd'] or 0):.4f}{basis}"))
    sandbox = record.get("sandbox")
    if isinstance(sandbox, dict) and sandbox:
        groups["Sandbox"] = _sandbox_rows(sandbox)
    elif sandbox:
        groups["Sandbox"] = [("report", nested(sandbox))]
    times = record.get("unit_times")
    if isinstance(times, dict) and times:
        groups["CPU time per unit"] = _unit_rows(times, events)
    elif times:
        groups["CPU time per unit"] = [("units", nested(times))]
    success = record.get("success")
    label = {True: "success", False: "failure"}.get(success, "no verdict")
    finals = [
        {"idx": k, "status": str(v), "fill": status_colors(v)[0], "stroke": status_colors(v)[1]}
        for k, v in (record.get("final_statuses") or {}).items()
    ]
    stages = [
        {"stage": stage, **{k: fmt(d.get(k)) for k in _STAGE_KEYS}}
        for stage, d in (llm.get("by_stage") or {}).items()
        if isinstance(d, dict)
    ]
    return {
        "groups": [(g, rows) for g, rows in groups.items() if rows],
        "verdict": {"ok": success, "label": label, "text": str(record.get("verdict") or "")},
        "finals": finals,
        "stages": stages,
    }
