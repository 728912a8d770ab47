"""Behavior packs inside ``lib``: ``lib.<pack>.<member>`` for the public members of a pack.

A pack (:mod:`lan2cb.behaviors.packs`) is trusted code, like the behavior library, and generated
code gets it through the same kind of wrappers (:mod:`.library`):

* ``lib.<pack>`` is a read-only namespace holding exactly what
  :func:`lan2cb.behaviors.knowledge.public_members` lists for the pack's module (its ``__all__``,
  else its own public functions and classes), so the knowledge base and ``lib`` agree. Every
  member must be the pack's own: a function or class defined in the pack's module (or one of its
  submodules), or a plain constant. A module, or a function or class from elsewhere (``os``,
  ``math.hypot``, a ``functools.partial``...) named in ``__all__`` is refused when ``lib`` is
  built (:class:`~lan2cb.behaviors.packs.PackError`, on the host before the worker starts, and
  again in the worker). Nothing else of the pack's module is reachable: not the module, its
  globals or what it imported, and the wrappers hide the functions they hold (their attributes
  start with ``_``, which the gate forbids).
* Functions are :class:`PackFunction` and classes :class:`PackClass` (never cached). Arguments
  are unwrapped as for the library (``state`` -> the frozen World, views -> their models, proxies
  -> their objects; note that ``state`` therefore stands for the static world only); an error a
  member raises reaches the unit as a fresh, catchable exception built from its message
  (:func:`.library.clean_error`).
* Results must be data (:func:`pack_result`): plain values, tuples, lists, dicts, sets, numeric
  numpy arrays and scalars, views, library objects, and instances of the pack's own classes.
  Anything else (a generator, a file, a module, a function, an object of a foreign class, a numpy
  array of Python objects, a list that contains itself, data nested more than
  :data:`MAX_PACK_DEPTH` levels or holding more than :data:`MAX_PACK_ITEMS` values) is never
  handed out: the call raises ``TypeError("lib.patterns.bad returned a generator, not data")``
  in the unit, which faults the unit unless it catches it; the worker is unaffected.
* Instances of the pack's own classes (defined in a module ``lan2cb_pack_<name>...``, where the
  worker imports packs) are handed out as read-only :class:`.library.LibObject` proxies, exactly
  like library objects: their dataclass fields, public instance attributes, properties and the
  public methods defined by the pack's classes; methods come back as :class:`PackFunction`,
  attribute values through :func:`pack_result`, and a callable attribute must be the pack's (or
  the library's) own. Exceptions, classes and pydantic models are not proxied (as for the
  library). A pack object's methods may change it: whether units can share state through an
  object a pack keeps (a module-level instance) is the pack author's choice.

A pack that calls back a function the unit passed it hands that function whatever it passes it
(unwrapped objects included): packs should call units' functions with plain data only.
"""

from __future__ import annotations

import inspect
import io
from collections.abc import Iterable
from types import ModuleType
from typing import Any

import numpy as np
from pydantic import BaseModel

from ..behaviors.knowledge import public_members
from ..behaviors.packs import MODULE_PREFIX, PackError, check_name
from .library import (
    _KEEP,
    _PLAIN_TYPES,
    _PROXY,
    LibClass,
    LibFunction,
    LibObject,
    Namespace,
    _category,
    _clean_or_retry,
    _unwrap_args,
    _unwrap_kwargs,
    make_namespace,
    sanitize,
)

MAX_PACK_ITEMS = 200_000
"""Most values (containers and their elements, array elements) one pack result may hold."""
MAX_PACK_DEPTH = 100
"""Deepest nesting of containers a pack result may have."""
_LIBRARY_MODULE = "lan2cb.behaviors."


class PackFunction(LibFunction):
    """A pack's function (or a pack object's method) as generated code sees it: call it, nothing
    else. Like :class:`.library.LibFunction`, but the result must be data (:func:`pack_result`).

    Args:
        name: its name in messages, e.g. ``lib.patterns.spiral``.
        fn: the trusted function.

    Example:
        spiral = PackFunction("lib.patterns.spiral", module.spiral); points = spiral((0, 0), 3)
    """

    __slots__ = ()

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        # As in LibFunction: neither the unwrapped arguments nor the raw result are bound to a
        # local of this frame (it is in the traceback of the error a unit catches).
        try:
            if kwargs:
                return pack_result(
                    self._name, self._fn(*_unwrap_args(args), **_unwrap_kwargs(kwargs))
                )
            return pack_result(self._name, self._fn(*_unwrap_args(args)))
        except Exception as exc:
            error = _clean_or_retry(exc)
        raise error


