"""What generated code may name: the safe builtins, the catchable exceptions and ``math``.

The gate (:mod:`.gate`) and the worker (:mod:`.worker`) both read these tables, so a name the gate
accepts is exactly a name the worker provides. Nothing here imports the behavior library.
"""

from __future__ import annotations

import builtins
import math
from types import MappingProxyType
from typing import Any

from ..errors import AllocationError, Lan2cbError, NoPathError

SAFE_FUNCTIONS: tuple[str, ...] = (
    "abs",
    "all",
    "any",
    "bool",
    "callable",
    "chr",
    "dict",
    "divmod",
    "enumerate",
    "filter",
    "float",
    "frozenset",
    "int",
    "isinstance",
    "iter",
    "len",
    "list",
    "map",
    "max",
    "min",
    "next",
    "ord",
    "pow",
    "range",
    "repr",
    "reversed",
    "round",
    "set",
    "slice",
    "sorted",
    "str",
    "sum",
    "tuple",
    "zip",
)
"""Builtin functions and types generated code may call (Python's own, unchanged)."""

CATCHABLE_EXCEPTIONS: tuple[str, ...] = (
    "ArithmeticError",
    "AssertionError",
    "AttributeError",
    "Exception",
    "IndexError",
    "KeyError",
    "LookupError",
    "NameError",
    "NotImplementedError",
    "OverflowError",
    "RecursionError",
    "RuntimeError",
    "StopIteration",
    "TypeError",
    "ValueError",
    "ZeroDivisionError",
)
"""Builtin exceptions generated code may raise and catch (all derive from ``Exception``)."""

LIBRARY_EXCEPTIONS: dict[str, type[Exception]] = {
    "AllocationError": AllocationError,
    "Lan2cbError": Lan2cbError,
    "NoPathError": NoPathError,
}
"""Errors the behavior library raises, available by name so code can catch them."""

MATH_NAMES: tuple[str, ...] = tuple(sorted(n for n in dir(math) if not n.startswith("_")))
"""Every public name of Python's ``math`` module (functions and constants), offered as ``math.*``."""

EXTRA_GLOBALS: tuple[str, ...] = ("math",)
"""Global names besides the builtins: the read-only ``math`` namespace."""


def builtin_names() -> frozenset[str]:
    """Every name a unit may read without defining it: builtins, exceptions, ``math``.

    Returns:
        The set of names (``True``/``False``/``None`` are keywords and not included).

    Example:
        ok = "sorted" in builtin_names()
    """
    return frozenset(SAFE_FUNCTIONS + CATCHABLE_EXCEPTIONS + tuple(LIBRARY_EXCEPTIONS)) | frozenset(
        EXTRA_GLOBALS
    )


def catchable_names() -> frozenset[str]:
    """Exception names an ``except`` clause may use.

    Returns:
        The builtin catchable exceptions plus the library's errors.

    Example:
        assert "NoPathError" in catchable_names()
    """
    return frozenset(CATCHABLE_EXCEPTIONS) | frozenset(LIBRARY_EXCEPTIONS)


def make_builtins() -> dict[str, Any]:
    """A fresh ``__builtins__`` dict for one unit: only the safe functions and exceptions.

    Returns:
        A new dict mapping each allowed name to the real builtin object (the library errors
        included); ``__import__``, ``open``, ``eval`` and the rest are absent.

    Example:
        namespace = {"__builtins__": make_builtins()}
    """
    table: dict[str, Any] = {n: getattr(builtins, n) for n in SAFE_FUNCTIONS + CATCHABLE_EXCEPTIONS}
    table.update(LIBRARY_EXCEPTIONS)
    return table


def math_members() -> MappingProxyType[str, Any]:
    """The public members of ``math`` as a read-only mapping (functions and constants).

    Returns:
        A mapping proxy from name to the ``math`` function or float constant.

    Example:
        members = math_members(); members["hypot"](3, 4)
    """
    return MappingProxyType({n: getattr(math, n) for n in MATH_NAMES})
