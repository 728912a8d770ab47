"""Behavior packs: a lab's own behaviors, added to ``lib`` without touching lan2cb (issue 12).

A pack is a Python module or package written by the user (trusted code, like the library itself)
whose public functions and classes follow the library's docstring format (Google style: a first
line, ``Args:``, ``Returns:``, ``Example:``). Its members appear to generated code as
``lib.<pack name>.<member>`` and in the knowledge base the model reads, rendered by the same code
from the same docstrings.

A pack is named by:

* ``--pack MODULE_OR_PATH`` (repeatable) on ``run`` and ``bench``: a ``.py`` file, a package
  folder (with ``__init__.py``) or an importable module name;
* ``packs:`` in ``mission.yaml`` (paths relative to the mission's folder, or module names);
* the entry-point group ``lan2cb.packs`` of installed distributions
  (``[project.entry-points."lan2cb.packs"] patterns = "mylab.patterns"``): always loaded.

Its name in ``lib`` is the module's ``PACK_NAME`` when it sets one, else the entry point's name,
else the file's (or package folder's, or module's last component) name. Names are identifiers that
do not start with ``_`` and are not ``lib``'s own parts (``goals``, ``alloc``, ``motion``,
``commands``, ``math``): packs cannot replace built-in members.

The sandbox worker imports every pack from its file before it is hardened (so a pack imports what
it needs at import time; files it opens later are out of reach).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.metadata
import importlib.util
import inspect
import keyword
import re
import sys
import traceback
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

from ..errors import Lan2cbError
from .knowledge import SUBLIBRARIES, public_members

__all__ = ["ENTRY_POINT_GROUP", "RESERVED_NAMES", "Pack", "PackError", "absolute_spec",
           "import_pack_file", "load_pack", "mission_packs", "pack_specs", "resolve_packs"]  # fmt: skip

ENTRY_POINT_GROUP = "lan2cb.packs"
"""The entry-point group installed distributions declare their packs in."""
RESERVED_NAMES = frozenset({name for name, _title in SUBLIBRARIES} | {"math"})
"""``lib``'s own parts: no pack may take these names."""
MODULE_PREFIX = "lan2cb_pack_"
"""Packs imported from a file are registered in ``sys.modules`` as ``lan2cb_pack_<name>``."""
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


class PackError(Lan2cbError):
    """A behavior pack cannot be used: not found, fails to import, a bad or reserved name, two
    packs with one name, or (for a replay) a pack that is missing or changed."""


@dataclass(frozen=True)
class Pack:
    """A loaded behavior pack.

    Attributes:
        name: its name in ``lib`` (``lib.<name>``).
        module: the imported module (trusted code).
        origin: its file (a package's ``__init__.py``), absolute.
        package: True for a package (a folder with ``__init__.py``).
        source: how it was named: ``path``, ``module`` or ``entry point <distribution>``.
        version: the distribution's or the module's ``__version__``, when there is one.
        sha256: digest of its source (every ``.py`` file of a package, by relative path).
    """

    name: str
    module: ModuleType = field(compare=False, repr=False)
    origin: str
    package: bool
    source: str
    version: str | None
    sha256: str

    @property
    def title(self) -> str:
        """The first line of the module's docstring (the knowledge base's section title)."""
        doc = inspect.getdoc(self.module) or ""
        return doc.strip().splitlines()[0].rstrip(".") if doc.strip() else f"the {self.name} pack"

    def members(self) -> list[tuple[str, object]]:
        """The pack's public functions and classes (its ``__all__``, else its own definitions)."""
        return public_members(self.module)

    def to_data(self) -> dict[str, Any]:
        """What a run folder records of the pack."""
        return {"name": self.name, "source": self.source, "origin": self.origin,
                "package": self.package, "version": self.version, "sha256": self.sha256}  # fmt: skip

    def describe(self) -> str:
        """``patterns (examples/packs/patterns.py, sha256 1a2b3c4d)``."""
        about = f"version {self.version}, " if self.version else ""
        return f"{self.name} ({self.origin}, {about}sha256 {self.sha256[:12]})"


def check_name(name: str, where: str) -> str:
    """``name`` if it can be a pack's name in ``lib``; else :class:`PackError` naming ``where``."""
    if not _NAME.fullmatch(name) or keyword.iskeyword(name):
        raise PackError(
            f"{where}: pack name {name!r} must be an identifier starting with a letter "
            "(letters, digits, underscores)"
        )
    if name in RESERVED_NAMES:
        raise PackError(
            f"{where}: pack name {name!r} is one of lib's own parts "
            f"({', '.join(sorted(RESERVED_NAMES))}); packs cannot replace built-in members: "
            "set PACK_NAME in the pack or rename it"
        )
    return name