class PackClass(PackFunction, LibClass):
    """A pack's class: calling it builds an instance (never cached) and returns what
    :func:`pack_result` makes of it (a read-only proxy for the pack's own classes).

    Args:
        name: its name in messages, e.g. ``lib.patterns.Spiral``.
        cls: the trusted class.

    Example:
        spiral = lib.patterns.Spiral((0, 0), turns=3); spiral.points(10)
    """

    __slots__ = ()

    def __init__(self, name: str, cls: type) -> None:
        LibClass.__init__(self, name, cls, cached=False)  # called as a PackFunction


def pack_members(name: str, module: ModuleType) -> list[tuple[str, Any]]:
    """The members ``lib.<name>`` offers, each checked to be the pack's own.

    Args:
        name: the pack's name in ``lib``.
        module: the imported pack.

    Returns:
        ``(member name, object)`` pairs, as :func:`~lan2cb.behaviors.knowledge.public_members`
        lists them (sorted by name).

    Raises:
        PackError: a reserved or bad pack name, or a member that is a module, a function or class
            from another module, a name starting with ``_``, a name in ``__all__`` the module
            lacks, or a constant that is not data.

    Example:
        members = pack_members("patterns", module)
    """
    where = f"pack {name!r}"
    check_name(name, where)
    own = module.__name__
    try:
        members = public_members(module)
    except AttributeError as exc:
        raise PackError(f"{where}: __all__ names a member the module lacks ({exc})") from None
    for member, obj in members:
        if not isinstance(member, str) or not member.isidentifier() or member.startswith("_"):
            raise PackError(
                f"{where}: member {member!r} in __all__ cannot be used "
                "(names must be identifiers not starting with '_')"
            )
        if isinstance(obj, ModuleType):
            raise PackError(
                f"{where}: {member} is a module ({obj.__name__}); a pack offers only its own "
                "functions, classes and constants"
            )
        if inspect.isclass(obj) or callable(obj):
            if not _belongs(obj, own):
                origin = getattr(obj, "__module__", None) or "elsewhere"
                raise PackError(
                    f"{where}: {member} is {describe(obj)} from {origin}, not the pack's own; "
                    "define a function in the pack that uses it"
                )
            continue
        try:
            pack_result(f"lib.{name}.{member}", obj)
        except TypeError as exc:
            raise PackError(f"{where}: constant {member}: {exc}") from None
    return members


def pack_namespace(name: str, module: ModuleType) -> Namespace:
    """``lib.<name>``: a read-only namespace over the pack's checked members.

    Args:
        name: the pack's name in ``lib``.
        module: the imported pack (in the worker: ``lan2cb_pack_<name>``).

    Returns:
        The namespace (functions as :class:`PackFunction`, classes as :class:`PackClass`,
        constants as data).

    Raises:
        PackError: see :func:`pack_members`.

    Example:
        lib_patterns = pack_namespace("patterns", module)
    """
    title = f"lib.{name}"
    members: dict[str, Any] = {}
    for member, obj in pack_members(name, module):
        full = f"{title}.{member}"
        if inspect.isclass(obj):
            members[member] = PackClass(full, obj)
        elif callable(obj):
            members[member] = PackFunction(full, obj)
        else:
            members[member] = _constant(full, obj)
    return make_namespace(title, members)


def _constant(name: str, value: Any) -> Any:
    """A pack's constant as a namespace member: immutable data as it is, anything else (a list,
    a dict...) as a property that hands every reader a fresh copy (units share no state)."""
    data = pack_result(name, value)
    if _immutable(data):
        return data
    return property(lambda _namespace: pack_result(name, data), doc=f"{name} (a fresh copy)")


def _immutable(value: Any) -> bool:
    t = type(value)
    if t in _PLAIN_TYPES or t is LibObject:
        return True
    return (t is tuple or t is frozenset) and all(map(_immutable, value))


