"""Several models in one bench (``lan2cb bench --models FILE``): the models file and its one-line
problems, the configurations it gives, Table I with one row group per model, the models side by
side in bench.md and index.html, and a single model's table as before."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import pytest

from lan2cb.bench.models import (
    ModelEntry,
    bench_configs,
    check_keys,
    describe_models,
    load_models,
    models_from_data,
)
from lan2cb.bench.runner import Config, config_dicts
from lan2cb.bench.table import aggregate, model_order, render_markdown, side_by_side
from lan2cb.errors import ValidationError
from lan2cb.viz.index import write_index

ROOT = Path(__file__).resolve().parent.parent
MISSIONS = ROOT / "data" / "missions"
EXAMPLE = ROOT / "examples" / "models.yaml"
GPT, QWEN = "openai/gpt-4.1", "ollama/qwen2.5-coder:7b"


def _problems(tmp_path: Path, text: str) -> list[str]:
    """The problem lines of a models file holding ``text``."""
    path = tmp_path / "models.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ValidationError) as info:
        load_models(path, env={})
    lines = str(info.value).splitlines()
    assert len(lines) == len(info.value.problems)
    assert all(line.startswith(f"{path}: ") for line in lines), lines
    return [line.removeprefix(f"{path}: ") for line in lines]


# -- the models file --------------------------------------------------------------------------


def test_the_example_file_loads_in_order() -> None:
    models = load_models(EXAMPLE, env={})
    assert [m.model for m in models] == [GPT, QWEN, "qwen2.5-coder-32b"]
    assert models[0].api_key_env == "OPENAI_API_KEY" and models[0].base_url is None
    assert models[2].base_url == "http://127.0.0.1:8000/v1"
    assert describe_models(models).startswith(f"3 models ({GPT}, {QWEN}, ")
    assert describe_models(models[:1]) == GPT
    assert describe_models(None).startswith("the reference responses")


def test_a_missing_field_is_one_line_naming_the_entry(tmp_path: Path) -> None:
    text = f"models:\n  - model: {GPT}\n  - base_url: http://127.0.0.1:8000/v1\n"
    assert _problems(tmp_path, text) == ["models[1].model: required field is missing"]
    assert _problems(tmp_path, "models: []\n") == [
        "models: needs at least one entry {model, base_url, api_key_env}"
    ]
    assert _problems(tmp_path, f"- model: {GPT}\n") == [
        "expected a mapping with 'models', a list of {model, base_url, api_key_env}"
    ]


def test_an_unknown_field_is_one_line_with_a_hint(tmp_path: Path) -> None:
    text = f"models:\n  - model: {QWEN}\n    base_ur: http://127.0.0.1:8000/v1\n"
    assert _problems(tmp_path, text) == [
        f"models[0].base_ur: unknown field (did you mean 'base_url'?) (entry {QWEN!r})"
    ]
    assert _problems(tmp_path, f"model:\n  - model: {GPT}\n") == [
        "models: required field is missing",
        "model: unknown field (did you mean 'models'?)",
    ]


@pytest.mark.parametrize(
    ("entry", "field"),
    [
        ("api_key: sk-proj-abc123SECRET", "api_key"),
        ("api_key_env: sk-proj-abc123SECRET", "api_key_env"),
        ("api_key_env: abc123SECRETabc123SECRETabc123SECRET", "api_key_env"),
        ("base_url: https://me:abc123SECRET@api.example.com/v1", "base_url"),
    ],
)
def test_a_key_in_the_file_is_refused_without_repeating_it(
    tmp_path: Path, entry: str, field: str
) -> None:
    (line,) = _problems(tmp_path, f"models:\n  - model: {GPT}\n    {entry}\n")
    assert line.startswith(f"models[0].{field}: ") and line.endswith(f"(entry {GPT!r})"), line
    assert "SECRET" not in line
    assert "environment variable" in line


def test_a_variable_name_with_a_dollar_says_so(tmp_path: Path) -> None:
    (line,) = _problems(tmp_path, f"models:\n  - model: {GPT}\n    api_key_env: $MY_KEY\n")
    assert (
        line
        == f"models[0].api_key_env: write the variable's name without '$': MY_KEY (entry {GPT!r})"
    )


def test_a_model_twice_is_refused_even_spelled_as_its_folder(tmp_path: Path) -> None:
    text = f"models:\n  - model: {GPT}\n  - model: {QWEN}\n  - model: openai_GPT-4.1\n"
    assert _problems(tmp_path, text) == [
        "models[2].model: 'openai_GPT-4.1' is also models[0] (each model once: its runs go to "
        "the folder openai_GPT-4.1-...)"
    ]


def test_every_problem_at_once_in_file_order(tmp_path: Path) -> None:
    text = (
        "models:\n"
        f"  - model: {GPT}\n"
        "  - model: manual\n"
        "  - model: nowhere/model\n"
        "  - model: vllm/x\n    base_url: ftp://gpu-box\n"
        f"  - model: {GPT}\n"
    )
    lines = _problems(tmp_path, text)
    assert [line.split(":")[0] for line in lines] == [
        "models[1].model",
        "models[2].model",
        "models[3].base_url",
        "models[4].model",
    ], lines
    assert "lan2cb run MISSION --model manual" in lines[0]
    assert "unknown provider 'nowhere'" in lines[1] and "give a base_url" in lines[1]
    assert "the scheme must be http or https" in lines[2]
    assert "is also models[0]" in lines[3]


def test_a_broken_yaml_file_is_one_line(tmp_path: Path) -> None:
    (line,) = _problems(tmp_path, "models: [\n")
    assert line.startswith("line ") and "YAML syntax error" in line
    with pytest.raises(ValidationError, match="cannot read the models file: file not found"):
        load_models(tmp_path / "none.yaml")


def test_check_keys_names_the_variables_to_set() -> None:
    models = models_from_data(
        {"models": [{"model": GPT}, {"model": QWEN}, {"model": "vllm/m", "api_key_env": "GPU"}]},
        env={},
    )
    with pytest.raises(ValidationError) as info:
        check_keys(models, file="models.yaml", env={})
    lines = str(info.value).splitlines()
    assert len(lines) == 2
    assert lines[0].startswith("models.yaml: models[0]: ") and "OPENAI_API_KEY" in lines[0]
    assert lines[1].startswith("models.yaml: models[2]: ") and "GPU" in lines[1]
    check_keys(models, env={"OPENAI_API_KEY": "k", "GPU": "k"})  # all set: no problem


# -- the configurations -----------------------------------------------------------------------


def test_configs_go_model_by_model_then_setting() -> None:
    models = [ModelEntry(model=GPT), ModelEntry(model=QWEN, base_url="http://127.0.0.1:1/v1")]
    configs = bench_configs(models, (True, False), (False,), ("tree", "ready"))
    assert [c.name for c in configs] == [
        "openai_gpt-4.1-template",
        "openai_gpt-4.1-template-ready",
        "openai_gpt-4.1-no-template",
        "openai_gpt-4.1-no-template-ready",
        "ollama_qwen2.5-coder:7b-template",
        "ollama_qwen2.5-coder:7b-template-ready",
        "ollama_qwen2.5-coder:7b-no-template",
        "ollama_qwen2.5-coder:7b-no-template-ready",
    ]
    assert {c.base_url for c in configs[4:]} == {"http://127.0.0.1:1/v1"}
    assert configs[0] == Config(GPT, True, False, None, "tree")
    # no models: the reference responses, as lan2cb bench builds them today
    assert bench_configs(None, (True, False), (False,), ("tree",)) == [
        Config(None, True, False, None, "tree"),
        Config(None, False, False, None, "tree"),
    ]


def test_configs_carry_the_key_variable() -> None:
    (config,) = bench_configs(
        [ModelEntry(model=GPT, api_key_env="MY_KEY")], (True,), (False,), ("tree",)
    )
    assert config.api_key_env == "MY_KEY"  # type: ignore[attr-defined]


# -- Table I, side by side, index.html --------------------------------------------------------


def _records(model: str | None, template: bool, successes: list[bool], **extra: Any) -> list[dict]:
    """Summary records of one model and template setting: missions A01, A02, B01, C01 in turn."""
    missions = [("A01_a", "A"), ("A02_b", "A"), ("B01_c", "B"), ("C01_d", "C")]
    config = Config(model, template).name
    out = []
    for k, success in enumerate(successes):
        mission, category = missions[k % len(missions)]
        out.append(
            {"mission": mission, "category": category, "config": config,
             "model": model or "reference", "template": template, "faithful": False,
             "code": "tree", "run": k // len(missions) + 1, "success": success, "verdict": "v",
             "stop_reason": "mission_finished", "input_tokens": 2000 + 100 * k,
             "output_tokens": 500, "cost_usd": 0.01 if model else None, "errors": k % 2,
             "calls": 4, "folder": f"/runs/{config}/{mission}/run{k // len(missions) + 1}"} | extra
        )  # fmt: skip
    return out


def _two_models() -> dict[str, Any]:
    records = (
        _records(QWEN, False, [True, False, True, True])
        + _records(GPT, True, [True, True, True, True])
        + _records(QWEN, True, [False, False, True, True])
        + _records(GPT, False, [True, False, False, True])
    )
    bench = aggregate(records)
    configs = bench_configs(
        [ModelEntry(model=GPT), ModelEntry(model=QWEN)], (True, False), (False,), ("tree",)
    )
    bench["configs"] = config_dicts(configs)  # as lan2cb bench adds them: the order given
    return bench


def _table_rows(markdown: str) -> list[list[str]]:
    table = markdown.split("\n\n")[1]
    return [[c.strip() for c in line.strip("|").split("|")] for line in table.splitlines()[2:]]


def test_table_one_groups_the_models_in_the_order_given() -> None:
    bench = _two_models()
    assert model_order(bench) == [GPT, QWEN]  # the records and entries sort qwen first
    rows = _table_rows(render_markdown(bench, "two"))
    assert [(r[0], r[1], r[2]) for r in rows] == [
        (category, model, template)
        for model in (GPT, QWEN)
        for category in ("Category A", "Category B", "Category C", "Overall")
        for template in ("yes", "no")
    ]
    overall = {(r[1], r[2]): r for r in rows if r[0] == "Overall"}
    assert overall[(GPT, "yes")][5] == "1.00" and overall[(GPT, "no")][5] == "0.50"
    assert overall[(QWEN, "yes")][5] == "0.50" and overall[(QWEN, "no")][5] == "0.75"
    category_a = {(r[1], r[2]): r[5] for r in rows if r[0] == "Category A"}
    assert category_a == {(GPT, "yes"): "1.00", (GPT, "no"): "0.50",
                          (QWEN, "yes"): "0.00", (QWEN, "no"): "0.50"}  # fmt: skip
    # the entries of bench.json follow the same order, with the errors per run
    entries = aggregate(bench["runs"], models=[GPT, QWEN])["entries"]
    assert [e["model"] for e in entries[:8]] == [GPT] * 8
    gpt_overall = next(e for e in entries if e["config"] == "openai_gpt-4.1-template"
                       and e["category"] == "overall")  # fmt: skip
    assert gpt_overall["errors_per_run"] == 0.5 and gpt_overall["runs"] == 4


def test_the_models_side_by_side() -> None:
    bench = _two_models()
    header, rows = side_by_side(bench)  # type: ignore[misc]
    assert header == ["Setting", "Measure", GPT, QWEN]
    table = {(r[0], r[1]): r[2:] for r in rows}
    assert table[("template", "Avg. Success Rate, Overall")] == ["1.00", "0.50"]
    assert table[("no template", "Avg. Success Rate, Overall")] == ["0.50", "0.75"]
    assert table[("template", "Avg. Success Rate, Category A")] == ["1.00", "0.00"]
    assert table[("template", "Avg. Cost ($)")] == ["0.010", "0.010"]
    assert table[("template", "Avg. Input Tokens (10^3)")] == ["2.15", "2.15"]
    assert table[("template", "Avg. Errors / Run")] == ["0.50", "0.50"]
    assert [r[0] for r in rows].index("no template") == len(rows) // 2  # template first
    markdown = render_markdown(bench, "two")
    assert markdown.index("## Models side by side") < markdown.index("## Runs")
    assert f"| Setting | Measure | {GPT} | {QWEN} |" in markdown


def test_a_model_missing_a_setting_shows_a_dash() -> None:
    records = _records(GPT, True, [True] * 4) + _records(QWEN, False, [True] * 4)
    bench = aggregate(records, models=[GPT, QWEN])
    _, rows = side_by_side(bench)  # type: ignore[misc]
    table = {(r[0], r[1]): r[2:] for r in rows}
    assert table[("template", "Avg. Success Rate, Overall")] == ["1.00", "-"]
    assert table[("no template", "Avg. Success Rate, Overall")] == ["-", "1.00"]


def test_index_shows_the_models_side_by_side_escaped(tmp_path: Path) -> None:
    odd = "vllm/<b>odd</b>"
    records = _records(GPT, True, [True, False, True, True]) + _records(odd, True, [True] * 4)
    bench = aggregate(records, models=[odd, GPT])
    markdown = render_markdown(bench, "lan2cb benchmark: 2 models")
    html = write_index(tmp_path, [], "two <models>", markdown.split("## Runs")[0]).read_text()
    assert (
        "<th>Setting</th><th>Measure</th><th>vllm/&lt;b&gt;odd&lt;/b&gt;</th><th>openai/gpt-4.1</th>"
        in html
    )
    assert "<td>template</td><td>Avg. Success Rate, Overall</td><td>1.00</td><td>0.75</td>" in html
    assert "<b>odd</b>" not in html and "two &lt;models&gt;" in html
    assert "http://" not in html.replace("http://www.w3.org", "") and "<script" not in html


SINGLE = """\
# one

