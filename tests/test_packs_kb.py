"""Behavior packs in the knowledge base, the docstring check, ``lan2cb validate PACK`` and
``lan2cb kb`` (issue 12)."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from lan2cb.behaviors import goals
from lan2cb.behaviors.doccheck import docstring_problems, pack_problems
from lan2cb.behaviors.knowledge import (
    SUBLIBRARIES,
    knowledge_base,
    knowledge_base_compact,
    public_members,
    render_compact,
    render_member,
)
from lan2cb.behaviors.packs import load_pack
from lan2cb.cli import app
from lan2cb.errors import ValidationError
from lan2cb.validate import validate_path

PATTERNS = '''"""Search patterns: spirals and sweeps.

Every function returns (x, y) points in metres; drive them with ``lib.commands.follow_path``.
"""

from __future__ import annotations

__version__ = "0.1"


def spiral(center: tuple[float, float], turns: int, spacing: float = 0.5) -> list:
    """Points on an Archimedean spiral around center.

    Args:
        center: centre of the spiral, (x, y) in metres.
        turns: number of turns.
        spacing: distance between turns, metres.

    Returns:
        The points, from the centre outward.

    Example:
        path = spiral(state.region(0).centroid, turns=3)
    """
    return [center] * turns


class Lawnmower:
    """Back-and-forth strips.

    Args:
        width: strip spacing, metres.

    Example:
        mower = Lawnmower(0.5)
    """

    def __init__(self, width: float) -> None:
        self.width = width

    def strips(self, n: int) -> list:
        """n strips.

        Args:
            n: how many.

        Returns:
            The strips.

        Example:
            rows = mower.strips(4)
        """
        return [self.width] * n
'''

SLOPPY = '''"""Sloppy patterns."""


def zigzag(a, b):
    """A zigzag.

    Args:
        a: first.
        c: not a parameter.
    """


def undocumented():
    return 1
'''

runner = CliRunner()


def write(folder: Path, name: str, text: str) -> Path:
    """Write a pack file into ``folder`` and return its path."""
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture
def patterns(tmp_path: Path) -> Path:
    return write(tmp_path, "patterns.py", PATTERNS)


def test_no_packs_renders_as_before() -> None:
    assert knowledge_base() == knowledge_base(())
    assert knowledge_base_compact() == knowledge_base_compact([])
    assert knowledge_base_compact().startswith(
        "# Meta behavior library (lib): lib.goals, lib.alloc, lib.motion, lib.commands. "
    )


def test_pack_section_in_both_renderings(patterns: Path) -> None:
    pack = load_pack(str(patterns))
    compact = knowledge_base_compact([pack])
    full = knowledge_base([pack])
    assert compact.splitlines()[0].startswith(
        "# Meta behavior library (lib): lib.goals, lib.alloc, lib.motion, lib.commands, lib.patterns."
    )
    assert "lib.patterns.*" in full.splitlines()[1]
    for text in (compact, full):
        section = text[text.index("\n## lib.patterns: Search patterns: spirals and sweeps\n") :]
        assert section.index("## lib.patterns") < section.index("afety shield")
        assert text.index("## lib.commands") < text.index("## lib.patterns")
        assert "(pack patterns 0.1)\n" in section
        assert str(patterns.parent) not in text  # byte-stable across machines
    assert "Every function returns (x, y) points in metres; drive them with lib.commands" in compact
    assert "Search patterns: spirals and sweeps.\n" not in full  # the title is the heading
    assert (
        "lib.patterns.spiral(center, turns, spacing=0.5) -> list\n"
        "  Points on an Archimedean spiral around center.\n"
        "  args: center: centre of the spiral.; turns: number of turns.; spacing: distance between "
        "turns.\n"
        "  returns: The points, from the centre outward.\n"
        "  e.g. path = spiral(state.region(0).centroid, turns=3)\n"
    ) in compact
    assert "  Lawnmower.strips(n) -> list\n  n strips.\n  args: n: how many." in compact
    assert render_member("lib.patterns", "spiral", pack.module.spiral) in full
    assert "  Lawnmower.strips(n: int) -> list\n" in full


def test_pack_format_is_the_built_in_format(patterns: Path) -> None:
    """A pack member renders with the same kinds of lines, in the same order, as a built-in one."""

    def shape(text: str) -> list[str]:
        kinds = []
        for line in text.splitlines():
            if line.startswith("lib."):
                kinds.append("signature")
            elif line.startswith(("  args: ", "  returns: ", "  e.g. ")):
                kinds.append(line.split()[0])
            else:
                assert line.startswith("  ") and not line.startswith("   ")
                kinds.append("description")
        return kinds

    pack = load_pack(str(patterns))
    built_in = render_compact("lib.goals", "circle_formation", goals.circle_formation)
    ours = render_compact("lib.patterns", "spiral", pack.module.spiral)
    assert (
        shape(ours) == shape(built_in) == ["signature", "description", "args:", "returns:", "e.g."]
    )
    assert built_in.splitlines()[0] in knowledge_base_compact([pack])
    assert ours.splitlines()[0] in knowledge_base_compact([pack])


def test_every_built_in_member_passes_the_doc_check() -> None:
    problems = []
    for modname, _title in SUBLIBRARIES:
        module = importlib.import_module(f"lan2cb.behaviors.{modname}")
        problems += docstring_problems(modname, public_members(module), module.__file__ or "")
    assert problems == []


def test_doc_check_names_every_missing_field(tmp_path: Path) -> None:
    pack = load_pack(str(write(tmp_path, "sloppy.py", SLOPPY)))
    found = {(p.path, p.reason) for p in pack_problems(pack)}
    assert found == {
        ("sloppy.zigzag", "docstring does not document parameter 'b'"),
        ("sloppy.zigzag", "docstring's Args: names 'c', which is not a parameter"),
        ("sloppy.zigzag", "docstring has no Returns: section (or annotate it -> None)"),
        ("sloppy.zigzag", "docstring has no Example: section"),
        ("sloppy.undocumented", "has no docstring"),
    }
    assert {p.file for p in pack_problems(pack)} == {pack.origin}


def test_doc_check_of_a_class_and_its_methods(patterns: Path) -> None:
    pack = load_pack(str(patterns))
    assert pack_problems(pack) == []
    text = PATTERNS.replace("        Example:\n            rows = mower.strips(4)\n", "")
    other = load_pack(str(write(patterns.parent, "other.py", text)))
    assert [(p.path, p.reason) for p in pack_problems(other)] == [
        ("other.Lawnmower.strips", "docstring has no Example: section")
    ]


def test_validate_pack_ok(patterns: Path) -> None:
    assert validate_path(patterns) == (
        f"ok: {patterns}: pack 'patterns' with 2 members "
        "(lib.patterns.Lawnmower, lib.patterns.spiral)"
    )
    result = runner.invoke(app, ["validate", str(patterns)])
    assert result.exit_code == 0, result.output
    assert "pack 'patterns' with 2 members" in result.output


def test_validate_package_folder(tmp_path: Path) -> None:
    folder = tmp_path / "sweeps"
    folder.mkdir()
    write(folder, "__init__.py", PATTERNS)
    assert validate_path(folder).startswith(f"ok: {folder}: pack 'sweeps' with 2 members")


def test_validate_pack_problems_one_line_each(tmp_path: Path) -> None:
    path = write(tmp_path, "sloppy.py", SLOPPY)
    with pytest.raises(ValidationError) as err:
        validate_path(path)
    assert len(err.value.problems) == 5
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 5 and "Traceback" not in result.output
    assert f"error: {path.resolve()}: sloppy.zigzag: docstring has no Example: section" in lines


def test_validate_pack_import_error_is_one_line(tmp_path: Path) -> None:
    path = write(tmp_path, "broken.py", '"""Broken."""\nimport no_such_module_xyz\n')
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2
    assert len(result.output.strip().splitlines()) == 1
    assert "ModuleNotFoundError" in result.output


def test_a_unit_named_file_stays_a_code_unit(tmp_path: Path) -> None:
    path = write(tmp_path, "node1_execute.py", "import os\n")
    with pytest.raises(ValidationError) as err:
        validate_path(path)
    assert "pack" not in str(err.value)


def test_a_pack_named_goals_is_refused(tmp_path: Path) -> None:
    path = write(tmp_path, "goals.py", PATTERNS)
    for args in (["validate", str(path)], ["kb", "--pack", str(path), "--no-installed"]):
        result = runner.invoke(app, args)
        assert result.exit_code == 2
        assert len(result.output.strip().splitlines()) == 1
        assert "lib's own parts" in result.output


def test_kb_shows_a_pack(patterns: Path) -> None:
    result = runner.invoke(app, ["kb", "--pack", str(patterns), "--no-installed"])
    assert result.exit_code == 0, result.output
    assert result.output == knowledge_base_compact([load_pack(str(patterns))])
    assert "lib.patterns.spiral(center, turns, spacing=0.5)" in result.output
    full = runner.invoke(app, ["kb", "--full", "--pack", str(patterns), "--no-installed"])
    assert "lib.patterns.spiral(center: tuple[float, float], turns: int" in full.output


def test_kb_without_packs_is_the_compact_knowledge_base() -> None:
    result = runner.invoke(app, ["kb", "--no-installed"])
    assert result.exit_code == 0
    assert result.output == knowledge_base_compact()


def test_kb_missing_pack_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, ["kb", "--pack", "missing.py"])
    assert result.exit_code == 2
    assert result.output.strip().splitlines() == [
        f"error: --pack: {(tmp_path / 'missing.py').resolve()} does not exist"
    ]


@pytest.fixture
def installed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A fake installed distribution ``mylab-patterns`` declaring the pack ``patterns``."""
    site = tmp_path / "site"
    dist = site / "mylab_patterns-0.1.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: mylab-patterns\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[lan2cb.packs]\npatterns = mylab_patterns\n")
    write(site, "mylab_patterns.py", PATTERNS)
    monkeypatch.syspath_prepend(str(site))
    importlib.invalidate_caches()
    yield site
    sys.modules.pop("mylab_patterns", None)


def test_kb_shows_installed_packs(installed: Path) -> None:
    result = runner.invoke(app, ["kb"])
    assert result.exit_code == 0, result.output
    assert "## lib.patterns: Search patterns: spirals and sweeps" in result.output
    assert "(pack patterns 0.1, installed from mylab-patterns)" in result.output
    assert "lib.patterns.spiral(" in result.output
    alone = runner.invoke(app, ["kb", "--no-installed"])
    assert alone.exit_code == 0
    assert "lib.patterns" not in alone.output