def pack_namespaces(packs: Iterable[Any]) -> dict[str, Namespace]:
    """``{name: lib.<name>}`` for ``Pack``-like objects (``.name``, ``.module``) or
    ``(name, module)`` pairs.

    Raises:
        PackError: a reserved or repeated name, or a bad member (:func:`pack_members`).

    Example:
        parts.update(pack_namespaces([("patterns", module)]))
    """
    out: dict[str, Namespace] = {}
    for pack in packs:
        name, module = pack if isinstance(pack, tuple) else (pack.name, pack.module)
        if name in out:
            raise PackError(f"two packs are named {name!r}")
        out[name] = pack_namespace(name, module)
    return out


def pack_attribute(obj: Any, name: str, value: Any) -> Any:
    """Attribute ``name`` (already read: ``value``) of a pack object as generated code sees it.

    Called by :class:`.library.LibObject` for instances of the pack's own classes.

    Raises:
        TypeError: the value is not data, or a callable that is not the pack's or the library's.
    """
    cls = type(obj)
    pack = cls.__module__[len(MODULE_PREFIX) :].split(".", 1)[0]
    full = f"lib.{pack}.{cls.__name__}.{name}"
    if callable(value):
        if _belongs(value, MODULE_PREFIX, prefix=True) or _belongs(
            value, _LIBRARY_MODULE, prefix=True
        ):
            return PackFunction(full, value)
        raise TypeError(f"{full} is {describe(value)}, not one of the pack's own functions")
    return pack_result(full, value)


def _belongs(obj: Any, module: str, prefix: bool = False) -> bool:
    """Whether ``obj`` (a function, class, bound method...) is defined in ``module`` (or a
    submodule; with ``prefix``, any module whose name starts with ``module``)."""
    try:
        name = getattr(obj, "__module__", None)
    except Exception:
        return False
    if not isinstance(name, str):
        return False
    if prefix:
        return name.startswith(module)
    return name == module or name.startswith(module + ".")


def pack_result(name: str, value: Any) -> Any:
    """A pack member's result as generated code may have it (see the module docstring).

    Args:
        name: the member, for the message (``lib.patterns.spiral``).
        value: what it returned.

    Returns:
        Plain data (a fresh copy of the containers), views, and read-only proxies.

    Raises:
        TypeError: ``lib.patterns.bad returned a generator, not data`` (one line), also for a
            container that contains itself, nesting deeper than :data:`MAX_PACK_DEPTH` and more
            than :data:`MAX_PACK_ITEMS` values.

    Example:
        points = pack_result("lib.patterns.spiral", [(0.0, 0.0), (1.0, 0.5)])
    """
    t = type(value)
    if t in _PLAIN_TYPES:
        return value
    if (
        (t is list or t is tuple)
        and len(value) < MAX_PACK_ITEMS
        and all(type(v) in _PLAIN_TYPES for v in value)
    ):  # the common case: one point, a list of numbers
        return list(value) if t is list else value
    return _Converter(name).data(value, 0)


class _Refused(Exception):
    """Raised inside :class:`_Converter`: the one-line reason."""