| Mission Category | Model | W/ Template | Faithful | Code | Avg. Success Rate | Avg. Input Tokens (10^3) | Avg. Output Tokens (10^3) | Avg. Calls | Avg. Cost ($) | Avg. Tokens / Err (10^3) | Runs |
|---|---|---|---|---|---|---|---|---|---|---|---|
| Category A | openai/gpt-4.1 | yes | no | tree | 0.50 | 2.05 | 0.50 | 4 | 0.010 | 1.00 | 2 |
| Category A | openai/gpt-4.1 | no | no | tree | 1.00 | 2.05 | 0.50 | 4 | 0.010 | 1.00 | 2 |
| Category B | openai/gpt-4.1 | yes | no | tree | 1.00 | 2.20 | 0.50 | 4 | 0.010 | - | 1 |
| Category B | openai/gpt-4.1 | no | no | tree | 1.00 | 2.20 | 0.50 | 4 | 0.010 | - | 1 |
| Category C | openai/gpt-4.1 | yes | no | tree | 1.00 | 2.30 | 0.50 | 4 | 0.010 | 0.50 | 1 |
| Category C | openai/gpt-4.1 | no | no | tree | 0.00 | 2.30 | 0.50 | 4 | 0.010 | 0.50 | 1 |
| Overall | openai/gpt-4.1 | yes | no | tree | 0.75 | 2.15 | 0.50 | 4 | 0.010 | 1.00 | 4 |
| Overall | openai/gpt-4.1 | no | no | tree | 0.75 | 2.15 | 0.50 | 4 | 0.010 | 1.00 | 4 |

