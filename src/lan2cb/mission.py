"""Missions: a natural-language description, its world and its limits (DESIGN section 2)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import pydantic
from pydantic import Field

from .behaviors.packs import absolute_spec
from .errors import Problem, ValidationError
from .world.io import problems_from_pydantic, world_from_data
from .world.model import StrictModel, World
from .yamltext import read_yaml


class Limits(StrictModel):
    """Run limits: simulated time and, for LLM runs, calls."""

    max_time: float = Field(default=120.0, gt=0, allow_inf_nan=False)
    """Simulated seconds before the run stops."""
    max_llm_calls: int | None = Field(default=None, ge=1)


class MissionMeta(StrictModel):
    """A mission without its world: id, category (A basic, B advanced code, C advanced), text, limits."""

    id: str
    category: Literal["A", "B", "C"] | None = None
    description: str = ""
    limits: Limits = Field(default_factory=Limits)
    packs: list[str] = Field(default_factory=list)
    """Behavior packs the mission's units use (:mod:`lan2cb.behaviors.packs`): ``.py`` files or
    package folders (relative to the mission's folder in ``mission.yaml``, absolute once loaded)
    or module names."""


class Mission(MissionMeta):
    """A mission: its description, its world and its limits."""

    world: World


def mission_from_data(data: Any, base: Path | None = None) -> Mission:
    """Validate plain data into a :class:`Mission`; ``world`` may be inline or a path (relative to
    ``base``). Raises :class:`ValidationError` with every problem of the mission and its world in
    one pass (the problems of a world file name that file)."""
    if not isinstance(data, dict):
        raise ValidationError(
            [Problem("", "expected a mapping with 'id', 'description' and 'world'")]
        )
    data = dict(data)
    problems: list[Problem] = []
    world: World | None = None
    if "world" not in data:
        problems.append(Problem("world", "required field is missing"))
    else:
        world_data = data.pop("world")
        world_file = (base or Path(".")) / world_data if isinstance(world_data, str) else None
        try:
            if world_file is not None:
                world = world_from_data(read_yaml(world_file))
            else:
                world = world_from_data(world_data, prefix="world")
        except ValidationError as err:
            problems += err.with_file(str(world_file)).problems if world_file else err.problems
    try:
        meta = MissionMeta.model_validate(data)
    except pydantic.ValidationError as err:
        problems += problems_from_pydantic(err)
    if problems or world is None:
        raise ValidationError(problems)
    packs = [absolute_spec(spec, base) for spec in meta.packs]
    return Mission(**{**dict(meta), "packs": packs}, world=world)


def mission_path(path: str | Path) -> Path:
    """The mission.yaml of a mission folder, or the file itself."""
    p = Path(path)
    return p / "mission.yaml" if p.is_dir() else p


def load_mission(path: str | Path) -> Mission:
    """Load a mission folder or mission.yaml with every check ``lan2cb run`` makes; errors name the
    file, the field and the reason."""
    p = mission_path(path)
    data = read_yaml(p)
    try:
        return mission_from_data(data, base=p.parent)
    except ValidationError as err:
        raise ValidationError(
            [x if x.file else Problem(x.path, x.reason, str(p)) for x in err.problems]
        ) from None