def source_digest(origin: Path, package: bool) -> str:
    """sha256 of a pack's source: the file, or every ``.py`` file under a package's folder."""
    digest = hashlib.sha256()
    if not package:
        digest.update(origin.read_bytes())
        return digest.hexdigest()
    root = origin.parent
    for path in sorted(root.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        digest.update(path.relative_to(root).as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


def import_pack_file(name: str, origin: str | Path, package: bool) -> ModuleType:
    """Import a pack from its file as ``lan2cb_pack_<name>`` (once per process).

    Args:
        name: the pack's name.
        origin: the ``.py`` file (a package's ``__init__.py``).
        package: whether it is a package (its submodules import relatively).

    Raises:
        PackError: the file is missing or importing it raised (the message has the error).
    """
    modname = MODULE_PREFIX + name
    known = sys.modules.get(modname)
    if known is not None and getattr(known, "__file__", None) == str(origin):
        return known
    path = Path(origin)
    if not path.is_file():
        raise PackError(f"pack {name!r}: {path} does not exist")
    for stale in [m for m in sys.modules if m == modname or m.startswith(modname + ".")]:
        del sys.modules[stale]  # another file under this name: its submodules go too
    locations = [str(path.parent)] if package else None
    spec = importlib.util.spec_from_file_location(
        modname, path, submodule_search_locations=locations
    )
    if spec is None or spec.loader is None:
        raise PackError(f"pack {name!r}: {path} cannot be imported as Python")
    module = importlib.util.module_from_spec(spec)
    sys.modules[modname] = module
    try:
        spec.loader.exec_module(module)
    except Exception as exc:
        del sys.modules[modname]
        raise PackError(
            f"pack {name!r} ({path}): importing it failed: {_error_line(exc, path)}"
        ) from None
    return module


def _error_line(exc: BaseException, path: Path) -> str:
    """``NameError: name 'x' is not defined (line 12)``: the error and its line in the pack."""
    line = getattr(exc, "lineno", None)  # a SyntaxError's own line
    for frame in traceback.extract_tb(exc.__traceback__):
        if frame.filename == str(path):
            line = frame.lineno
    text = f"{type(exc).__name__}: {exc}"
    return text + (f" (line {line})" if line else "")


def _is_path(spec: str) -> bool:
    return spec.endswith(".py") or "/" in spec or "\\" in spec or spec.startswith(".")


def _from_path(spec: str, base: Path | None, where: str) -> Pack:
    path = Path(spec).expanduser()
    if not path.is_absolute() and base is not None:
        path = base / path
    path = path.resolve()
    if path.is_dir():
        package, origin = True, path / "__init__.py"
        if not origin.is_file():
            raise PackError(
                f"{where}: {path} is a folder without __init__.py (not a Python package)"
            )
        default = path.name
    elif path.is_file() and path.suffix == ".py":
        package, origin, default = False, path, path.stem
    elif path.is_file():
        raise PackError(f"{where}: {path} is not a .py file or a package folder")
    else:
        raise PackError(f"{where}: {path} does not exist")
    name = check_name(_declared_name(origin) or default, where)
    module = import_pack_file(name, origin, package)
    return _pack(name, module, origin, package, "path", getattr(module, "__version__", None))


def _declared_name(origin: Path) -> str | None:
    """The ``PACK_NAME = "..."`` a pack file sets at top level (read without importing it)."""
    try:
        text = origin.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return None
    m = re.search(r"^PACK_NAME\s*(?::\s*str\s*)?=\s*['\"]([^'\"]+)['\"]", text, re.MULTILINE)
    return m.group(1) if m else None


def _from_module(modname: str, where: str, name: str | None = None, source: str = "module",
                 version: str | None = None) -> Pack:  # fmt: skip
    try:
        module = importlib.import_module(modname)
    except ModuleNotFoundError as exc:
        if exc.name and modname.startswith(exc.name):
            raise PackError(
                f"{where}: no module named {modname!r} (not a file, not importable)"
            ) from None
        raise PackError(
            f"{where}: importing {modname!r} failed: {type(exc).__name__}: {exc}"
        ) from None
    except Exception as exc:
        raise PackError(
            f"{where}: importing {modname!r} failed: {type(exc).__name__}: {exc}"
        ) from None
    file = getattr(module, "__file__", None)
    if not file:
        raise PackError(f"{where}: module {modname!r} has no source file (a namespace package?)")
    origin = Path(file).resolve()
    package = origin.name == "__init__.py"
    declared = getattr(module, "PACK_NAME", None)
    chosen = declared if isinstance(declared, str) else name or modname.rsplit(".", 1)[-1]
    check_name(chosen, where)
    return _pack(
        chosen, module, origin, package, source, version or getattr(module, "__version__", None)
    )


def _pack(name: str, module: ModuleType, origin: Path, package: bool, source: str,
          version: object) -> Pack:  # fmt: skip
    return Pack(name, module, str(origin), package, source,
                str(version) if version is not None else None, source_digest(origin, package))  # fmt: skip


def load_pack(spec: str, base: Path | None = None, where: str = "--pack") -> Pack:
    """Load one pack named by a path (``.py`` file or package folder) or a module name.

    Args:
        spec: the path or module name.
        base: the folder relative paths start from (a mission's folder), default the current one.
        where: where the name came from, for messages (``--pack``, ``mission.yaml: packs[0]``).

    Raises:
        PackError: not found, fails to import, or a bad or reserved name (one line).
    """
    text = str(spec).strip()
    if not text:
        raise PackError(f"{where}: empty pack name")
    if _is_path(text) or (base or Path.cwd()).joinpath(text).exists():
        return _from_path(text, base, where)
    return _from_module(text, where)


def entry_point_packs() -> list[Pack]:
    """The packs installed distributions declare in the ``lan2cb.packs`` entry-point group."""
    packs = []
    for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        dist = ep.dist.name if ep.dist is not None else "?"
        version = ep.dist.version if ep.dist is not None else None
        where = f"entry point {ep.name!r} of {dist}"
        modname = ep.value.split(":", 1)[0].strip()
        packs.append(_from_module(modname, where, ep.name, f"entry point {dist}", version))
    return packs


def resolve_packs(
    specs: Iterable[tuple[str, Path | None, str]] = (), *, entry_points: bool = True
) -> list[Pack]:
    """Every pack a run uses: those named (``(spec, base, where)`` each), then the installed ones.

    The same pack named twice counts once; two different packs with one name are an error.

    Raises:
        PackError: a pack cannot be loaded, or two packs share a name.
    """
    found = [load_pack(spec, base, where) for spec, base, where in specs]
    if entry_points:
        found += entry_point_packs()
    out: dict[str, Pack] = {}
    for pack in found:
        known = out.get(pack.name)
        if known is None:
            out[pack.name] = pack
        elif known.origin != pack.origin:
            raise PackError(
                f"two packs are named {pack.name!r}: {known.origin} and {pack.origin} "
                "(set PACK_NAME in one of them)"
            )
    return list(out.values())


def absolute_spec(spec: str, base: Path | None) -> str:
    """A pack name from ``mission.yaml`` with a relative path made absolute (from ``base``, the
    mission's folder); a module name is kept as it is."""
    text = str(spec).strip()
    root = base or Path.cwd()
    if _is_path(text) or root.joinpath(text).exists():
        path = Path(text).expanduser()
        return str((path if path.is_absolute() else root / path).resolve())
    return text


def mission_packs(
    mission_id: str,
    specs: Sequence[str],
    extra: Sequence[str] = (),
    *,
    entry_points: bool = True,
    file: str | None = None,
) -> list[Pack]:
    """The packs of a run: the mission's (``mission.yaml``'s ``packs``), the extra ones
    (``--pack``) and the installed ones.

    Args:
        mission_id: the mission, for messages (``mission 'A01': packs[0]: ...``).
        specs: the mission's packs.
        extra: the ``--pack`` ones.
        entry_points: include the installed packs.
        file: the mission file, named in messages instead of the mission's id.

    Raises:
        PackError: one cannot be loaded (the message says where it was named), or two share a name.
    """
    where = file if file is not None else f"mission {mission_id!r}"
    named = [(s, None, f"{where}: packs[{i}]") for i, s in enumerate(specs)]
    named += [(s, None, "--pack") for s in extra]
    return resolve_packs(named, entry_points=entry_points)


def check_recorded(records: Sequence[dict[str, Any]], run: str) -> None:
    """Check that the packs a run recorded (``Pack.to_data()``) are there, unchanged.

    Args:
        records: the run's recorded packs.
        run: the run folder, for the message.

    Raises:
        PackError: one line naming each pack that is missing or whose source changed.
    """
    problems = []
    for r in records:
        name, origin = r.get("name", "?"), Path(str(r.get("origin", "")))
        was = str(r.get("sha256", ""))
        if not origin.is_file():
            problems.append(f"pack {name!r} ({origin}, sha256 {was[:12]}) is missing")
            continue
        now = source_digest(origin, bool(r.get("package")))
        if now != was:
            problems.append(
                f"pack {name!r} ({origin}) changed since the run (sha256 {was[:12]} then, "
                f"{now[:12]} now)"
            )
    if problems:
        raise PackError(
            f"{run}: the run used behavior packs that cannot be replayed: " + "; ".join(problems)
        )


def pack_specs(packs: Sequence[Pack]) -> list[dict[str, Any]]:
    """What the sandbox worker needs to import the packs: name, origin, package."""
    return [{"name": p.name, "origin": p.origin, "package": p.package} for p in packs]
