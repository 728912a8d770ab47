"""YAML input text: the one bounded loader for every YAML file a user or a model supplies.

Missions, worlds, fleets, price tables, scripted replies (``reference.yaml``) and the mission of a
run folder are all read here. The loader is PyYAML's safe loader (libyaml's parser where PyYAML
has it) with bounds, so no input can make it raise anything but a :class:`yaml.YAMLError` (from
:func:`parse_yaml`) or a :class:`~lan2cb.errors.ValidationError` of one line (from
:func:`read_yaml`):

* dates stay text: ``2026-02-30`` loads as the string ``"2026-02-30"`` (no timestamp type);
* nesting: at most :data:`MAX_DEPTH` levels, through aliases too, checked on the parser's events
  before anything recursive runs;
* integers: at most :data:`MAX_INT_DIGITS` digits (a 5,000-digit integer is never converted);
* keys: at most :data:`MAX_KEY_CHARS` characters;
* aliases: none inside the node it names, at most :data:`MAX_ALIAS_NODES` nodes copied in;
* files: at most :data:`MAX_YAML_BYTES` bytes of UTF-8 text.

A value of a malformed explicit tag (``!!int abc``, ``!!bool maybe``) is a YAML error naming the
line. Floats are PyYAML's (``1.0e+400`` is ``inf``): the schemas refuse non-finite numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import yaml
from yaml.composer import Composer
from yaml.constructor import ConstructorError, SafeConstructor
from yaml.nodes import Node, ScalarNode
from yaml.parser import Parser, ParserError
from yaml.reader import Reader, ReaderError
from yaml.resolver import Resolver
from yaml.scanner import Scanner, ScannerError

from .errors import Problem, ValidationError

__all__ = [
    "MAX_ALIAS_NODES",
    "MAX_DEPTH",
    "MAX_INT_DIGITS",
    "MAX_KEY_CHARS",
    "MAX_YAML_BYTES",
    "YamlLimitError",
    "parse_yaml",
    "read_yaml",
    "yaml_problem",
]

MAX_YAML_BYTES = 16 * 1024 * 1024
"""Largest YAML input file (bytes, and characters of text given to :func:`parse_yaml`); a
10,000-robot world is about 2 MB."""
MAX_DEPTH = 100
"""Deepest nesting of mappings and lists (the top-level mapping is level 1)."""
MAX_INT_DIGITS = 18
"""Most digits of an integer (every integer is below 10**18 in magnitude)."""
MAX_KEY_CHARS = 1024
"""Longest mapping key (YAML's own limit for a key written without ``?``)."""
MAX_ALIAS_NODES = 1_000_000
"""Most nodes that aliases may copy in, all aliases of a document together."""

_INT = "tag:yaml.org,2002:int"
_TIMESTAMP = "tag:yaml.org,2002:timestamp"
_NUMBER_START = frozenset("+-0123456789")
_REASON_CHARS = 200


class YamlLimitError(yaml.MarkedYAMLError):
    """YAML text beyond one of the module's bounds.

    Attributes:
        field: the field path of the value, where known (``world.arena.width``), else "".
    """

    def __init__(self, problem: str, mark: Any = None, field: str = "") -> None:
        super().__init__(problem=problem, problem_mark=mark)
        self.field = field


class _TextResolver(Resolver):
    """PyYAML's resolver without the implicit timestamp type: dates stay strings."""

    yaml_implicit_resolvers: ClassVar[dict[str, list[tuple[str, Any]]]] = {
        first: [(tag, regexp) for tag, regexp in resolvers if tag != _TIMESTAMP]
        for first, resolvers in Resolver.yaml_implicit_resolvers.items()
    }


def _digits(text: str) -> str:
    """``text`` for a message: short as it is, or its ends and its length."""
    return text if len(text) <= 24 else f"{text[:10]}…{text[-6:]} ({len(text)} characters)"


class _BoundedConstructor(SafeConstructor):
    """PyYAML's safe constructor with bounded integers and no exception but YAML errors."""

    def construct_object(self, node: Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep)
        except (ValueError, KeyError, TypeError, OverflowError):
            tag = str(node.tag).replace("tag:yaml.org,2002:", "!!")
            value = f" {_digits(str(node.value))!r}" if isinstance(node, ScalarNode) else ""
            raise ConstructorError(
                None, None, f"{tag} value{value} is not valid", node.start_mark
            ) from None

    def construct_bounded_int(self, node: ScalarNode) -> int:
        text = str(self.construct_scalar(node))
        too_large = YamlLimitError(
            f"integer {_digits(text)} is too large (at most {MAX_INT_DIGITS} digits)",
            node.start_mark,
        )
        if len(text.replace("_", "")) > 4 * MAX_INT_DIGITS:
            raise too_large
        value = int(SafeConstructor.construct_yaml_int(self, node))
        if abs(value) >= 10**MAX_INT_DIGITS:
            raise too_large
        return value


_BoundedConstructor.add_constructor(_INT, _BoundedConstructor.construct_bounded_int)
_BoundedConstructor.add_constructor(_TIMESTAMP, SafeConstructor.construct_yaml_str)


class _PyLoader(Reader, Scanner, Parser, Composer, _BoundedConstructor, _TextResolver):
    """The pure-Python bounded loader (PyYAML's error messages)."""

    def __init__(self, stream: str) -> None:
        Reader.__init__(self, stream)
        Scanner.__init__(self)
        Parser.__init__(self)
        Composer.__init__(self)
        _BoundedConstructor.__init__(self)
        _TextResolver.__init__(self)


try:
    from yaml.cyaml import CParser as _CParser
except ImportError:  # PyYAML built without libyaml
    _CParser = None
_LOADERS: list[type] = [_PyLoader]
if _CParser is not None:

    class _CLoader(_CParser, _BoundedConstructor, _TextResolver):  # type: ignore[misc,valid-type]
        """The bounded loader on libyaml's parser (about 3x faster)."""

        def __init__(self, stream: str) -> None:
            _CParser.__init__(self, stream)
            _BoundedConstructor.__init__(self)
            _TextResolver.__init__(self)

    _LOADERS.insert(0, _CLoader)


@dataclass
class _Frame:
    """An open mapping or list while the events are checked (:class:`_Bounds`)."""

    mapping: bool
    anchor: str | None
    height: int = 1
    size: int = 1
    count: int = 0
    key: str = "?"


class _Bounds:
    """One pass over a stream's events, refusing what is beyond the bounds before anything
    recursive (the composer, the constructor) runs: open collections, heights (deepest nesting
    below, aliases included) and sizes (nodes, aliases expanded) of anchored nodes."""

    def __init__(self, loader: Any) -> None:
        self.loader = loader
        self.frames: list[_Frame] = []
        self.anchors: dict[str, tuple[int, int]] = {}
        self.copied = 0

    def check(self) -> None:
        """Read every event of the loader's stream (a syntax error is PyYAML's error)."""
        get_event, frames = self.loader.get_event, self.frames
        while (event := get_event()) is not None:
            kind = type(event)
            if kind is yaml.ScalarEvent:
                if len(event.value) > MAX_INT_DIGITS or event.anchor is not None or not frames:
                    self.scalar(event)
                    continue
                parent = frames[-1]  # the common case, inline: a short scalar in a collection
                if parent.mapping and not parent.count % 2:
                    parent.key = event.value
                parent.count += 1
                parent.size += 1
            elif kind is yaml.MappingStartEvent or kind is yaml.SequenceStartEvent:
                self.start(event)
            elif kind is yaml.MappingEndEvent or kind is yaml.SequenceEndEvent:
                self.end(event)
            elif kind is yaml.AliasEvent:
                self.alias(event)
            elif kind is yaml.DocumentEndEvent:
                self.anchors.clear()
                self.copied = 0

    def path(self) -> str:
        """The field path of the value being read: ``world.robots[2].pose``."""
        out = ""
        for frame in self.frames[:12]:
            if not frame.mapping:
                out += f"[{frame.count}]"
            elif frame.count % 2:
                out += f".{frame.key}" if out else frame.key
        return out + ("…" if len(self.frames) > 12 else "")

    def fail(self, problem: str, mark: Any) -> None:
        raise YamlLimitError(problem, mark, self.path())

    def scalar(self, event: Any) -> None:
        value: str = event.value
        parent = self.frames[-1] if self.frames else None
        if parent is not None and parent.mapping and parent.count % 2 == 0:
            if len(value) > MAX_KEY_CHARS:
                self.fail(
                    f"a key of {len(value)} characters (at most {MAX_KEY_CHARS})", event.start_mark
                )
            parent.key = value if len(value) <= 40 else f"{value[:30]}…"
        if len(value) > MAX_INT_DIGITS and value[:1] in _NUMBER_START:
            tag = event.tag
            if tag in (None, "!") and event.implicit[0]:
                tag = self.loader.resolve(ScalarNode, value, event.implicit)
            if tag == _INT:
                node = ScalarNode(_INT, value, event.start_mark, event.end_mark)
                try:
                    self.loader.construct_bounded_int(node)
                except YamlLimitError as exc:
                    self.fail(str(exc.problem), event.start_mark)
                except ValueError:  # a malformed !!int: the constructor says so
                    pass
        self.attach(event.anchor, 0, 1)

    def alias(self, event: Any) -> None:
        name = event.anchor
        if any(f.anchor == name for f in self.frames):
            self.fail(f"alias *{name} is inside the node it names", event.start_mark)
        height, size = self.anchors.get(name, (0, 1))
        self.copied += size
        if self.copied > MAX_ALIAS_NODES:
            self.fail(f"aliases copy in more than {MAX_ALIAS_NODES:,} nodes", event.start_mark)
        self.attach(None, height, size)

    def start(self, event: Any) -> None:
        if len(self.frames) >= MAX_DEPTH:
            self.fail(f"nested more than {MAX_DEPTH} levels deep", event.start_mark)
        self.frames.append(_Frame(type(event) is yaml.MappingStartEvent, event.anchor))

    def end(self, event: Any) -> None:
        frame = self.frames.pop()
        if frame.height > MAX_DEPTH:
            self.frames.append(frame)
            self.fail(f"nested more than {MAX_DEPTH} levels deep through aliases", event.end_mark)
        self.attach(frame.anchor, frame.height, frame.size)

    def attach(self, anchor: str | None, height: int, size: int) -> None:
        """A finished node (its height and size) joins its parent."""
        if anchor is not None:
            self.anchors[anchor] = (height, size)
        if self.frames:
            parent = self.frames[-1]
            parent.height = max(parent.height, height + 1)
            parent.size += size
            parent.count += 1


def _load(text: str, loader_class: type) -> Any:
    """``text`` checked (:class:`_Bounds`), then loaded, with ``loader_class``."""
    loader = loader_class(text)
    try:
        _Bounds(loader).check()
    finally:
        loader.dispose()
    loader = loader_class(text)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()


def parse_yaml(text: str) -> Any:
    """``yaml.safe_load(text)``, bounded (see the module docstring) and faster: libyaml's parser
    where PyYAML has it. Text libyaml rejects is parsed again by PyYAML's pure-Python parser, so
    what is accepted and the syntax errors raised are PyYAML's.

    Raises:
        YamlLimitError: the text is beyond a bound (a :class:`yaml.YAMLError`).
        yaml.YAMLError: the text is not YAML.

    Example:
        parse_yaml("id: 2026-02-30") == {"id": "2026-02-30"}
    """
    if len(text) > MAX_YAML_BYTES:
        raise YamlLimitError(f"{len(text):,} characters of YAML (at most {MAX_YAML_BYTES:,})")
    try:
        for loader_class in _LOADERS[:-1]:
            try:
                return _load(text, loader_class)
            except YamlLimitError:
                raise
            except yaml.YAMLError:
                pass
        return _load(text, _LOADERS[-1])
    except RecursionError:  # never expected: the events are checked first
        raise YamlLimitError(f"nested more than {MAX_DEPTH} levels deep") from None


def _one_line(text: str) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= _REASON_CHARS else text[: _REASON_CHARS - 1] + "…"


def _where(mark: Any) -> str:
    return f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""


def yaml_problem(exc: yaml.YAMLError, text: str = "", file: str = "") -> Problem:
    """One :class:`Problem` of one line for a YAML error of :func:`parse_yaml` on ``text``.

    Args:
        exc: the error.
        text: the text parsed (to turn a character position into a line).
        file: the file, for the problem.

    Returns:
        ``field: reason (line, column)`` for a bound, ``line, column: YAML syntax error: ...``
        for a syntax error.
    """
    if isinstance(exc, YamlLimitError):
        mark = _where(exc.problem_mark)
        if exc.field:
            reason = f"{exc.problem} ({mark})" if mark else str(exc.problem)
            return Problem(exc.field, reason, file)
        return Problem(mark, str(exc.problem), file)
    if isinstance(exc, ReaderError):
        before = text[: exc.position]
        line, column = before.count("\n") + 1, exc.position - (before.rfind("\n") + 1) + 1
        char = exc.character
        code = f"#x{char:04x}" if isinstance(char, int) else repr(char)
        return Problem(f"line {line}, column {column}", f"character {code}: {exc.reason}", file)
    if isinstance(exc, yaml.MarkedYAMLError):
        kind = (
            "YAML syntax error" if isinstance(exc, ScannerError | ParserError) else "not valid YAML"
        )
        reason = f"{kind}: {_one_line(exc.problem or exc.context or 'unreadable')}"
        if exc.context and exc.problem:
            context = _one_line(exc.context)
            at = _where(exc.context_mark)
            reason += f" ({context} at {at})" if at else f" ({context})"
        mark = exc.problem_mark
        if isinstance(exc, ScannerError) and mark is not None and mark.column > MAX_KEY_CHARS:
            reason += f"; is it a key of more than {MAX_KEY_CHARS} characters (the limit)?"
        return Problem(_where(exc.problem_mark), reason, file)
    return Problem("", f"not valid YAML: {_one_line(str(exc))}", file)


def _read_bytes(p: Path, what: str) -> bytes:
    """At most :data:`MAX_YAML_BYTES` bytes of ``p``, or a :class:`ValidationError`."""
    lead = f"cannot read {what}: " if what else ""
    if p.is_dir():
        raise ValidationError([Problem("", f"{lead}is a folder, not a YAML file", str(p))])
    try:
        with p.open("rb") as f:
            data = f.read(MAX_YAML_BYTES + 1)
    except FileNotFoundError:
        raise ValidationError([Problem("", f"{lead}file not found", str(p))]) from None
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ValidationError([Problem("", f"{lead or 'cannot read: '}{reason}", str(p))]) from None
    if len(data) > MAX_YAML_BYTES:
        raise ValidationError(
            [Problem("", f"{lead}larger than {MAX_YAML_BYTES // 2**20} MB (the limit)", str(p))]
        )
    return data


def read_yaml(path: str | Path, *, what: str = "", allow_empty: bool = False) -> Any:
    """Read and parse a YAML file (:func:`parse_yaml`); every problem is a
    :class:`ValidationError` of one line naming the file and the line or the field.

    Args:
        path: the file.
        what: what the file is, for the messages of an unreadable file (``"the script"`` gives
            ``cannot read the script: file not found``); "" gives ``file not found``.
        allow_empty: an empty file (or one of only spaces) reads as None; else it is a problem.

    Raises:
        ValidationError: the file is missing, a folder, too large, not UTF-8, empty, not YAML
            or beyond a bound.

    Example:
        data = read_yaml("data/missions/A01_visit_gather_enclose/mission.yaml")
    """
    p = Path(path)
    data = _read_bytes(p, what).removeprefix(b"\xef\xbb\xbf")  # a UTF-8 byte order mark
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        column = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        byte = data[exc.start : exc.start + 1].hex()
        raise ValidationError(
            [Problem(f"line {line}, column {column}", f"not UTF-8 text (byte 0x{byte})", str(p))]
        ) from None
    if not text.strip():
        if allow_empty:
            return None
        raise ValidationError([Problem("", "the file is empty", str(p))])
    try:
        return parse_yaml(text)
    except yaml.YAMLError as exc:
        raise ValidationError([yaml_problem(exc, text, str(p))]) from None
