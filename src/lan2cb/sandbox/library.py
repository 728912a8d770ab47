"""The ``lib`` object generated code receives: read-only namespaces over the behavior library.

``lib.goals``, ``lib.alloc``, ``lib.motion`` and ``lib.commands`` hold exactly the members that
:func:`lan2cb.behaviors.knowledge.public_members` lists (so the knowledge base the LLM reads and the
library it calls agree by construction), and ``lib.math`` holds Python's ``math`` functions.

Nothing else is reachable: calls go through wrappers that turn state views back into the trusted
objects the library expects (``state.world`` -> the World, ``state.region(i)`` -> the Region) and
turn every result into plain data (tuples, lists, dicts, numbers, strings), a view, or a read-only
proxy of a library object that shows only its own fields and methods. Modules (numpy, shapely, ...)
and library internals are never handed out.

Errors never carry the library's objects either: an exception a library call raises reaches the
unit as a fresh exception built from its message (:func:`clean_error`): the same class when it is
a catchable builtin or a library error (else the nearest such base class), no ``obj`` or ``name``,
only plain values in ``args``, no ``__cause__`` or ``__context__``, and no traceback frames of the
library (the frame of the wrapper that raised it is the only one besides the unit's own).

Behavior packs (``lib.<pack>``, :mod:`.packlib`) get the same treatment; instances of a pack's own
classes are proxied like library objects.

Nothing a unit can reach is shared mutable state: the proxies and views cannot be changed, the
world the library sees is frozen (:class:`.snapshot.FrozenWorld`), the cached planners answer
queries without changing anything (their roadmaps are frozen) and the cached commands are frozen.

No cache is shared between units either: the cached constructors and commands keep their results
per memory group (:class:`LibCaches`, one per :class:`.units.Memory`; the worker points
:data:`CALLER` at the calling unit's before each call), so one unit never receives an object
another unit's call built, and what identity (``a is b``) or speed shows a unit depends on its own
calls only. Cache keys are exact: a float by its bits, every value with its type (``-0.0`` and
``0.0``, ``1``, ``1.0`` and ``True`` never share a result).
"""

from __future__ import annotations

import builtins
import functools
import importlib
import inspect
import struct
from collections.abc import Callable, Sequence
from dataclasses import fields, is_dataclass
from itertools import chain
from typing import Any

import numpy as np
import pydantic_core
from pydantic import BaseModel

from ..behaviors.knowledge import SUBLIBRARIES, public_members
from ..behaviors.packs import MODULE_PREFIX as PACK_MODULE_PREFIX
from ..errors import AllocationError, CommandError, Lan2cbError, NoPathError, UnknownIdError
from ..world.model import Obstacle, Region, Shaped, World
from .allowed import CATCHABLE_EXCEPTIONS, math_members
from .protocol import exception_text
from .snapshot import StateView
from .views import (
    ArenaView,
    CircleView,
    NodeView,
    ObjectView,
    ObstacleView,
    RegionView,
    RobotView,
    ShapeView,
    read_only,
)

CACHED_CONSTRUCTORS: frozenset[str] = frozenset({"PathPlanner"})
"""Library classes whose instances are cached per arguments (a unit's roadmap is built once).
Their instances never change once built (queries leave a planner as it was); each memory group
has its own (:class:`LibCaches`)."""
CONSTRUCTOR_CACHE_SIZE = 4
"""Most instances a cached class keeps per memory group (the least recently used is dropped
first): a roadmap holds ~20 kB for a few obstacles, ~1 MB for 40."""
MAX_ERROR_CHARS = 10_000
"""Longest message a cleaned library error keeps (the rest is cut)."""
CACHED_COMMANDS: frozenset[str] = frozenset({"follow_path"})
"""``lib.commands`` members whose results are reused for equal plain arguments (generated code
rebuilds the same long path every step; validating hundreds of waypoints each time is costly)."""
COMMAND_CACHE_SIZE = 16
"""Most results a cached command keeps per memory group (the oldest is dropped first)."""
COMMAND_CACHE_POINTS = 2_000
"""Most waypoints the kept results of a cached command hold together per memory group (about
1 MB: four robots' 500-point paths)."""
COMMAND_CACHE_SEEN = 64
"""How many argument keys (their hashes) a cached command remembers per memory group: a result is
kept only when its arguments come back, so a path that changes every step never fills the cache."""