class _Converter:
    """Converts one pack result, counting values and watching depth and cycles."""

    __slots__ = ("items", "name", "open", "path")

    def __init__(self, name: str) -> None:
        self.name = name
        self.items = 0
        self.open: set[int] = set()  # ids of the containers being converted (for cycles)
        self.path: list[str] = []

    def data(self, value: Any, depth: int) -> Any:
        try:
            return self.convert(value, depth)
        except _Refused as refused:
            reason = str(refused)
        raise TypeError(reason)

    def refuse(self, what: str) -> _Refused:
        where = f" (at {''.join(self.path)})" if self.path else ""
        return _Refused(f"{self.name} returned {what}{where}, not data")

    def too_much(self, what: str = "") -> _Refused:
        held = f"{what}; " if what else ""
        return _Refused(
            f"{self.name} returned too much data ({held}at most {MAX_PACK_ITEMS} values in all)"
        )

    def convert(self, value: Any, depth: int) -> Any:
        t = type(value)
        self.items += 1
        if t in _PLAIN_TYPES:
            return value
        if self.items > MAX_PACK_ITEMS:
            raise self.too_much()
        category = _category(t)
        if category in (_KEEP, _PROXY):
            return sanitize(value)
        if isinstance(value, np.ndarray):
            if value.dtype.hasobject:
                raise self.refuse("a numpy array of Python objects (dtype object)")
            self.items += value.size
            if self.items > MAX_PACK_ITEMS:
                raise self.too_much(f"an array of {value.size} values")
            return sanitize(value)
        if isinstance(value, np.generic):
            return self.convert(value.item(), depth)
        if isinstance(value, bool | int | float | str):
            return sanitize(value)  # IntEnum, str subclasses...: the plain type
        if isinstance(value, tuple | list | dict | set | frozenset):
            if depth >= MAX_PACK_DEPTH:
                raise _Refused(
                    f"{self.name} returned data nested more than {MAX_PACK_DEPTH} levels deep"
                )
            key = id(value)
            if key in self.open:
                raise self.refuse(f"a {_kind(value)} that contains itself")
            self.open.add(key)
            try:
                return self.container(value, depth + 1)
            finally:
                self.open.discard(key)
        try:
            return sanitize(value)  # regions and obstacles become views
        except TypeError:
            pass
        raise self.refuse(describe(value))

    def container(self, value: Any, depth: int) -> Any:
        if self.items + len(value) > MAX_PACK_ITEMS:
            raise self.too_much(f"a {_kind(value)} of {len(value)} values")
        path = self.path
        if isinstance(value, dict):
            out = {}
            for k, v in value.items():
                path.append("(a key)")
                ck = self.convert(k, depth)
                path[-1] = f"[{k!r:.40}]" if type(k) in _PLAIN_TYPES else "[...]"
                out[ck] = self.convert(v, depth)
                path.pop()
            return out
        items = []
        for i, v in enumerate(value):
            t = type(v)
            if t in _PLAIN_TYPES or (t is tuple and all(type(x) in _PLAIN_TYPES for x in v)):
                items.append(v)  # fast: a number, a point
                self.items += 1 if t is not tuple else 1 + len(v)
                if self.items > MAX_PACK_ITEMS:
                    raise self.too_much()
                continue
            path.append(f"[{i}]" if isinstance(value, tuple | list) else "{...}")
            items.append(self.convert(v, depth))
            path.pop()
        if isinstance(value, tuple):
            return tuple(items)
        if isinstance(value, list):
            return items
        return (frozenset if isinstance(value, frozenset) else set)(items)


def _kind(value: Any) -> str:
    for kind in (dict, list, tuple, set, frozenset):
        if isinstance(value, kind):
            return kind.__name__
    return type(value).__name__


def describe(value: Any) -> str:
    """What a value is, in a few words: ``a generator``, ``a module (os)``, ``an open file``...

    Never raises (``an object`` when even that cannot be told).
    """
    try:
        return _describe(value)
    except Exception:
        return "an object"


def _describe(value: Any) -> str:
    if inspect.isgenerator(value):
        return "a generator"
    if inspect.iscoroutine(value):
        return "a coroutine"
    if inspect.isasyncgen(value):
        return "an async generator"
    if isinstance(value, ModuleType):
        return f"a module ({str(value.__name__)[:60]})"
    if isinstance(value, io.IOBase):
        return "a closed file" if value.closed else "an open file"
    if inspect.isclass(value):
        return f"a class ({str(value.__qualname__)[:60]})"
    if isinstance(value, BaseException):
        return f"an exception ({type(value).__name__})"
    if isinstance(value, BaseModel):
        return f"a pydantic model ({type(value).__name__})"
    if inspect.isfunction(value) or inspect.ismethod(value) or inspect.isbuiltin(value):
        qualname = str(getattr(value, "__qualname__", "?"))[:60]
        return "a function (a lambda)" if qualname.endswith("<lambda>") else "a function"
    if callable(value):
        return f"a callable {type(value).__name__}"
    if hasattr(type(value), "__next__"):
        return f"an iterator ({type(value).__name__})"
    return f"an object of class {str(type(value).__qualname__)[:60]}"
