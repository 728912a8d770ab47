"""Reading and writing worlds: YAML in (through the bounded loader of :mod:`lan2cb.yamltext`,
re-exported here as :func:`parse_yaml` and :func:`read_yaml`), validated :class:`World` out, with
clear errors."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pydantic
import yaml

from ..errors import Problem, ValidationError
from ..yamltext import parse_yaml, read_yaml
from .checks import SceneParts, check_parts, check_world
from .model import Arena, Obstacle, Region, Robot, StrictModel, World, WorldObject

__all__ = [
    "format_loc",
    "load_world",
    "parse_yaml",
    "problems_from_pydantic",
    "read_yaml",
    "save_world",
    "scene_parts",
    "world_from_data",
    "world_json_schema",
    "world_json_schema_text",
    "world_to_data",
]

_ITEM_MODELS: dict[str, type[StrictModel]] = {
    "robots": Robot,
    "objects": WorldObject,
    "regions": Region,
    "obstacles": Obstacle,
}
"""The model of each item of the world's list fields."""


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


def _valid(model: type[StrictModel], data: Any) -> Any:
    """``data`` validated as ``model``, or None when it has a problem."""
    try:
        return model.model_validate(data)
    except pydantic.ValidationError:
        return None


def scene_parts(data: dict[str, Any]) -> SceneParts:
    """The parts of world data that are sound on their own, for the whole-scene checks.

    Args:
        data: world data that failed validation as a whole.

    Returns:
        The arena if it validates, every robot, object, region and obstacle that validates (with its
        index), and every readable integer ``id`` (for the duplicate check).
    """
    parts = SceneParts(arena=_valid(Arena, data.get("arena")))
    for name, model in _ITEM_MODELS.items():
        items = data.get(name)
        if not isinstance(items, list):
            continue
        sound = [(i, _valid(model, item)) for i, item in enumerate(items)]
        setattr(parts, name, [(i, item) for i, item in sound if item is not None])
        ids = []
        for (i, item), raw in zip(sound, items, strict=True):
            ident = (
                item.id if item is not None else raw.get("id") if isinstance(raw, dict) else None
            )
            if isinstance(ident, int) and not isinstance(ident, bool):
                ids.append((i, ident))
        parts.ids[name] = ids
    return parts


def _prefixed(problems: list[Problem], prefix: str) -> list[Problem]:
    if not prefix:
        return problems
    return [Problem(f"{prefix}.{p.path}" if p.path else prefix, p.reason) for p in problems]


def world_from_data(data: Any, prefix: str = "", *, checked: bool = False) -> World:
    """Validate plain data (as read from YAML or JSON) into a :class:`World`.

    Raises :class:`ValidationError` listing every problem in one pass: field problems first, then
    the whole-scene problems (duplicate ids, regions outside the arena, ...) among the parts that
    are sound on their own (see :func:`scene_parts`).

    Args:
        data: the world data.
        prefix: field path prefixed to every problem (``world`` for a mission's inline world).
        checked: the data is a world this program validated already (the sandbox worker's copy
            of the host's world, say): fields are still validated, the whole-scene checks are
            skipped. Never for data from a file, a user or a model.

    Example:
        world = world_from_data(parse_yaml(text))
    """
    if not isinstance(data, dict):
        raise ValidationError([Problem(prefix, "expected a mapping with 'arena' and 'robots'")])
    try:
        world = World.model_validate(data)
    except pydantic.ValidationError as err:
        problems = problems_from_pydantic(err)
        if not checked:
            problems += check_parts(scene_parts(data))
        raise ValidationError(_prefixed(problems, prefix)) from None
    if checked:
        return world
    problems = check_world(world)
    if problems:
        raise ValidationError(_prefixed(problems, prefix))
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
