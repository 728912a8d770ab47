"""Aggregating benchmark runs into the paper's Table I: per category and overall, per configuration:
average success rate, input and output tokens (thousands), average cost, output tokens per error.

Several models (``lan2cb bench --models FILE``) are separate row groups of Table I, in the order
the bench was given them (its ``configs``); ``bench.md`` then also shows them side by side, one
column per model (:func:`side_by_side`), which the index page shows too. A bench of one model
reads as before."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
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
        "errors_per_run": round(errors / len(records), 2),
    }


def _label(model: Any) -> str:
    """A model's label in the table: its spec, ``reference`` for the reference responses."""
    return str(model) if model else "reference"


def aggregate(
    records: list[dict[str, Any]], models: Sequence[str | None] | None = None
) -> dict[str, Any]:
    """``{"entries": [...], "runs": records, "models": [...]}``: one entry per (configuration,
    category) and one ``overall`` per configuration, model by model.

    Args:
        records: the runs' summary records (:func:`lan2cb.bench.runner.summary`).
        models: the models in the order the bench was given them (None: the reference
            responses); the models of the records not named come after, by configuration name.
    """
    by_config: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in records:
        by_config[r["config"]].append(r)
    present = [_label(recs[0].get("model")) for _, recs in sorted(by_config.items())]
    order = _ordered([_label(m) for m in models or ()] + present, present)
    rank = {m: i for i, m in enumerate(order)}
    entries = []
    for config, recs in sorted(
        by_config.items(), key=lambda item: (rank[_label(item[1][0].get("model"))], item[0])
    ):
        meta = {k: recs[0].get(k) for k in ("model", "template", "faithful")}
        meta["code"] = recs[0].get("code", "tree")
        for cat in CATEGORIES:
            subset = [r for r in recs if r.get("category") == cat]
            if subset:
                entries.append({"config": config, "category": cat, **meta, **_entry(subset)})
        entries.append({"config": config, "category": "overall", **meta, **_entry(recs)})
    return {"entries": entries, "runs": records, "models": order}


def _ordered(labels: Sequence[str], present: Sequence[str]) -> list[str]:
    """``labels`` without repeats, only those in ``present``."""
    keep = set(present)
    return [m for m in dict.fromkeys(labels) if m in keep]


def model_order(bench: dict[str, Any]) -> list[str]:
    """The models of a bench's entries in the order it was given them: as its ``configs`` list
    them (``lan2cb bench`` adds them to ``bench.json``), else as its ``models`` do, else as its
    entries come."""
    present = [_label(e.get("model")) for e in bench.get("entries") or []]
    configs = [c for c in bench.get("configs") or [] if isinstance(c, dict)]
    given = [_label(c.get("model")) for c in configs] + [
        _label(m) for m in bench.get("models") or []
    ]
    return _ordered(given + present, present)