class LibCaches:
    """The results the cached library members keep for one memory group (a node's units share
    one: they share their memory anyway), by member: {LibCommand: _ResultCache, LibClass: {key:
    proxy}}. Each :class:`.units.Memory` holds its own, so it is dropped with its group (when the
    group's last unit is unloaded: the executive unloads a node's units when the node stops), and
    the caches of the worker hold at most the bounds above per running node's group. There is no
    bound shared between groups: what one group does never drops or refuses another's results.

    Example:
        CALLER.caches = memory.caches  # before the unit runs
    """

    __slots__ = ("members",)

    def __init__(self) -> None:
        self.members: dict[Any, Any] = {}


class Caller:
    """Whose caches the cached library members use: ``caches`` is the calling unit's group's
    while the unit runs (set by :meth:`.units.Unit.run`, outside the unit's reach: generated code
    never gets this module) and ``outside`` at any other time (calls made in-process, tests).

    Example:
        CALLER.caches = memory.caches; ...; CALLER.caches = CALLER.outside
    """

    __slots__ = ("caches", "outside")

    def __init__(self) -> None:
        self.outside = LibCaches()
        self.caches = self.outside


CALLER = Caller()
"""The one :class:`Caller` of this process."""


class Namespace:
    """A read-only namespace: ``ns.name`` gives a member, nothing can be set or deleted.

    Build one with :func:`make_namespace`: each namespace is an instance of its own subclass
    holding the members as class attributes, so a lookup is as fast as a module attribute.

    Example:
        goals = lib.goals.circle_formation((5, 5), 1.0, 6)
    """

    __slots__ = ()
    _title = "namespace"
    _error = ""
    _names: tuple[str, ...] = ()

    def __getattr__(self, name: str) -> Any:
        if self._error:
            raise _no_attribute(f"{self._title} is not available: {self._error}")
        known = ", ".join(self._names)
        raise _no_attribute(f"{self._title} has no member {name!r}; it has: {known}")

    def __setattr__(self, name: str, value: object) -> None:
        raise read_only(self._title)

    def __delattr__(self, name: str) -> None:
        raise read_only(self._title)

    def __dir__(self) -> list[str]:
        return list(self._names)

    def __repr__(self) -> str:
        return f"<{self._title}>"


def make_namespace(title: str, members: dict[str, Any], error: str = "") -> Namespace:
    """A read-only namespace holding ``members``.

    Args:
        title: how the namespace is named in messages, e.g. ``lib.goals``.
        members: the members by name (never plain Python functions: they would bind as methods).
        error: if set, the reason this namespace is unavailable (every access raises it).

    Returns:
        The namespace.

    Example:
        ns = make_namespace("lib.demo", {"answer": 42}); ns.answer
    """
    names = tuple(sorted(members))
    attrs: dict[str, Any] = {"__slots__": (), "_title": title, "_error": error, "_names": names}
    attrs.update(members)
    cls = type("Namespace", (Namespace,), attrs)
    return cls()


class LibFunction:
    """A library function (or bound method) as generated code sees it: call it, nothing else.

    Args:
        name: its name in messages, e.g. ``lib.goals.herd``.
        fn: the trusted function.

    Example:
        go = LibFunction("lib.commands.go_to", go_to); cmd = go((1, 2))
    """

    __slots__ = ("_fn", "_name")

    def __init__(self, name: str, fn: Callable[..., Any]) -> None:
        object.__setattr__(self, "_name", name)
        object.__setattr__(self, "_fn", fn)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        # The unwrapped arguments are never bound to a local: this frame is in the traceback of
        # the error a unit catches, and holds only what the unit passed.
        try:
            if kwargs:
                return sanitize(self._fn(*_unwrap_args(args), **_unwrap_kwargs(kwargs)))
            return sanitize(self._fn(*_unwrap_args(args)))
        except Exception as exc:
            error = _clean_or_retry(exc)
        raise error  # outside the handler: no __context__, no library frames

    def __setattr__(self, name: str, value: object) -> None:
        raise read_only(self._name)

    def __delattr__(self, name: str) -> None:
        raise read_only(self._name)

    def __repr__(self) -> str:
        return f"<{self._name}>"


