"""The knowledge base: the behavior library's own signatures and docstrings, rendered as the text the
LLM reads. Generated from the code, so the library and its description cannot drift apart."""

from __future__ import annotations

import importlib
import inspect
import re
from collections.abc import Sequence
from types import ModuleType
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .packs import Pack

SUBLIBRARIES: tuple[tuple[str, str], ...] = (
    ("goals", "Goal generation: where robots should be"),
    ("alloc", "Goal allocation: which robot takes which goal"),
    ("motion", "Motion generation: feasible paths and waypoints"),
    ("commands", "Commands: what execute() returns for each robot"),
)
"""(module name under ``lan2cb.behaviors``, title) of each part shown to the LLM, in order."""


def public_members(module: ModuleType) -> list[tuple[str, object]]:
    """The functions and classes a module offers: its ``__all__``, else its own public definitions."""
    names = getattr(module, "__all__", None)
    if names is None:
        names = [
            n
            for n, obj in vars(module).items()
            if not n.startswith("_")
            and (inspect.isfunction(obj) or inspect.isclass(obj))
            and getattr(obj, "__module__", None) == module.__name__
        ]
    return [(n, getattr(module, n)) for n in sorted(names)]


class _Annotation(str):
    """A string annotation that prints without quotes (``x: float``, not ``x: 'float'``)."""

    def __repr__(self) -> str:
        return str(self)


def _signature(obj: object) -> str:
    try:
        sig = inspect.signature(obj)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return "(...)"

    def plain(ann: object) -> object:
        return _Annotation(ann) if isinstance(ann, str) else ann

    params = [
        p.replace(annotation=plain(p.annotation))
        for p in sig.parameters.values()
        if p.name != "self"
    ]
    return str(sig.replace(parameters=params, return_annotation=plain(sig.return_annotation)))


def _doc(obj: object) -> str:
    return inspect.cleandoc(inspect.getdoc(obj) or "(undocumented)")


def _indent(text: str, prefix: str = "    ") -> str:
    return "\n".join(prefix + line if line else line for line in text.splitlines())


def render_member(prefix: str, name: str, obj: object) -> str:
    """One entry: ``prefix.name(signature)`` and the indented docstring; classes list methods."""
    lines = [f"{prefix}.{name}{_signature(obj)}", _indent(_doc(obj))]
    if inspect.isclass(obj):
        for mname, meth in public_methods(obj):
            lines.append(f"  {name}.{mname}{_signature(meth)}")
            lines.append(_indent(_doc(meth), "      "))
    return "\n".join(lines)


def pack_line(pack: Pack) -> str:
    """Where a pack comes from, for its knowledge-base section: ``(pack patterns 0.1)``, or with
    the distribution it was installed from. No paths: prompts are the same on every machine."""
    version = f" {pack.version}" if pack.version else ""
    dist = (
        pack.source.removeprefix("entry point ") if pack.source.startswith("entry point ") else ""
    )
    return f"(pack {pack.name}{version}" + (f", installed from {dist})" if dist else ")")


def pack_intro(pack: Pack) -> str:
    """A pack's module docstring without its first line (that line is the section's title)."""
    doc = inspect.cleandoc(pack.module.__doc__ or "")
    return "\n".join(doc.splitlines()[1:]).strip()


def _lib_names(packs: Sequence[Pack]) -> list[str]:
    return [f"lib.{m}" for m, _ in SUBLIBRARIES] + [f"lib.{p.name}" for p in packs]


def knowledge_base(packs: Sequence[Pack] = ()) -> str:
    """The meta behavior library as text for the LLM: every public function with its signature and
    docstring, grouped by sub-library, then one section per behavior pack (``lib.<pack>``), and
    what the safety shield does to commands."""
    calls = ", ".join(f"{name}.*" for name in _lib_names(packs))
    parts = [
        "# Meta behavior library (`lib`)",
        f"Generated code calls these as {calls}."
        " Positions are (x, y) tuples in metres, speeds in m/s, angles in radians.",
    ]
    for modname, title in SUBLIBRARIES:
        module = importlib.import_module(f"lan2cb.behaviors.{modname}")
        parts.append(f"\n## lib.{modname}: {title}")
        if module.__doc__:
            parts.append(inspect.cleandoc(module.__doc__))
        for name, obj in public_members(module):
            parts.append("")
            parts.append(render_member(f"lib.{modname}", name, obj))
    for pack in packs:
        parts.append(f"\n## lib.{pack.name}: {pack.title}")
        parts.append(pack_line(pack))
        if intro := pack_intro(pack):
            parts.append(intro)
        for name, obj in pack.members():
            parts.append("")
            parts.append(render_member(f"lib.{pack.name}", name, obj))
    shield = importlib.import_module("lan2cb.behaviors.shield")
    parts.append("\n## The safety shield (not callable: it filters every command)")
    parts.append(inspect.cleandoc(shield.__doc__ or ""))
    return "\n".join(parts) + "\n"


_SECTIONS = ("Args:", "Returns:", "Raises:", "Example:", "Examples:", "Attributes:", "Yields:")


def doc_sections(obj: object) -> dict[str, list[str]]:
    """A Google-style docstring split into its description and sections (lines, dedented)."""
    sections: dict[str, list[str]] = {"": []}
    current = ""
    for line in _doc(obj).splitlines():
        if line.strip() in _SECTIONS and not line.startswith(" "):
            current = line.strip().rstrip(":")
            sections[current] = []
        else:
            sections[current].append(line)
    return sections


