"""Reading and writing worlds: YAML in, validated :class:`World` out, with clear errors."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pydantic
import yaml

from ..errors import Problem, ValidationError
from ..files import read_text
from .checks import check_world
from .model import World


def format_loc(loc: tuple[int | str, ...]) -> str:
    """A pydantic error location as a field path: ``robots[2].max_speed``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif out:
            out += f".{part}"
        else:
            out = str(part)
    return out


def problems_from_pydantic(err: pydantic.ValidationError, prefix: str = "") -> list[Problem]:
    """One :class:`Problem` per pydantic error, with readable reasons."""
    problems = []
    for e in err.errors(include_url=False):
        loc = tuple(p for p in e["loc"] if not (isinstance(p, str) and p.startswith("function-")))
        path = format_loc(loc)
        if prefix:
            path = f"{prefix}.{path}" if path else prefix
        kind = e["type"]
        if kind == "extra_forbidden":
            reason = "unknown field"
        elif kind == "missing":
            reason = "required field is missing"
        else:
            msg = e["msg"].removeprefix("Value error, ").replace("Input should be", "must be")
            got = e.get("input")
            reason = msg if isinstance(got, dict | list) or got is None else f"{msg} (got {got!r})"
        problems.append(Problem(path, reason))
    return problems


def read_yaml(path: str | Path) -> Any:
    """Parse a YAML file; a syntax error becomes a :class:`ValidationError` naming the line."""
    p = Path(path)
    text = read_text(p)
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        reason = getattr(exc, "problem", None) or str(exc)
        raise ValidationError([Problem(where, f"YAML syntax error: {reason}", str(p))]) from None


def world_from_data(data: Any, prefix: str = "") -> World:
    """Validate plain data (as read from YAML or JSON) into a :class:`World`.

    Raises :class:`ValidationError` listing every problem: structural ones first; whole-scene checks
    only run once the structure is sound.
    """
    if not isinstance(data, dict):
        raise ValidationError([Problem(prefix, "expected a mapping with 'arena' and 'robots'")])
    try:
        world = World.model_validate(data)
    except pydantic.ValidationError as err:
        raise ValidationError(problems_from_pydantic(err, prefix)) from None
    problems = check_world(world)
    if problems:
        if prefix:
            problems = [
                Problem(f"{prefix}.{p.path}" if p.path else prefix, p.reason) for p in problems
            ]
        raise ValidationError(problems)
    return world


def load_world(path: str | Path) -> World:
    """Load and validate a world from a YAML file.

    The file is either a world (``arena``, ``robots``, ...) or a mission with a ``world`` key holding
    the world inline or the path of a world file (relative to the mission file).

    Raises :class:`~lan2cb.errors.ValidationError` naming the file, the field path and the reason of
    every problem.
    """
    p = Path(path)
    if p.is_dir():
        p = p / "mission.yaml"
    data = read_yaml(p)
    try:
        if isinstance(data, dict) and "world" in data and "arena" not in data:
            inner = data["world"]
            if isinstance(inner, str):
                return load_world(p.parent / inner)
            return world_from_data(inner, prefix="world")
        return world_from_data(data)
    except ValidationError as err:
        if err.problems and err.problems[0].file:
            raise
        raise err.with_file(str(p)) from None


def world_to_data(world: World) -> dict[str, Any]:
    """The world as plain JSON-able data (defaults included, ``None`` fields left out)."""
    return world.model_dump(mode="json", exclude_none=True)


def save_world(world: World, path: str | Path) -> None:
    """Write ``world`` as YAML; :func:`load_world` reads it back to an equal world."""
    Path(path).write_text(yaml.safe_dump(world_to_data(world), sort_keys=False), encoding="utf-8")


def world_json_schema() -> dict[str, Any]:
    """The JSON Schema of world files."""
    schema = World.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "lan2cb world"
    return schema


def world_json_schema_text() -> str:
    return json.dumps(world_json_schema(), indent=2)