class LibClass(LibFunction):
    """A library class: calling it builds an instance and returns a read-only proxy of it.

    Args:
        name: its name in messages.
        cls: the trusted class.
        cached: reuse instances built with exactly equal arguments (plain data of the same types,
            floats bit for bit, the same world), per memory group (:class:`LibCaches`).

    Example:
        planner = lib.motion.PathPlanner(state.world, clearance=0.25)
    """

    __slots__ = ("_cached",)

    def __init__(self, name: str, cls: type, cached: bool) -> None:
        super().__init__(name, cls)
        object.__setattr__(self, "_cached", cached)

    @property
    def _cache(self) -> dict[Any, Any] | None:
        """The calling unit's instances by key (None: this class is not cached)."""
        if not self._cached:
            return None
        members = CALLER.caches.members
        cache = members.get(self)
        if cache is None:
            cache = members[self] = {}
        return cache

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        try:
            return self._build(_unwrap_args(args), {k: unwrap(v) for k, v in kwargs.items()})
        except Exception as exc:
            error = _clean_or_retry(exc)
        raise error

    def _build(self, args: tuple[Any, ...], kwargs: dict[str, Any]) -> Any:
        cache = self._cache
        if cache is None:
            return sanitize(self._fn(*args, **kwargs))
        try:
            key = (
                tuple(_key(a) for a in args),
                tuple(sorted((k, _key(v)) for k, v in kwargs.items())),
            )
            hit = cache.pop(key, None)
        except _Uncached:
            return sanitize(self._fn(*args, **kwargs))
        if hit is None:
            hit = sanitize(self._fn(*args, **kwargs))
            while len(cache) >= CONSTRUCTOR_CACHE_SIZE:
                del cache[next(iter(cache))]
        cache[key] = hit  # the most recently used last
        return hit


class LibCommand(LibFunction):
    """A command constructor whose result is reused when called again with equal plain arguments.

    Only arguments made of exactly-typed plain data take part: numbers, strings, None and bools,
    and sequences of points (tuples or lists of ints, floats and None, e.g. ``[(x, y), ...]`` or
    ``[[x, y, max_speed]]``). Keys are exact (:func:`_plain_key`): every value with its type and
    floats bit for bit, so ``True``, ``1`` and ``1.0`` never stand for each other, nor ``-0.0``
    for ``0.0``. Any other argument (a Waypoint, a dict, a view...) goes the ordinary way,
    uncached; a call that fails is never cached. The reused result is the same read-only proxy of
    the same frozen command, so its JSON is made once too
    (:func:`lan2cb.sandbox.units._command_json`).

    Each memory group has its own cache (:class:`LibCaches`): a unit only ever gets back what its
    own group's calls built. A result is kept from the second call with equal arguments on (a
    command built once is not kept), at most :data:`COMMAND_CACHE_SIZE` of them holding
    :data:`COMMAND_CACHE_POINTS` waypoints together per group, the oldest dropped first.

    Args:
        name: its name in messages, e.g. ``lib.commands.follow_path``.
        fn: the trusted command function.

    Example:
        path = LibCommand("lib.commands.follow_path", follow_path); path(points) is path(points)
    """

    __slots__ = ()

    @property
    def _cache(self) -> _ResultCache:
        """The calling unit's results of this command."""
        members = CALLER.caches.members
        cache = members.get(self)
        if cache is None:
            cache = members[self] = _ResultCache()
        return cache

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        # No local holds the cache: this frame is in the traceback of an error a unit catches.
        try:
            key = _command_key(args, kwargs)
            hit = None if key is None else self._cache.results.get(key)
        except Exception as exc:
            error = _clean_or_retry(exc)
        else:
            if hit is not None:
                return hit[0]
            result = LibFunction.__call__(self, *args, **kwargs)
            if key is not None:
                self._cache.add(key, result)
            return result
        raise error


class _ResultCache:
    """Results by key, oldest first, bounded in number and in waypoints held; a result is kept
    only if its key's hash was seen before (hashes only: a collision merely keeps a result)."""

    __slots__ = ("points", "results", "seen")

    def __init__(self) -> None:
        self.results: dict[Any, tuple[Any, int]] = {}
        self.points = 0
        self.seen: dict[int, None] = {}

    def add(self, key: Any, result: Any) -> None:
        seen, digest = self.seen, hash(key)
        if digest not in seen:
            if len(seen) >= COMMAND_CACHE_SEEN:
                del seen[next(iter(seen))]
            seen[digest] = None
            return
        parts = [*key[0], *(part for _name, part in key[1])]
        size = sum(len(part[1]) for part in parts if len(part) == 3)  # (type, shape, values)
        if size > COMMAND_CACHE_POINTS:
            return
        results = self.results
        while results and (len(results) >= COMMAND_CACHE_SIZE
                           or self.points + size > COMMAND_CACHE_POINTS):  # fmt: skip
            self.points -= results.pop(next(iter(results)))[1]
        self.points += size  # counted first: an interruption never hides held points
        results[key] = (result, size)