Tokens per error are output tokens per error (thousands); '-' means no run made an error.

## Runs
"""


def test_a_single_model_reads_as_before() -> None:
    """The Table I of one model (written by the table code before several models existed)."""
    records = _records(GPT, False, [True, True, True, False]) + _records(
        GPT, True, [True, False, True, True]
    )
    markdown = render_markdown(aggregate(records), "one")
    assert markdown.startswith(SINGLE), markdown
    assert "side by side" not in markdown
    reference = render_markdown(aggregate(_records(None, True, [True] * 4)), "ref")
    assert "| Overall | reference | yes |" in reference and "side by side" not in reference


# -- a real bench of two models (scripted: no LLM) --------------------------------------------


def test_a_bench_of_two_scripted_models(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Two copies of one mission's reference responses, benchmarked as two models through
    ``lan2cb bench --models``: one table, one row group per model, side by side in index.html."""
    from typer.testing import CliRunner

    from lan2cb.cli import app

    mission = MISSIONS / "B03_star_hold"
    for name in ("second", "first"):
        (tmp_path / name).mkdir()
        shutil.copy(mission / "reference.yaml", tmp_path / name / "reference.yaml")
    (tmp_path / "models.yaml").write_text(
        "models:\n  - model: scripted/second/reference.yaml\n"
        "  - model: scripted/first/reference.yaml\n",
        encoding="utf-8",
    )
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(app, ["bench", str(MISSIONS), "--only", "B03", "--template", "on",
                                      "--models", "models.yaml", "--jobs", "2", "--out", "out"])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "with 2 models (scripted/second/reference.yaml, scripted/first/reference.yaml)" in (
        " ".join(result.output.split())
    )
    markdown = (tmp_path / "out" / "bench.md").read_text()
    second, first = "scripted/second/reference.yaml", "scripted/first/reference.yaml"
    assert f"| Setting | Measure | {second} | {first} |" in markdown
    rows = _table_rows(markdown)
    assert [(r[0], r[1]) for r in rows] == [
        ("Category B", second), ("Overall", second), ("Category B", first), ("Overall", first)
    ]  # fmt: skip
    html = (tmp_path / "out" / "index.html").read_text()
    assert f"<th>{second}</th><th>{first}</th>" in html
    refused = CliRunner().invoke(app, ["bench", "--models", "models.yaml", "--model", "x/y"])
    assert refused.exit_code == 2 and "drop --model" in refused.output