def _fmt(value: Any, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def render_markdown(bench: dict[str, Any], title: str = "") -> str:
    """``bench.md``: Table I (one row group per model, in :func:`model_order`; per category and
    setting), the models side by side when there are several (:func:`side_by_side`), per-mission
    rows and failure reasons."""
    lines = [f"# {title}" if title else "# Benchmark", ""]
    lines += [
        "| Mission Category | Model | W/ Template | Faithful | Code | Avg. Success Rate "
        "| Avg. Input Tokens (10^3) | Avg. Output Tokens (10^3) | Avg. Calls | Avg. Cost ($) "
        "| Avg. Tokens / Err (10^3) | Runs |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    order = {c: i for i, c in enumerate((*CATEGORIES, "overall"))}
    rank = {m: i for i, m in enumerate(model_order(bench))}
    for e in sorted(
        bench["entries"],
        key=lambda e: (rank[_label(e.get("model"))], order[e["category"]], *_setting_key(e)),
    ):
        tpe = None if e["tokens_per_error"] is None else e["tokens_per_error"] / 1000
        lines.append(
            f"| {CATEGORY_NAMES[e['category']]} | {_cell(e['model'])} | {'yes' if e['template'] else 'no'} | "
            f"{'yes' if e['faithful'] else 'no'} | {e.get('code', 'tree')} | {_fmt(e['success_rate'])} | "
            f"{_fmt(e['input_tokens_k'])} | {_fmt(e['output_tokens_k'])} | {_fmt(e.get('calls'), 1)} | "
            f"{_fmt(e['cost_usd'], 3)} | {_fmt(tpe)} | {e['runs']} |"
        )
    lines += [
        "",
        "Tokens per error are output tokens per error (thousands); '-' means no run made an error.",
        "",
    ]
    compared = side_by_side(bench)
    if compared is not None:
        header, rows = compared
        lines += ["## Models side by side", "", "| " + " | ".join(header) + " |",
                  "|" + "---|" * len(header)]  # fmt: skip
        lines += ["| " + " | ".join(row) + " |" for row in rows]
        lines += [
            "",
            "Success rates by category, then over every mission; tokens, cost and errors are "
            "averages per run over every mission; '-': no such runs.",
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


def _setting_key(e: dict[str, Any]) -> tuple[bool, bool, bool]:
    """Table I's order of the settings of a model: with the template first, then without;
    faithful after; ready code after tree."""
    return (not e.get("template"), bool(e.get("faithful")), e.get("code", "tree") != "tree")


def _setting(e: dict[str, Any]) -> str:
    """A setting in words: ``template``, ``no template``, then ``, faithful``, ``, ready code``."""
    words = "template" if e.get("template") else "no template"
    if e.get("faithful"):
        words += ", faithful"
    if e.get("code", "tree") != "tree":
        words += f", {e.get('code')} code"
    return words


def _cell(value: Any) -> str:
    """A table cell's text on one line, without the '|' that would end it."""
    return " ".join(str(value).split()).replace("|", "/")


_MEASURES: tuple[tuple[str, str, int], ...] = (
    ("Avg. Input Tokens (10^3)", "input_tokens_k", 2),
    ("Avg. Output Tokens (10^3)", "output_tokens_k", 2),
    ("Avg. Cost ($)", "cost_usd", 3),
    ("Avg. Errors / Run", "errors_per_run", 2),
)
"""The overall measures of :func:`side_by_side` after the success rates: title, entry key,
digits shown."""


def side_by_side(bench: dict[str, Any]) -> tuple[list[str], list[list[str]]] | None:
    """The models of a bench side by side: one column per model (in :func:`model_order`), one
    row per setting and measure: the success rate per category and overall, then the overall
    input and output tokens, cost and errors per run ('-': no such runs, or no cost known).
    None when the bench has fewer than two models.

    Returns:
        ``(header, rows)``: the header ``["Setting", "Measure", <model>...]`` and rows of cells.
    """
    models = model_order(bench)
    if len(models) < 2:
        return None
    cells: dict[tuple[str, str, str], dict[str, Any]] = {}
    settings: dict[str, tuple[bool, bool, bool]] = {}
    for e in bench.get("entries") or []:
        setting = _setting(e)
        settings.setdefault(setting, _setting_key(e))
        cells[(setting, e["category"], _label(e.get("model")))] = e
    categories = [c for c in CATEGORIES if any(key[1] == c for key in cells)]
    measures = [(f"Avg. Success Rate, {CATEGORY_NAMES[c]}", c, "success_rate", 2)
                for c in (*categories, "overall")]  # fmt: skip
    measures += [(title, "overall", key, digits) for title, key, digits in _MEASURES]
    rows = []
    for setting in sorted(settings, key=lambda s: settings[s]):
        for title, cat, key, digits in measures:
            values = [cells.get((setting, cat, m), {}).get(key) for m in models]
            rows.append([setting, title, *(_fmt(v, digits) for v in values)])
    return ["Setting", "Measure", *(_cell(m) for m in models)], rows