_SCALARS = frozenset({bool, int, str, type(None)})
_POINT_TYPES = frozenset({tuple, list})
_COORDINATES = frozenset({int, float, type(None)})
_FLOATS = frozenset({float})
_pack = struct.pack


def _command_key(args: tuple[Any, ...], kwargs: dict[str, Any]) -> Any:
    """A hashable key equal only for arguments that are exactly the same plain data (so they
    build the same command), or None."""
    keys = tuple(map(_plain_key, args))
    named = tuple((name, _plain_key(value)) for name, value in sorted(kwargs.items()))
    if None in keys or any(key is None for _name, key in named):
        return None
    return keys, named


def _plain_key(value: Any) -> Any:
    """An exact key of a plain argument, or None (not cached).

    ``(type, value)`` for a bool, int, str or None; ``(float, bits)`` for a float (its 8 bytes:
    ``-0.0`` and ``0.0`` differ); ``(type, shape, values)`` for a tuple or list of points (tuples
    or lists of ints, floats and None): ``shape`` the points' lengths, ``values`` the bytes of the
    coordinates when all are floats, else each as a float's ``hex()`` text, an int or None (text,
    ints and None never equal each other, so ``1`` and ``1.0`` differ). A point given as a list or
    as a tuple builds the same command and has the same key."""
    t = type(value)
    if t in _SCALARS:
        return (t, value)
    if t is float:
        return (float, _pack("d", value))
    if (t is list or t is tuple) and _POINT_TYPES.issuperset(map(type, value)):
        flat = tuple(chain.from_iterable(value))
        if _FLOATS.issuperset(map(type, flat)):
            values: Any = _pack(f"{len(flat)}d", *flat)
        elif _COORDINATES.issuperset(map(type, flat)):
            values = tuple(v.hex() if type(v) is float else v for v in flat)
        else:
            return None
        try:
            shape: Any = bytes(map(len, value))
        except ValueError:  # a point of 256 values or more
            shape = tuple(map(len, value))
        return (t, shape, values)
    return None


class _Uncached(Exception):
    """An argument of a cached constructor that has no exact key (the call is not cached)."""


class _Same:
    """A key part equal only to another for the very same object (a world), which it keeps alive
    (so its id is never another object's while the key exists)."""

    __slots__ = ("obj",)

    def __init__(self, obj: Any) -> None:
        self.obj = obj

    def __eq__(self, other: object) -> bool:
        return type(other) is _Same and other.obj is self.obj

    def __hash__(self) -> int:
        return id(self.obj)


def _key(value: Any) -> Any:
    """An exact key of a cached constructor's argument: the same world, or plain data of the same
    types (floats bit for bit); raises :class:`_Uncached` for anything else."""
    t = type(value)
    if t in _SCALARS:
        return (t, value)
    if t is float:
        return (float, _pack("d", value))
    if t is list or t is tuple:
        return (t, tuple(map(_key, value)))
    if isinstance(value, World):
        return _Same(value)
    raise _Uncached


