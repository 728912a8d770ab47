"""The world model: arena, robots, objects, regions, obstacles; YAML loading and JSON Schema."""

from .checks import check_world
from .io import load_world, save_world, world_from_data, world_json_schema, world_to_data
from .model import (
    Arena,
    Circle,
    HerdingParams,
    Obstacle,
    Region,
    Robot,
    TargetMotion,
    World,
    WorldObject,
)

__all__ = [
    "Arena",
    "Circle",
    "HerdingParams",
    "Obstacle",
    "Region",
    "Robot",
    "TargetMotion",
    "World",
    "WorldObject",
    "check_world",
    "load_world",
    "save_world",
    "world_from_data",
    "world_json_schema",
    "world_to_data",
]
