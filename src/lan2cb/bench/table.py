"""Aggregating benchmark runs into the paper's Table I: per category and overall, per configuration:
average success rate, input and output tokens (thousands), average cost, output tokens per error."""

from __future__ import annotations

from collections import defaultdict
from statistics import mean
from typing import Any

CATEGORIES = ("A", "B", "C")
CATEGORY_NAMES = {"A": "Category A", "B": "Category B", "C": "Category C", "overall": "Overall"}


def _entry(records: list[dict[str, Any]]) -> dict[str, Any]:
    costs = [r.get("cost_usd") for r in records]
    errors = sum(r.get("errors", 0) for r in records)
    output = sum(r.get("output_tokens", 0) for r in records)
    return {
        "runs": len(records),
        "success_rate": round(mean(1.0 if r.get("success") else 0.0 for r in records), 4),
        "input_tokens_k": round(mean(r.get("input_tokens", 0) for r in records) / 1000, 3),
        "output_tokens_k": round(mean(r.get("output_tokens", 0) for r in records) / 1000, 3),
        "calls": round(mean(r.get("calls", 0) for r in records), 2),
        "cost_usd": None if any(c is None for c in costs) else round(mean(costs), 5),
        # output tokens per error, as in the paper (None when no run made an error)
        "tokens_per_error": round(output / errors, 1) if errors else None,
        "errors": errors,
    }


def aggregate(records: list[dict[str, Any]]) -> dict[str, Any]:
    """``{"entries": [...], "runs": records}``: one entry per (configuration, category) and one
    ``overall`` per configuration."""
    by_config: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in records:
        by_config[r["config"]].append(r)
    entries = []
    for config, recs in sorted(by_config.items()):
        meta = {k: recs[0].get(k) for k in ("model", "template", "faithful")}
        meta["code"] = recs[0].get("code", "tree")
        for cat in CATEGORIES:
            subset = [r for r in recs if r.get("category") == cat]
            if subset:
                entries.append({"config": config, "category": cat, **meta, **_entry(subset)})
        entries.append({"config": config, "category": "overall", **meta, **_entry(recs)})
    return {"entries": entries, "runs": records}


def _fmt(value: Any, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def render_markdown(bench: dict[str, Any], title: str = "") -> str:
    """``bench.md``: Table I per configuration model, per-mission rows and failure reasons."""
    lines = [f"# {title}" if title else "# Benchmark", ""]
    lines += [
        "| Mission Category | Model | W/ Template | Faithful | Code | Avg. Success Rate "
        "| Avg. Input Tokens (10^3) | Avg. Output Tokens (10^3) | Avg. Calls | Avg. Cost ($) "
        "| Avg. Tokens / Err (10^3) | Runs |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    order = {c: i for i, c in enumerate((*CATEGORIES, "overall"))}
    for e in sorted(
        bench["entries"],
        key=lambda e: (
            order[e["category"]],
            e["model"] or "",
            not e["template"],
            e["faithful"],
            e.get("code", "tree") != "tree",
        ),
    ):
        tpe = None if e["tokens_per_error"] is None else e["tokens_per_error"] / 1000
        lines.append(
            f"| {CATEGORY_NAMES[e['category']]} | {e['model']} | {'yes' if e['template'] else 'no'} | "
            f"{'yes' if e['faithful'] else 'no'} | {e.get('code', 'tree')} | {_fmt(e['success_rate'])} | "
            f"{_fmt(e['input_tokens_k'])} | {_fmt(e['output_tokens_k'])} | {_fmt(e.get('calls'), 1)} | "
            f"{_fmt(e['cost_usd'], 3)} | {_fmt(tpe)} | {e['runs']} |"
        )
    lines += [
        "",
        "Tokens per error are output tokens per error (thousands); '-' means no run made an error.",
        "",
    ]
    lines += ["## Runs", "", "| Mission | Category | Configuration | Run | Success | Input tokens | Output tokens | Cost ($) | Errors | Reason |",
              "|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in sorted(bench["runs"], key=lambda r: (r["mission"], r["config"], r.get("run", 0))):
        lines.append(
            f"| {r['mission']} | {r.get('category', '?')} | {r['config']} | {r.get('run', '')} | "
            f"{'yes' if r.get('success') else 'no'} | {r.get('input_tokens', 0)} | {r.get('output_tokens', 0)} | "
            f"{_fmt(r.get('cost_usd'), 4)} | {r.get('errors', 0)} | {str(r.get('verdict', '')).replace('|', '/')} |"
        )
    failures = [r for r in bench["runs"] if not r.get("success")]
    lines += ["", "## Failures", ""]
    lines += [
        f"- {r['mission']} ({r['config']}, run {r.get('run', '')}): {r.get('verdict', '')}"
        for r in failures
    ] or ["None."]
    return "\n".join(lines) + "\n"