class LibObject:
    """A read-only proxy of a library object (a Waypoint, an Assignment, a PathPlanner, a command).

    Only the object's own fields, properties and public methods (those defined by lan2cb classes)
    are visible; methods come back wrapped, values sanitised.

    Args:
        obj: the library object.

    Example:
        wp = LibObject(Waypoint(1.0, 2.0)); wp.point  # -> (1.0, 2.0)
    """

    __slots__ = ("_names", "_obj")

    def __init__(self, obj: Any) -> None:
        _set_obj(self, obj)
        names = visible_names(type(obj))
        own = getattr(obj, "__dict__", None)
        if own and not isinstance(obj, BaseModel):  # public instance attributes (read-only too)
            names = names | {k for k in own if not k.startswith("_")}
        _set_names(self, names)

    def __getattr__(self, name: str) -> Any:
        if name not in self._names:
            cls = type(self._obj).__name__
            raise _no_attribute(
                f"{cls} has no attribute {name!r}; it has: {', '.join(sorted(self._names))}"
            )
        try:
            return _read(self._obj, name)
        except Exception as exc:
            error = _clean_or_retry(exc)
        raise error

    def __setattr__(self, name: str, value: object) -> None:
        raise read_only(type(self._obj).__name__)

    def __delattr__(self, name: str) -> None:
        raise read_only(type(self._obj).__name__)

    def __eq__(self, other: object) -> bool:
        try:
            return _equal(self._obj, unwrap(other))
        except Exception as exc:
            error = _clean_or_retry(exc)
        raise error

    def __hash__(self) -> int:
        try:
            return hash(self._obj)
        except Exception as exc:
            error = _clean_or_retry(exc)
        raise error

    def __repr__(self) -> str:
        try:
            return repr(self._obj)
        except Exception as exc:
            error = _clean_or_retry(exc)
        raise error

    def __dir__(self) -> list[str]:
        return sorted(self._names)


def _read(obj: Any, name: str) -> Any:
    """Attribute ``name`` of a library (or pack) object as generated code sees it."""
    value = getattr(obj, name)
    if type(obj).__module__.startswith(PACK_MODULE_PREFIX):
        from .packlib import pack_attribute  # imported by the worker before it is hardened

        return pack_attribute(obj, name, value)
    if callable(value):
        return LibFunction(f"{type(obj).__name__}.{name}", value)
    return sanitize(value)


def _equal(obj: Any, other: Any) -> bool:
    """Whether a library object equals another (only an object of the same type can)."""
    return type(other) is type(obj) and bool(obj == other)


_set_obj = LibObject._obj.__set__  # type: ignore[attr-defined]
_set_names = LibObject._names.__set__  # type: ignore[attr-defined]


@functools.cache
def visible_names(cls: type) -> frozenset[str]:
    """The attribute names generated code may read on a library object of type ``cls``.

    Args:
        cls: a class defined in a ``lan2cb`` module (or a pack's).

    Returns:
        Its dataclass or pydantic fields, plus public functions and properties defined by lan2cb
        (or pack) classes in its MRO (never pydantic's or object's own methods).

    Example:
        names = visible_names(Waypoint)  # {'x', 'y', 'max_speed', 'point'}
    """
    names: set[str] = set()
    if is_dataclass(cls):
        names.update(f.name for f in fields(cls))
    if issubclass(cls, BaseModel):
        names.update(cls.model_fields)
    for base in cls.__mro__:
        if not base.__module__.startswith(("lan2cb.", PACK_MODULE_PREFIX)):
            continue
        for name, value in vars(base).items():
            if name.startswith(("_", "model_")):
                continue
            if (
                inspect.isfunction(value)
                or isinstance(value, property)
                or hasattr(value, "__set_name__")
            ):
                names.add(name)
    return frozenset(names)


_PLAIN = (bool, int, float, str, type(None))
_PLAIN_TYPES = frozenset(_PLAIN)


def sanitize(value: Any) -> Any:
    """Turn a library result into something safe to hand to generated code.

    Args:
        value: what a library function returned.

    Returns:
        Plain data (numbers, strings, None, tuples, lists, dicts, sets; numpy arrays become lists),
        views unchanged, regions and obstacles as views, commands and other lan2cb objects as
        :class:`LibObject` proxies.

    Raises:
        TypeError: for any other object (shapely geometry, graphs, modules, classes, functions,
            exceptions, pydantic models other than commands...).

    Example:
        goals = sanitize(np.zeros((2, 2)))  # -> [[0.0, 0.0], [0.0, 0.0]]
    """
    t = type(value)
    if t in _PLAIN_TYPES:
        return value
    category = _category(t)
    if category == _TUPLE:
        return value if all(type(v) in _PLAIN_TYPES for v in value) else tuple(map(sanitize, value))
    if category == _LIST:
        return [v if type(v) in _PLAIN_TYPES else sanitize(v) for v in value]
    if category == _DICT:
        return {sanitize(k): sanitize(v) for k, v in value.items()}
    if category == _KEEP:
        return value
    if category == _PROXY:
        return LibObject(value)
    if isinstance(value, np.ndarray):
        return sanitize(value.tolist())
    if isinstance(value, np.generic):
        return sanitize(value.item())
    for base in (int, float, str):  # subclasses (IntEnum, ...) become the plain type
        if isinstance(value, base):
            return base(value)
    if isinstance(value, set | frozenset):
        return (set if isinstance(value, set) else frozenset)(sanitize(v) for v in value)
    if isinstance(value, tuple | list):
        return sanitize(list(value) if isinstance(value, list) else tuple(value))
    return _proxy(value)


