"""Every YAML input file loads bounded (:mod:`lan2cb.yamltext`): huge integers, deep nesting,
long keys, aliases, dates, bad bytes, folders and empty files give one line naming the file and
the field or line, exit 2, never a traceback; dates stay strings."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from typer.testing import CliRunner

from lan2cb import yamltext
from lan2cb.cli import app
from lan2cb.errors import ValidationError
from lan2cb.llm.pricing import load_prices
from lan2cb.llm.scripted import load_script
from lan2cb.mission import load_mission
from lan2cb.yamltext import YamlLimitError, parse_yaml, read_yaml

ROOT = Path(__file__).resolve().parent.parent
MISSIONS = ROOT / "data" / "missions"
A01 = MISSIONS / "A01_visit_gather_enclose"
LOADERS = yamltext._LOADERS
"""libyaml's (where PyYAML has it) and the pure-Python one: both are checked."""
runner = CliRunner()

BIG = "9" * 5000
WORLD = (
    "world: {arena: {xmin: 0, xmax: 10, ymin: 0, ymax: 8}, robots: [{id: 0, position: [1, 1]}]}\n"
)
HEAD = "id: M1\ndescription: go\n"


def _deep_block_mappings(levels: int) -> str:
    return "".join(" " * (i + 1) + "k:\n" for i in range(levels))


BAD_TEXT: dict[str, tuple[str | bytes, str]] = {
    # name: (text of a mission.yaml, what the one line says)
    "huge_int": (HEAD + f"limits: {{max_llm_calls: {BIG}}}\n" + WORLD, "limits.max_llm_calls: "),
    "deep_flow": (HEAD + "world: " + "[" * 10_000 + "]" * 10_000 + "\n", "levels deep"),
    "deep_block_lists": (HEAD + "world:\n" + "- " * 10_000 + "x\n", "levels deep"),
    "deep_block_maps": (HEAD + "world:\n" + _deep_block_mappings(2_000), "levels deep"),
    "long_key": (HEAD + "k" * 300_000 + ": 1\n" + WORLD, "a key of more than 1024 characters"),
    "long_explicit_key": (HEAD + "? " + "k" * 300_000 + "\n: 1\n" + WORLD, "a key of 300000"),
    "bad_utf8": (HEAD.encode() + b"notes: \xff\xfe\n" + WORLD.encode(), "not UTF-8 text"),
    "empty": ("", "the file is empty"),
    "nul": (HEAD + "notes: a\x00b\n" + WORLD, "character #x0000"),
    "laughs": (
        HEAD
        + "a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1]\n"
        + "".join(
            f"{c}: &{c} [{', '.join([f'*{p}'] * 9)}]\n"
            for p, c in zip("abcdefg", "bcdefgh", strict=True)
        )
        + WORLD,
        "aliases copy in more than 1,000,000 nodes",
    ),
    "recursive_alias": (HEAD + "notes: &n [*n]\n" + WORLD, "alias *n is inside the node it names"),
    "date_for_a_number": (HEAD + "limits: {max_time: 2026-02-30}\n" + WORLD, "'2026-02-30'"),
}


def _write(path: Path, text: str | bytes) -> Path:
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def _one_error_line(result: Any, file: Path, says: str) -> str:
    """The run ended with exit 2 and exactly one ``error:`` line naming ``file``."""
    assert "Traceback" not in result.output
    assert result.exit_code == 2, result.output[-2000:]
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    (line,) = lines
    assert line.startswith(f"error: {file}: "), line[:300]
    assert says in line, line[:300]
    assert len(line) < 400
    return line


# ---------------------------------------------------------------- the command line


@pytest.mark.parametrize("case", sorted(BAD_TEXT))
def test_validate_and_run_give_one_line_for_a_bad_mission_file(tmp_path: Path, case: str) -> None:
    text, says = BAD_TEXT[case]
    folder = tmp_path / "M1"
    folder.mkdir()
    file = _write(folder / "mission.yaml", text)
    _one_error_line(runner.invoke(app, ["validate", str(file)]), file, says)
    out = tmp_path / "out"
    for arg in (file, folder):
        result = runner.invoke(app, ["run", str(arg), "--no-gif", "--out", str(out)])
        _one_error_line(result, file, says)
    assert not out.exists()


