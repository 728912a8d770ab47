"""The bench index page: ``index.html``, one self-contained page linking every run's report."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..errors import ValidationError
from ..yamltext import read_yaml
from .report import REPORT_NAME, environment

INDEX_NAME = "index.html"
"""The index page's file name."""

__all__ = ["INDEX_NAME", "markdown_blocks", "write_index"]


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def markdown_blocks(text: str) -> list[dict[str, Any]]:
    """Split simple Markdown (headings, pipe tables, paragraphs) into blocks for the template.

    Args:
        text: the Markdown, e.g. ``bench.md``.

    Returns:
        Blocks in order: ``{"kind": "heading", "text"}``, ``{"kind": "table", "header": [...],
        "rows": [[...], ...]}`` or ``{"kind": "para", "text"}``; no HTML is interpreted.

    Example:
        blocks = markdown_blocks("| a | b |\\n|---|---|\\n| 1 | 2 |")
    """
    blocks: list[dict[str, Any]] = []
    para: list[str] = []

    def flush() -> None:
        if para:
            blocks.append({"kind": "para", "text": " ".join(para)})
            para.clear()

    for raw in text.splitlines():
        line = raw.strip()
        if line.startswith("|"):
            flush()
            cells = _cells(line)
            if all(set(c) <= set(":- ") and c for c in cells):
                continue
            last = blocks[-1] if blocks else None
            if last is not None and last["kind"] == "table" and last.get("open"):
                last["rows"].append(cells)
            else:
                blocks.append({"kind": "table", "header": cells, "rows": [], "open": True})
            continue
        if blocks and blocks[-1].get("open"):
            blocks[-1]["open"] = False
        if not line:
            flush()
        elif line.startswith("#"):
            flush()
            blocks.append({"kind": "heading", "text": line.lstrip("#").strip()})
        else:
            para.append(line)
    flush()
    for b in blocks:
        b.pop("open", None)
    return blocks


def _rows_block(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    header: list[str] = []
    for row in rows:
        header += [str(k) for k in row if str(k) not in header]
    body = [["" if row.get(h) is None else str(row.get(h)) for h in header] for row in rows]
    return {"kind": "table", "header": header, "rows": body}


def _yes_no(value: Any) -> str:
    return (
        {True: "yes", False: "no"}.get(value, "—") if isinstance(value, bool | None) else str(value)
    )


def _run_row(run: Path, out_dir: Path) -> dict[str, Any]:
    result_path, mission_path = run / "result.json", run / "mission.yaml"
    record: dict[str, Any] = {}
    if result_path.is_file():
        try:
            loaded = json.loads(result_path.read_text(encoding="utf-8"))
        except (OSError, ValueError, RecursionError):  # a damaged result.json: the row says so
            loaded = {"stop_reason": "unreadable result.json"}
        record = loaded if isinstance(loaded, dict) else {}
    mission: Any = {}
    if mission_path.is_file():
        try:
            mission = read_yaml(mission_path, allow_empty=True) or {}
        except ValidationError:  # a run folder's mission.yaml is lan2cb's; a broken one is left out
            mission = {}
    mission = mission if isinstance(mission, dict) else {}
    llm = record.get("llm") if isinstance(record.get("llm"), dict) else {}
    report = run / REPORT_NAME
    success = record.get("success")
    config = [f"model {record.get('model') or '—'}", f"template {_yes_no(record.get('template'))}"]
    if record.get("faithful") is not None:
        config.append(f"faithful {_yes_no(record.get('faithful'))}")
    if record.get("seed") is not None:
        config.append(f"seed {record['seed']}")
    est = "~" if llm.get("tokens_estimated") else ""
    return {
        "name": run.name,
        "href": Path(os.path.relpath(report, out_dir)).as_posix() if report.is_file() else "",
        "mission": str(record.get("mission") or mission.get("id") or run.name),
        "category": str(mission.get("category") or ""),
        "description": str(mission.get("description") or "").strip(),
        "config": ", ".join(config),
        "success": {True: "success", False: "failure"}.get(success, "no verdict"),
        "ok": success,
        "verdict": str(record.get("verdict") or ""),
        "finished": _yes_no(record.get("mission_finished")),
        "sim_time": "" if record.get("sim_time_s") is None else f"{record['sim_time_s']:g}",
        "calls": str(llm.get("calls", "")),
        "input": f"{est}{llm['input_tokens']}" if "input_tokens" in llm else "",
        "output": f"{est}{llm['output_tokens']}" if "output_tokens" in llm else "",
        "cost": f"{float(llm['cost_usd'] or 0):.4f}" if "cost_usd" in llm else "",
    }


def write_index(
    out_dir: Path,
    runs: Sequence[Path],
    title: str,
    table: str | Sequence[Mapping[str, Any]] | None = None,
) -> Path:
    """Write ``out_dir/index.html``: a self-contained page linking each run's ``report.html``.

    Each run gets one row (relative link to its report, mission, configuration, oracle verdict,
    mission finished, simulated time, LLM calls, input/output tokens, cost in USD), read from its
    ``result.json`` and ``mission.yaml``; a summary table may be shown above the runs.

    Args:
        out_dir: the folder to write ``index.html`` into (created if missing).
        runs: the run folders, in the order to list them.
        title: the page title.
        table: a summary shown above the runs: Markdown text (headings, pipe tables and paragraphs,
            e.g. ``bench.md``), or rows as mappings (column name -> value), or None.

    Returns:
        The path of the written ``index.html``.

    Example:
        index = write_index(Path("bench_out"), run_dirs, "lan2cb bench", bench_md_text)
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if table is None:
        blocks: list[dict[str, Any]] = []
    elif isinstance(table, str):
        blocks = markdown_blocks(table)
    else:
        blocks = [_rows_block(list(table))]
    rows = [_run_row(Path(r), out_dir) for r in runs]
    verdicts = [r["ok"] for r in rows if r["ok"] is not None]
    summary = {"runs": len(rows), "verdicts": len(verdicts), "successes": sum(map(bool, verdicts))}
    html = (
        environment()
        .get_template("index.html.j2")
        .render(title=title, blocks=blocks, rows=rows, summary=summary)
    )
    out = out_dir / INDEX_NAME
    out.write_text(html, encoding="utf-8")
    return out