_TUPLE, _LIST, _DICT, _KEEP, _PROXY, _OTHER = range(6)


@functools.cache
def _category(t: type) -> int:
    """How :func:`sanitize` treats values of exactly type ``t`` (memoised per type)."""
    if t is tuple:
        return _TUPLE
    if t is list:
        return _LIST
    if t is dict:
        return _DICT
    if issubclass(t, _KEPT):
        return _KEEP
    if _proxied(t):
        return _PROXY
    return _OTHER


def _proxied(t: type) -> bool:
    """Whether values of type ``t`` are handed out as :class:`LibObject` proxies: objects of the
    behavior library (waypoints, assignments, planners, commands) and of packs' own classes, but
    never classes, exceptions, or pydantic models other than the (frozen) commands (nor, for
    packs, subclasses of data types: a pack's named tuple is a tuple)."""
    module = t.__module__
    if module.startswith(PACK_MODULE_PREFIX):
        return not issubclass(t, BaseException | type | BaseModel | _DATA_TYPES)
    if not module.startswith("lan2cb.behaviors.") or issubclass(t, BaseException | type):
        return False
    return not issubclass(t, BaseModel) or module == _COMMANDS_MODULE


_DATA_TYPES = tuple | list | dict | set | frozenset | int | float | str


_COMMANDS_MODULE = "lan2cb.behaviors.commands"


def _unwrap_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
    return {k: v if type(v) in _PLAIN_TYPES else unwrap(v) for k, v in kwargs.items()}


def _unwrap_args(args: tuple[Any, ...]) -> tuple[Any, ...]:
    for a in args:
        if type(a) not in _PLAIN_TYPES and not _plain_point(a):
            return tuple(unwrap(v) for v in args)
    return args


def _proxy(value: Any) -> Any:
    cls = type(value)
    if isinstance(value, Region):
        return RegionView(value)
    if isinstance(value, Obstacle | Shaped):
        return ObstacleView(value)
    if _proxied(cls):
        return LibObject(value)
    raise TypeError(f"the library returned a {cls.__name__}, which generated code cannot use")


class ValidationError(ValueError):
    """A library command was given invalid values (pydantic's validation error, as a plain
    ``ValueError`` that carries its message only).

    Example:
        except ValueError as err: reason = str(err)
    """


_SAME_CLASS: frozenset[type[BaseException]] = frozenset(
    {getattr(builtins, name) for name in CATCHABLE_EXCEPTIONS}
    | {MemoryError, Lan2cbError, NoPathError, AllocationError, CommandError, UnknownIdError}
)
"""Exceptions rebuilt as their own class: catchable builtins and library errors whose only state
is their arguments (other exceptions become the nearest of these in their MRO)."""


def clean_error(exc: BaseException) -> Exception:
    """A fresh exception standing for ``exc``, carrying its message and nothing else.

    Args:
        exc: an exception raised by trusted library code.

    Returns:
        A new instance of ``exc``'s class if it is a catchable builtin or a library error, of
        :class:`ValidationError` for pydantic's, else of the nearest such class in its MRO;
        built from ``exc.args`` when they are all plain scalars, else from ``str(exc)``. It has
        no ``__cause__``, ``__context__`` or traceback, and an ``AttributeError`` has no ``obj``
        or ``name``.

    Example:
        raise clean_error(exc)  # outside the except block
    """
    cls = type(exc)
    if isinstance(exc, pydantic_core.ValidationError):
        cls = ValidationError
    else:
        cls = next((c for c in cls.__mro__ if c in _SAME_CLASS), Exception)
    args = exc.args
    if cls is ValidationError or not all(type(a) in _PLAIN_TYPES for a in args):
        args = (exception_text(exc, MAX_ERROR_CHARS),)
    elif any(type(a) is str and len(a) > MAX_ERROR_CHARS for a in args):
        args = tuple(a[:MAX_ERROR_CHARS] if type(a) is str else a for a in args)
    if cls is AttributeError:
        return AttributeError(*args, name=None, obj=None)
    if cls is NameError:
        return NameError(*args, name=None)
    return cls(*args)