@pytest.mark.parametrize("case", sorted(BAD_TEXT))
def test_world_files_give_one_line(tmp_path: Path, case: str) -> None:
    """The same text as a world file: given to ``validate``, named by a mission's ``world:`` and
    given with ``--world`` to a plain-text mission."""
    text, says = BAD_TEXT[case]
    if case == "huge_int":
        text, says = f"arena: {{xmin: 0, xmax: {BIG}}}\nrobots: []\n", "arena.xmax: integer"
    if case == "date_for_a_number":
        text, says = WORLD.replace("[1, 1]", "[2026-02-30, 1]")[7:], "'2026-02-30'"
    world = _write(tmp_path / "w.yaml", text)
    _one_error_line(runner.invoke(app, ["validate", str(world)]), world, says)
    mission = _write(tmp_path / "mission.yaml", HEAD + "world: w.yaml\n")
    _one_error_line(runner.invoke(app, ["validate", str(mission)]), world, says)
    plain = _write(tmp_path / "m.txt", "go")
    result = runner.invoke(app, ["run", str(plain), "--world", str(world), "--out", str(tmp_path)])
    _one_error_line(result, world, says)


def test_a_folder_as_the_world_file(tmp_path: Path) -> None:
    (tmp_path / "w.yaml").mkdir()
    mission = _write(tmp_path / "mission.yaml", HEAD + "world: w.yaml\n")
    _one_error_line(
        runner.invoke(app, ["validate", str(mission)]), tmp_path / "w.yaml", "is a folder"
    )
    result = runner.invoke(app, ["run", str(mission), "--out", str(tmp_path / "out")])
    _one_error_line(result, tmp_path / "w.yaml", "is a folder")


