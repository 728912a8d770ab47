"""Behavior packs (issue 12): naming and loading packs, mission ``packs:``, ``--pack`` on run and
bench, what a run folder records, and replays that refuse a missing or changed pack."""

from __future__ import annotations

import importlib
import json
import shutil
import textwrap
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from lan2cb.behaviors.packs import (
    PackError,
    absolute_spec,
    check_recorded,
    load_pack,
    mission_packs,
    resolve_packs,
)
from lan2cb.cli import app
from lan2cb.mission import load_mission

ROOT = Path(__file__).resolve().parents[1]
A02 = ROOT / "data" / "missions" / "A02_charging_pads_return"
runner = CliRunner()

PACK = textwrap.dedent(
    '''
    """Tiny test pack: offsets.

    Helpers the tests call.
    """

    __version__ = "0.3"
    __all__ = ["shifted"]


    def shifted(point, dx):
        """The point moved along x.

        Args:
            point: (x, y).
            dx: metres.

        Returns:
            The moved point.

        Example:
            p = lib.offsets.shifted((1, 2), 0.5)
        """
        return (point[0] + dx, point[1])
    '''
)


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def test_pack_from_a_file(tmp_path: Path) -> None:
    pack = load_pack(str(write(tmp_path / "offsets.py", PACK)))
    assert (pack.name, pack.version, pack.package, pack.source) == ("offsets", "0.3", False, "path")
    assert pack.title == "Tiny test pack: offsets"
    assert [n for n, _ in pack.members()] == ["shifted"]
    assert pack.module.shifted((1, 2), 0.5) == (1.5, 2)
    assert len(pack.sha256) == 64 and pack.origin == str((tmp_path / "offsets.py").resolve())
    assert load_pack(str(tmp_path / "offsets.py")) == pack  # imported once


def test_pack_from_a_package_with_a_relative_import(tmp_path: Path) -> None:
    write(
        tmp_path / "shapes" / "__init__.py",
        '"""Shapes."""\nfrom .core import square\n__all__ = ["square"]\n',
    )
    write(
        tmp_path / "shapes" / "core.py",
        "def square(s):\n    return [(0, 0), (s, 0), (s, s), (0, s)]\n",
    )
    pack = load_pack(str(tmp_path / "shapes"))
    assert pack.name == "shapes" and pack.package
    assert pack.module.square(2)[2] == (2, 2)
    before = pack.sha256
    write(tmp_path / "shapes" / "core.py", "def square(s):\n    return []\n")
    from lan2cb.behaviors.packs import source_digest

    assert source_digest(Path(pack.origin), True) != before  # a submodule counts


def test_pack_name_declared_and_reserved_names(tmp_path: Path) -> None:
    pack = load_pack(str(write(tmp_path / "my_lab_v2.py", 'PACK_NAME = "lab"\n' + PACK)))
    assert pack.name == "lab"
    with pytest.raises(PackError) as err:
        load_pack(str(write(tmp_path / "goals.py", PACK)))
    assert "pack name 'goals' is one of lib's own parts" in str(err.value)
    assert "packs cannot replace built-in members" in str(err.value)
    with pytest.raises(PackError, match="must be an identifier"):
        load_pack(str(write(tmp_path / "bad-name.py", PACK)))
    with pytest.raises(PackError, match="'math' is one of lib's own parts"):
        load_pack(str(write(tmp_path / "m.py", 'PACK_NAME = "math"\n')))


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            "import no_such_module_here\n",
            "ModuleNotFoundError: No module named 'no_such_module_here' (line 1)",
        ),
        ("x = 1\ny = undefined_name\n", "NameError: name 'undefined_name' is not defined (line 2)"),
        ("def f(:\n", "SyntaxError"),
    ],
)
def test_pack_that_fails_to_import_is_one_line(tmp_path: Path, text: str, expected: str) -> None:
    path = write(tmp_path / "broken.py", text)
    with pytest.raises(PackError) as err:
        load_pack(str(path))
    message = str(err.value)
    assert f"pack 'broken' ({path.resolve()}): importing it failed: " in message
    assert expected in message and "\n" not in message


def test_missing_pack_and_module_names(tmp_path: Path) -> None:
    with pytest.raises(PackError, match="does not exist"):
        load_pack(str(tmp_path / "nothing.py"))
    with pytest.raises(PackError, match="no module named 'no_such_pack_module'"):
        load_pack("no_such_pack_module")
    with pytest.raises(PackError, match="--pack: pack name 'goals' is one of lib's own parts"):
        load_pack("lan2cb.behaviors.goals")  # a module name: its last component names it
    assert load_pack("json").name == "json"


def test_two_packs_with_one_name_are_refused(tmp_path: Path) -> None:
    a = write(tmp_path / "a" / "offsets.py", PACK)
    b = write(tmp_path / "b" / "offsets.py", PACK)
    with pytest.raises(PackError, match="two packs are named 'offsets'"):
        resolve_packs([(str(a), None, "--pack"), (str(b), None, "--pack")], entry_points=False)
    same = resolve_packs([(str(a), None, "x"), (str(a), None, "y")], entry_points=False)
    assert len(same) == 1


def fake_distribution(root: Path, module: str = "mylab_offsets", name: str = "offsets") -> None:
    info = root / "mylab_offsets-0.7.dist-info"
    write(info / "METADATA", "Metadata-Version: 2.1\nName: mylab-offsets\nVersion: 0.7\n")
    write(info / "entry_points.txt", f"[lan2cb.packs]\n{name} = {module}\n")
    write(root / f"{module}.py", PACK)