def _items(lines: list[str]) -> list[str]:
    """Section lines joined into one string per item (an item starts at the smallest indent)."""
    rows = [ln for ln in lines if ln.strip()]
    if not rows:
        return []
    base = min(len(ln) - len(ln.lstrip()) for ln in rows)
    items: list[str] = []
    for ln in rows:
        if len(ln) - len(ln.lstrip()) == base or not items:
            items.append(ln.strip())
        else:
            items[-1] += " " + ln.strip()
    return items


def _bare_signature(obj: object) -> str:
    """``(a, b=1) -> list[Point]``: parameter names and defaults, no annotations."""
    try:
        sig = inspect.signature(obj)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return "(...)"
    params = [
        p.replace(annotation=inspect.Parameter.empty)
        for p in sig.parameters.values()
        if p.name != "self"
    ]
    ret = sig.return_annotation
    text = str(sig.replace(parameters=params, return_annotation=inspect.Signature.empty))
    if ret is not inspect.Signature.empty and ret is not None and ret != "None":
        text += f" -> {ret if isinstance(ret, str) else inspect.formatannotation(ret)}"
    return text


def render_compact(prefix: str, name: str, obj: object) -> str:
    """One entry in compact form: bare signature, first paragraph, arguments, returns, example."""
    sec = doc_sections(obj)
    with_args = not inspect.isclass(obj) or bool(sec.get("Args"))
    lines = [f"{prefix}.{name}{_bare_signature(obj)}" if with_args else f"{prefix}.{name}"]
    first = "\n".join(sec[""]).strip().split("\n\n")[0]
    description = " ".join(first.split())
    if description:
        lines.append("  " + description)
    for label, key in (("args", "Args"), ("attributes", "Attributes")):
        if sec.get(key):
            lines.append(f"  {label}: " + "; ".join(_items(sec[key])))
    if sec.get("Returns"):
        lines.append("  returns: " + " ".join(_items(sec["Returns"])))
    example = [ln.strip() for ln in sec.get("Example", []) + sec.get("Examples", []) if ln.strip()]
    if example:
        lines.append("  e.g. " + " / ".join(example))
    if inspect.isclass(obj):
        for mname, meth in public_methods(obj):
            lines.append(render_compact(f"  {name}", mname, meth))
    return "\n".join(lines)


def public_methods(cls: type) -> list[tuple[str, object]]:
    """Public methods of a class by name, those of its base classes from lan2cb or from the
    class's own top-level package (a pack's) included."""
    root = cls.__module__.split(".", 1)[0]
    found: dict[str, object] = {}
    for klass in reversed(cls.__mro__):
        module = klass.__module__
        if not (module.startswith("lan2cb") or module.split(".", 1)[0] == root):
            continue
        for mname, member in vars(klass).items():
            if not mname.startswith("_") and inspect.isfunction(member):
                found[mname] = member
    return sorted(found.items())


_UNITS = re.compile(r",? \(x, y\)(?:,| in) metres(?=[.;,)]|$)|, (?:metres|m/s)(?=[.;])")
"""Unit phrases the compact form drops: its header says once that points are (x, y) in metres and
speeds m/s."""


def _without_units(text: str) -> str:
    return _UNITS.sub("", text.replace("``", ""))


def _compact_intro(doc: str) -> str:
    """A module docstring on one line, without reST roles and double backquotes."""
    intro = " ".join(inspect.cleandoc(doc).split())
    return re.sub(r":\w+:`([^`]+)`", r"\1", intro).replace("``", "")


def knowledge_base_compact(packs: Sequence[Pack] = (), *, large_team: bool = True) -> str:
    """The knowledge base in compact form (same members, shorter text): what code prompts show.

    Behavior packs (``lib.<pack>``) follow the built-in parts, rendered the same way. Without
    ``large_team`` the members only large teams need (a module's ``LARGE_TEAM_MEMBERS``: the team
    commands) are left out, so small missions' prompts do not carry them."""
    parts = [
        f"# Meta behavior library (lib): {', '.join(_lib_names(packs))}."
        " Points are (x, y) tuples in metres, speeds m/s, angles radians."
    ]
    for modname, title in SUBLIBRARIES:
        module = importlib.import_module(f"lan2cb.behaviors.{modname}")
        parts.append(f"\n## lib.{modname}: {title}")
        if module.__doc__:
            parts.append(_compact_intro(module.__doc__))
        skip = frozenset() if large_team else getattr(module, "LARGE_TEAM_MEMBERS", frozenset())
        for name, obj in public_members(module):
            if name not in skip:
                parts.append(_without_units(render_compact(f"lib.{modname}", name, obj)))
    for pack in packs:
        parts.append(f"\n## lib.{pack.name}: {pack.title}")
        parts.append(pack_line(pack))
        if intro := pack_intro(pack):
            parts.append(_compact_intro(intro))
        for name, obj in pack.members():
            parts.append(_without_units(render_compact(f"lib.{pack.name}", name, obj)))
    shield = importlib.import_module("lan2cb.behaviors.shield")
    parts.append("\n## Safety shield (filters every command)")
    parts.append(" ".join(inspect.cleandoc(shield.__doc__ or "").split()))
    return "\n".join(parts) + "\n"