@pytest.mark.parametrize("case", ["huge_int", "deep_flow", "deep_block_lists", "empty", "bad_utf8"])
def test_a_bad_reference_yaml_gives_one_line(
    tmp_path: Path, case: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    for name in ("OPENAI_API_KEY", "LAN2CB_MODEL"):
        monkeypatch.delenv(name, raising=False)
    text, says = BAD_TEXT[case]
    if case == "huge_int":
        text, says = f"responses: [{{stage: tree, text: x}}, {BIG}]\n", "responses[1]: integer"
    folder = tmp_path / "A01"
    shutil.copytree(A01, folder)
    reference = _write(folder / "reference.yaml", text)
    out = tmp_path / "out"
    result = runner.invoke(app, ["run", str(folder), "--no-gif", "--out", str(out)])
    _one_error_line(result, reference, says)
    model = f"scripted/{reference}"
    result = runner.invoke(app, ["run", str(A01), "--model", model, "--no-gif", "--out", str(out)])
    _one_error_line(result, reference, says)


def test_a_date_in_a_text_field_stays_text(tmp_path: Path) -> None:
    file = _write(tmp_path / "mission.yaml", "id: 2026-02-30\ndescription: 2026-02-03\n" + WORLD)
    result = runner.invoke(app, ["validate", str(file)])
    assert result.exit_code == 0, result.output
    assert "mission '2026-02-30'" in result.stdout
    mission = load_mission(file)
    assert (mission.id, mission.description) == ("2026-02-30", "2026-02-03")


# ---------------------------------------------------------------- the loader


@pytest.mark.parametrize("loader", LOADERS, ids=lambda c: c.__name__)
def test_dates_stay_strings(loader: type) -> None:
    text = "a: 2026-02-30\nb: 2026-02-03\nc: 2001-12-14 21:59:43.10 -5\nd: !!timestamp 2001-12-14\n"
    assert yamltext._load(text, loader) == {
        "a": "2026-02-30",
        "b": "2026-02-03",
        "c": "2001-12-14 21:59:43.10 -5",
        "d": "2001-12-14",
    }


LIMITS: dict[str, tuple[str, str]] = {
    "huge_int": (f"a: {{b: [1, {BIG}]}}\n", "a.b[1]"),
    "19_digits": ("a: 1234567890123456789\n", "a"),
    "negative": ("a: -1234567890123456789\n", "a"),
    "explicit_int": (f"a: !!int '{BIG}'\n", "a"),
    "hex_past_18_digits": ("a: 0xffffffffffffffff\n", "line 1, column 4"),
    "base_60": ("a: " + ":".join(["59"] * 20) + "\n", "a"),
    "int_key": (f"{BIG}: 1\n", "line 1, column 1"),
    "deep_flow": ("[" * 10_000 + "]" * 10_000, "[0][0]"),
    "deep_block": ("- " * 10_000 + "x\n", "[0][0]"),
    "deep_101": ("[" * 101 + "]" * 101, "[0]"),
    "deep_through_aliases": (
        "a: &a " + "[" * 60 + "]" * 60 + "\nb: " + "[" * 50 + "*a" + "]" * 50 + "\n",
        "b[0]",
    ),
    "long_key": ("? " + "k" * 2000 + "\n: 1\n", "line 1, column 3"),
    "long_flow_key": ('{"' + "k" * 2000 + '": 1}\n', "line 1, column 2"),
    "recursive_alias": ("a: &a {b: *a}\n", "a.b"),
    "laughs": (BAD_TEXT["laughs"][0], "g[0]"),
}


@pytest.mark.parametrize("case", sorted(LIMITS))
def test_limits_are_yaml_errors_with_a_place(case: str) -> None:
    text, where = LIMITS[case]
    with pytest.raises(YamlLimitError) as info:
        parse_yaml(text)
    problem = str(yamltext.yaml_problem(info.value, text, "f.yaml"))
    assert problem.startswith(f"f.yaml: {where}"), problem
    assert "\n" not in problem and len(problem) < 300
    with pytest.raises(YamlLimitError):
        yamltext._load(text, yamltext._PyLoader)
    for loader in LOADERS:  # libyaml may refuse 1,000 levels of "[" itself, never recursing
        with pytest.raises(yaml.YAMLError):
            yamltext._load(text, loader)


@pytest.mark.parametrize("loader", LOADERS, ids=lambda c: c.__name__)
def test_values_at_the_limits_load(loader: type) -> None:
    text = (
        f"a: {'9' * 18}\nb: -{'9' * 18}\nc: 0x{'f' * 14}\nd: {'[' * 99}{']' * 99}\n"
        f"e: &e {{x: 1}}\nf: {{<<: *e, y: [*e, *e]}}\n{'k' * 1024}: 1\ng: 1.0e+400\n"
    )
    data = yamltext._load(text, loader)
    assert data["a"] == 10**18 - 1 and data["b"] == 1 - 10**18 and data["c"] == 16**14 - 1
    assert data["f"] == {"x": 1, "y": [{"x": 1}, {"x": 1}]} and data["k" * 1024] == 1
    assert data["g"] == float("inf")
    depth, node = 0, data["d"]
    while isinstance(node, list):
        depth, node = depth + 1, node[0] if node else None
    assert depth == 99  # under the top-level mapping: 100 levels in all


@pytest.mark.parametrize("loader", LOADERS, ids=lambda c: c.__name__)
@pytest.mark.parametrize("text", ["a: !!int abc\n", "a: !!bool maybe\n", "a: !!float x\n"])
def test_malformed_explicit_tags_are_yaml_errors(loader: type, text: str) -> None:
    with pytest.raises(yaml.YAMLError) as info:
        yamltext._load(text, loader)
    assert str(yamltext.yaml_problem(info.value, text)).startswith("line 1, column 4: not valid")


def test_the_loader_reads_the_data_set_as_safe_load_does() -> None:
    files = sorted(MISSIONS.glob("*/*.yaml"))
    assert len(files) > 40
    for file in files:
        text = file.read_text(encoding="utf-8")
        assert parse_yaml(text) == yaml.safe_load(text), file
    assert parse_yaml("") is None


def test_text_past_the_size_limit_is_refused(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setattr(yamltext, "MAX_YAML_BYTES", 1000)
    with pytest.raises(YamlLimitError, match="characters of YAML"):
        parse_yaml("a: " + "x" * 1000)
    file = _write(tmp_path / "big.yaml", "a: " + "x" * 1000)
    with pytest.raises(ValidationError, match=r"big\.yaml: larger than"):
        read_yaml(file)


READERS: dict[str, Callable[[Path], Any]] = {
    "read_yaml": read_yaml,
    "mission": load_mission,
    "script": load_script,
    "prices": load_prices,
}


@pytest.mark.parametrize("reader", sorted(READERS))
@pytest.mark.parametrize("case", ["huge_int", "deep_flow", "bad_utf8", "long_explicit_key"])
def test_every_reader_gives_one_problem(tmp_path: Path, reader: str, case: str) -> None:
    text, _ = BAD_TEXT[case]
    file = _write(tmp_path / "f.yaml", text)
    with pytest.raises(ValidationError) as info:
        READERS[reader](file)
    (problem,) = info.value.problems
    assert problem.file == str(file) and "\n" not in str(problem)


def test_unreadable_files_name_what_they_are(tmp_path: Path) -> None:
    with pytest.raises(ValidationError, match=r"x\.yaml: cannot read the script: file not found"):
        load_script(tmp_path / "x.yaml")
    with pytest.raises(ValidationError, match=r": cannot read the price file: is a folder"):
        load_prices(tmp_path)
    assert load_prices(_write(tmp_path / "p.yaml", "\n")).price_for("gpt-4.1") is not None
    with pytest.raises(ValidationError, match=r"e\.yaml: the file is empty"):
        read_yaml(_write(tmp_path / "e.yaml", "  \n"))
    assert read_yaml(_write(tmp_path / "c.yaml", "# a comment\n")) is None