def test_pack_from_an_entry_point(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    fake_distribution(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    packs = resolve_packs()
    found = [p for p in packs if p.name == "offsets"]
    assert found and found[0].source == "entry point mylab-offsets" and found[0].version == "0.7"
    assert resolve_packs(entry_points=False) == []


def test_mission_packs_are_relative_to_the_mission_folder(tmp_path: Path) -> None:
    folder = tmp_path / "mission"
    shutil.copytree(A02, folder)
    write(folder / "packs" / "offsets.py", PACK)
    data = yaml.safe_load((folder / "mission.yaml").read_text(encoding="utf-8"))
    data["packs"] = ["packs/offsets.py"]
    write(folder / "mission.yaml", yaml.safe_dump(data, sort_keys=False))
    mission = load_mission(folder)
    assert mission.packs == [str((folder / "packs" / "offsets.py").resolve())]
    loaded = mission_packs(mission.id, mission.packs, entry_points=False)
    assert [p.name for p in loaded] == ["offsets"]
    assert absolute_spec("json", folder) == "json"


def test_run_with_a_pack_records_it_and_replay_checks_it(tmp_path: Path) -> None:
    pack = write(tmp_path / "offsets.py", PACK)
    out = tmp_path / "run"
    result = runner.invoke(
        app, ["run", str(A02), "--pack", str(pack), "--out", str(out), "--no-gif"]
    )
    assert result.exit_code == 0, result.output
    record = json.loads((out / "result.json").read_text(encoding="utf-8"))
    assert [p["name"] for p in record["packs"]] == ["offsets"]
    assert record["packs"][0]["sha256"] == load_pack(str(pack)).sha256
    config = json.loads((out / "session.jsonl").read_text(encoding="utf-8").splitlines()[0])
    assert config["event"] == "config" and config["packs"][0]["origin"] == str(pack.resolve())
    assert yaml.safe_load((out / "mission.yaml").read_text(encoding="utf-8"))["packs"] == [
        str(pack.resolve())
    ]
    again = runner.invoke(app, ["replay", str(out)])
    assert again.exit_code == 0, again.output

    pack.write_text(PACK + "\n# changed\n", encoding="utf-8")
    changed = runner.invoke(app, ["replay", str(out)])
    assert changed.exit_code == 2
    assert "pack 'offsets'" in changed.stderr and "changed since the run" in changed.stderr
    pack.unlink()
    missing = runner.invoke(app, ["replay", str(out)])
    assert missing.exit_code == 2
    assert "the run used behavior packs that cannot be replayed" in missing.stderr
    assert f"pack 'offsets' ({pack.resolve()}" in missing.stderr and "is missing" in missing.stderr
    assert "Traceback" not in missing.output


def test_check_recorded_lists_every_problem(tmp_path: Path) -> None:
    a = load_pack(str(write(tmp_path / "offsets.py", PACK))).to_data()
    gone = {**a, "name": "gone", "origin": str(tmp_path / "gone.py")}
    check_recorded([a], "RUN")
    with pytest.raises(PackError) as err:
        check_recorded([a, gone, {**a, "sha256": "0" * 64}], "RUN")
    text = str(err.value)
    assert text.startswith("RUN: the run used behavior packs") and "'gone'" in text
    assert "changed since the run" in text


def test_bad_pack_option_is_one_line(tmp_path: Path) -> None:
    result = runner.invoke(app, ["run", str(A02), "--pack", str(tmp_path / "none.py")])
    assert result.exit_code == 2
    assert (
        result.stderr.strip() == f"error: --pack: {(tmp_path / 'none.py').resolve()} does not exist"
    )
    reserved = write(tmp_path / "commands.py", PACK)
    bench = runner.invoke(
        app, ["bench", "--pack", str(reserved), "--only", "A02", "--out", str(tmp_path / "b")]
    )
    assert bench.exit_code == 2 and "is one of lib's own parts" in bench.stderr
    assert not (tmp_path / "b").exists()


def test_example_pack_mission_succeeds_on_its_reference(tmp_path: Path) -> None:
    """examples/packs/spiral_search: units call lib.patterns.spiral; the oracle judges the run."""
    mission = ROOT / "examples" / "packs" / "spiral_search"
    out = tmp_path / "run"
    result = runner.invoke(app, ["run", str(mission), "--out", str(out), "--no-gif"])
    assert result.exit_code == 0, result.output
    record = json.loads((out / "result.json").read_text(encoding="utf-8"))
    assert record["success"] is True and record["faults"] == 0, record
    assert [p["name"] for p in record["packs"]] == ["patterns"]
    units = "".join(p.read_text(encoding="utf-8") for p in (out / "plan").glob("*.py"))
    assert "lib.patterns.spiral(" in units
    prompts = (out / "session.jsonl").read_text(encoding="utf-8")
    assert "## lib.patterns: Coverage and drawing patterns" in prompts  # the model saw the pack


def test_validate_a_mission_loads_its_packs(tmp_path: Path) -> None:
    example = ROOT / "examples" / "packs" / "spiral_search"
    ok = runner.invoke(app, ["validate", str(example)])
    assert ok.exit_code == 0 and ok.output.strip().endswith(", packs patterns"), ok.output
    moved = tmp_path / "spiral_search"
    shutil.copytree(example, moved)  # without ../patterns.py next to it
    bad = runner.invoke(app, ["validate", str(moved)])
    assert bad.exit_code == 2
    assert bad.stderr.strip() == (
        f"error: {moved / 'mission.yaml'}: packs[0]: {(tmp_path / 'patterns.py').resolve()} does not exist"
    )
    run = runner.invoke(app, ["run", str(moved), "--out", str(tmp_path / "r")])
    assert run.exit_code == 2 and "packs[0]" in run.stderr and "does not exist" in run.stderr
    assert not (tmp_path / "r").exists()