def _clean_or_retry(exc: Exception) -> Exception:
    """:func:`clean_error`, or a plain error of the same kind when cleaning itself fails (no
    memory, no stack left): never an exception chained to ``exc``."""
    try:
        return clean_error(exc)
    except (MemoryError, RecursionError) as again:
        kind = type(again)
    return kind()


def _no_attribute(message: str) -> AttributeError:
    """An AttributeError for a proxy: its message only (``name`` and ``obj`` stay None)."""
    return AttributeError(message, name=None, obj=None)


_KEPT = (StateView, ShapeView, ArenaView, RobotView, ObjectView, NodeView, CircleView, LibObject,
         LibFunction, Namespace)  # fmt: skip
"""The views and wrappers: handed out as they are (everything they show is read-only)."""


def unwrap(value: Any) -> Any:
    """Turn what generated code passes to the library back into the trusted objects.

    Args:
        value: an argument from generated code.

    Returns:
        ``state``/``state.world`` -> the (frozen) World, region/obstacle views -> their (frozen)
        models, proxies -> the object they wrap; lists, tuples and dicts unwrapped element-wise;
        the rest (functions of ``lib`` included) unchanged.

    Example:
        world = unwrap(state)
    """
    t = type(value)
    if t in _PLAIN_TYPES:
        return value
    if t is tuple or t is list:
        for v in value:
            if type(v) not in _PLAIN_TYPES and not _plain_point(v):
                return t(unwrap(v) for v in value)
        return value
    if t is dict:
        return {k: unwrap(v) for k, v in value.items()}
    if isinstance(value, StateView):
        return value._scene.world
    if isinstance(value, ShapeView):
        return value._shape
    if isinstance(value, LibObject):
        return value._obj
    return value  # a LibFunction stays wrapped: the library takes no functions


def _plain_point(value: Any) -> bool:
    return type(value) is tuple and all(type(v) in _PLAIN_TYPES for v in value)


def build_lib(packs: Sequence[Any] = ()) -> tuple[Namespace, dict[str, str]]:
    """Build ``lib`` from the behavior library (imported here, before the worker is hardened).

    Args:
        packs: behavior packs, as ``Pack``-like objects (``.name``, ``.module``) or
            ``(name, module)`` pairs: each becomes ``lib.<name>`` (:mod:`.packlib`).

    Returns:
        (the ``lib`` namespace, {sub-library name: import error text} for parts that failed).

    Raises:
        PackError: a pack with a reserved or repeated name, or a member that is not its own
            (:func:`.packlib.pack_members`).

    Example:
        lib, errors = build_lib()
    """
    parts: dict[str, Any] = {}
    errors: dict[str, str] = {}
    for modname, _title in SUBLIBRARIES:
        title = f"lib.{modname}"
        try:
            module = importlib.import_module(f"lan2cb.behaviors.{modname}")
        except Exception as exc:  # a sub-library that fails to import is reported, not fatal
            errors[modname] = f"{type(exc).__name__}: {exc}"
            parts[modname] = make_namespace(title, {}, error=errors[modname])
            continue
        members: dict[str, Any] = {}
        for name, obj in public_members(module):
            full = f"{title}.{name}"
            if inspect.isclass(obj):
                members[name] = LibClass(full, obj, cached=name in CACHED_CONSTRUCTORS)
            elif callable(obj) and modname == "commands" and name in CACHED_COMMANDS:
                members[name] = LibCommand(full, obj)
            elif callable(obj):
                members[name] = LibFunction(full, obj)
            else:
                members[name] = sanitize(obj)
        parts[modname] = make_namespace(title, members)
    parts["math"] = math_namespace("lib.math")
    if packs:
        from .packlib import pack_namespaces

        parts.update(pack_namespaces(packs))
    return make_namespace("lib", parts), errors


def math_namespace(title: str = "math") -> Namespace:
    """Python's ``math`` functions and constants as a read-only namespace.

    Args:
        title: the name used in error messages.

    Returns:
        A namespace with every public ``math`` member.

    Example:
        ns = math_namespace(); ns.hypot(3, 4)
    """
    return make_namespace(title, dict(math_members()))
