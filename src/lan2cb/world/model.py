"""The scene model: arena, robots, objects, regions and obstacles, as pydantic models.

Every model forbids unknown fields, so a typo in a world file is an error rather than a silent
default. Structural checks (types, ranges) live on the fields; checks that need the whole scene
(duplicate ids, a region outside the arena, a robot inside an obstacle) are in :mod:`.checks`.

Units are SI throughout: metres, seconds, radians, metres per second.
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import Annotated, Literal

import numpy as np
import shapely
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.geometry.base import BaseGeometry


def _finite(v: tuple[float, float]) -> tuple[float, float]:
    if not all(math.isfinite(c) for c in v):
        raise ValueError("coordinates must be finite numbers")
    return v


Point = Annotated[tuple[float, float], AfterValidator(_finite)]
"""An (x, y) position in metres."""

PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegativeFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Id = Annotated[int, Field(ge=0)]

CIRCLE_SEGMENTS = 64
"""Number of segments shapely uses to approximate a circle (``quad_segs`` = this / 4)."""


class StrictModel(BaseModel):
    """Base model: unknown fields are errors, assignment is validated."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class Circle(StrictModel):
    """A disc: centre (x, y) in metres and radius in metres."""

    center: Point
    radius: PositiveFloat


class Shaped(StrictModel):
    """Something with a shape: exactly one of ``circle`` or ``polygon``.

    Geometry helpers (``contains``, ``distance``, ``centroid``, ``boundary_points``, ``area``) are
    computed with shapely on a cached geometry.
    """

    circle: Circle | None = None
    polygon: list[Point] | None = None

    @model_validator(mode="after")
    def _one_shape(self) -> Shaped:
        if (self.circle is None) == (self.polygon is None):
            raise ValueError("give exactly one of 'circle' or 'polygon'")
        if self.polygon is not None:
            if len(self.polygon) < 3:
                raise ValueError("a polygon needs at least 3 points")
            if not ShapelyPolygon(self.polygon).is_valid:
                raise ValueError("polygon is not simple (its edges cross or it has no area)")
        return self

    @cached_property
    def geometry(self) -> BaseGeometry:
        """The shapely geometry (circles approximated by a 64-gon)."""
        if self.circle is not None:
            return ShapelyPoint(self.circle.center).buffer(
                self.circle.radius, quad_segs=CIRCLE_SEGMENTS // 4
            )
        assert self.polygon is not None
        return shapely.orient_polygons(ShapelyPolygon(self.polygon))

    @property
    def centroid(self) -> tuple[float, float]:
        """Centre of the shape (the circle's centre, the polygon's centroid), metres."""
        if self.circle is not None:
            return self.circle.center
        c = self.geometry.centroid
        return (float(c.x), float(c.y))

    @property
    def area(self) -> float:
        """Area in square metres (exact for circles)."""
        if self.circle is not None:
            return math.pi * self.circle.radius**2
        return float(self.geometry.area)

    def contains(self, point: tuple[float, float]) -> bool:
        """True if ``point`` (x, y) is inside the shape or on its boundary."""
        x, y = point
        if self.circle is not None:
            cx, cy = self.circle.center
            return math.hypot(x - cx, y - cy) <= self.circle.radius + 1e-9
        return bool(self.geometry.covers(ShapelyPoint(x, y)))

    def distance(self, point: tuple[float, float]) -> float:
        """Distance in metres from ``point`` to the shape (0 inside)."""
        x, y = point
        if self.circle is not None:
            cx, cy = self.circle.center
            return max(0.0, math.hypot(x - cx, y - cy) - self.circle.radius)
        return float(self.geometry.distance(ShapelyPoint(x, y)))

    def boundary_points(self, n: int) -> list[tuple[float, float]]:
        """``n`` points evenly spaced along the boundary (counter-clockwise), metres."""
        if n <= 0:
            return []
        if self.circle is not None:
            cx, cy = self.circle.center
            r = self.circle.radius
            angles = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
            return [(cx + r * math.cos(a), cy + r * math.sin(a)) for a in angles]
        ring = self.geometry.exterior
        step = ring.length / n
        return [(float(p.x), float(p.y)) for p in (ring.interpolate(i * step) for i in range(n))]

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of the shape."""
        if self.circle is not None:
            (cx, cy), r = self.circle.center, self.circle.radius
            return (cx - r, cy - r, cx + r, cy + r)
        b = self.geometry.bounds
        return (b[0], b[1], b[2], b[3])


class Arena(StrictModel):
    """The rectangular arena, in metres."""

    xmin: float = Field(allow_inf_nan=False)
    xmax: float = Field(allow_inf_nan=False)
    ymin: float = Field(allow_inf_nan=False)
    ymax: float = Field(allow_inf_nan=False)

    @model_validator(mode="after")
    def _ordered(self) -> Arena:
        if self.xmax <= self.xmin:
            raise ValueError(f"xmax ({self.xmax}) must be greater than xmin ({self.xmin})")
        if self.ymax <= self.ymin:
            raise ValueError(f"ymax ({self.ymax}) must be greater than ymin ({self.ymin})")
        return self

    @property
    def width(self) -> float:
        return self.xmax - self.xmin

    @property
    def height(self) -> float:
        return self.ymax - self.ymin

    @cached_property
    def geometry(self) -> BaseGeometry:
        return shapely.box(self.xmin, self.ymin, self.xmax, self.ymax)

    def contains(self, point: tuple[float, float], margin: float = 0.0) -> bool:
        """True if ``point`` is inside the arena, at least ``margin`` metres from every wall."""
        x, y = point
        return (
            self.xmin + margin <= x <= self.xmax - margin
            and self.ymin + margin <= y <= self.ymax - margin
        )


class Robot(StrictModel):
    """A robot: a disc of ``radius`` with speed and acceleration limits.

    ``kind`` is ``holonomic`` (velocity in any direction) or ``unicycle`` (forward speed and turn
    rate, ``heading`` in radians). ``sensing_radius`` is what it sees, for coverage.
    """

    id: Id
    position: Point
    max_speed: PositiveFloat = 1.0
    max_accel: PositiveFloat = 4.0
    radius: PositiveFloat = 0.15
    kind: Literal["holonomic", "unicycle"] = "holonomic"
    heading: float = Field(default=0.0, allow_inf_nan=False)
    max_turn_rate: PositiveFloat = 4.0
    sensing_radius: PositiveFloat = 0.6
    color: str | None = None


class FleeMotion(StrictModel):
    """How a reactive target flees robots (``motion.flee``)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    radius: PositiveFloat = Field(
        description="Robots whose centre is closer than this (metres) to the target's centre "
        "scare it: it then moves straight away from them (each robot weighted by "
        "1 - distance/radius, so the nearest count most) instead of following its path or "
        "heading for its goal region."
    )
    speed: PositiveFloat = Field(
        description="Speed (m/s) of a fleeing target; it never leaves the arena (it slides "
        "along a wall it is pushed against) and is pushed out of obstacles like any object."
    )


class TargetMotion(StrictModel):
    """How a target object moves: along ``path`` at ``speed``, with a constant ``velocity``
    bouncing off the arena walls, or straight for ``goal_region`` at ``speed``. A path loops
    (``loop``: last point back to the first); otherwise ``at_end`` says what happens at the last
    point: ``reverse`` ping-pongs between the ends, ``stop`` halts there for good (velocity 0).
    A path or goal-region target can also react to robots: it flees robots within
    ``flee.radius`` and is caught (stops for good) by a robot within ``capture_radius``.
    Targets without ``flee`` and ``capture_radius`` ignore robots."""

    path: list[Point] | None = None
    speed: PositiveFloat = 0.5
    loop: bool = True
    at_end: Literal["reverse", "stop"] = Field(
        default="reverse",
        description="With 'loop: false': at the last point of 'path' turn back ('reverse', "
        "ping-pong between the ends) or halt there for good ('stop').",
    )
    velocity: Point | None = None
    goal_region: Id | None = Field(
        default=None,
        description="Instead of a path or velocity: the id of a region the target heads for in a "
        "straight line at 'speed' (no path planning: obstacles only push it aside), aiming at "
        "the region's centroid and waiting there once it arrives.",
    )
    flee: FleeMotion | None = Field(
        default=None,
        description="With a 'path' or 'goal_region': flee robots within 'flee.radius' at "
        "'flee.speed'. When no robot is that close the target goes on: a goal-region target "
        "heads for its region again; a path target walks back at 'speed' to the path point "
        "where it broke off and continues from there.",
    )
    capture_radius: PositiveFloat | None = Field(
        default=None,
        description="With a 'path' or 'goal_region': a robot whose centre comes within this "
        "distance (metres) of the target's centre catches it; a caught target stops for good "
        "(velocity 0 from that tick on, whatever robots do next).",
    )

    @model_validator(mode="after")
    def _one_mode(self) -> TargetMotion:
        modes = [self.path, self.velocity, self.goal_region]
        if sum(m is not None for m in modes) != 1:
            if self.goal_region is None:
                raise ValueError("give exactly one of 'path' or 'velocity'")
            raise ValueError("give exactly one of 'path', 'velocity' or 'goal_region'")
        if self.path is not None and len(self.path) < 2:
            raise ValueError("a path needs at least 2 points")
        if self.velocity is not None and (self.flee is not None or self.capture_radius):
            raise ValueError(
                "'flee' and 'capture_radius' need a 'path' or 'goal_region', not a 'velocity'"
            )
        if self.at_end == "stop":
            if self.path is None:
                raise ValueError("'at_end: stop' needs a 'path'; a 'velocity' target never ends")
            if self.loop:
                raise ValueError(
                    "'at_end: stop' needs 'loop: false': a looping path has no end to stop at"
                )
        return self

    @property
    def reactive(self) -> bool:
        """True when the target reacts to robots or heads for a region (``flee``,
        ``capture_radius`` or ``goal_region`` set)."""
        return (
            self.flee is not None or self.capture_radius is not None or self.goal_region is not None
        )


class WorldObject(StrictModel):
    """An object in the scene.

    ``herdable`` objects behave like sheep (Strombom et al. 2014); ``target`` objects move on their
    own (``motion``); ``static`` objects stay where they are.
    """

    id: Id
    kind: Literal["herdable", "target", "static"]
    position: Point
    color: str = "purple"
    radius: PositiveFloat = 0.1
    motion: TargetMotion | None = None

    @model_validator(mode="after")
    def _motion_for_targets(self) -> WorldObject:
        if self.kind == "target" and self.motion is None:
            raise ValueError("a target needs 'motion' (a path or a velocity)")
        if self.kind != "target" and self.motion is not None:
            raise ValueError(
                f"only targets move on their own; a {self.kind} object has no 'motion'"
            )
        return self


class Region(Shaped):
    """A named region. ``forbidden`` regions are kept free of robots by the safety shield."""

    id: Id
    name: str = ""
    forbidden: bool = False


class Obstacle(Shaped):
    """A solid obstacle: robots and objects never enter it."""

    id: Id


class HerdingParams(StrictModel):
    """Parameters of the Strombom et al. (2014) shepherding model for herdable objects.

    Defaults are the paper's Table 1 values with one model length unit = 0.1 m and one model step =
    0.1 s: interaction distance r_a = 2 units -> 0.2 m, shepherd detection r_s = 65 -> 6.5 m, agent
    speed delta = 1 unit/step -> 1 m/s scaled down to 0.5 m/s so a 1 m/s robot is faster than the flock
    (the paper's shepherd moves at 1.5 delta).
    """

    n_neighbors: int = Field(default=9, ge=1)
    """n: number of nearest neighbours whose local centre of mass attracts an agent."""
    detection_radius: PositiveFloat = 6.5
    """r_s: a robot closer than this alarms the agent (metres)."""
    interaction_radius: PositiveFloat = 0.2
    """r_a: agents closer than this repel each other (metres)."""
    inertia: NonNegativeFloat = 0.5
    """h: weight of the previous heading."""
    attraction: NonNegativeFloat = 1.05
    """c: weight of attraction to the local centre of mass."""
    repulsion_agents: NonNegativeFloat = 2.0
    """rho_a: weight of repulsion from nearby agents."""
    repulsion_robots: NonNegativeFloat = 1.0
    """rho_s: weight of repulsion from robots within r_s."""
    noise: NonNegativeFloat = 0.3
    """e: weight of the random heading component."""
    speed: PositiveFloat = 0.5
    """delta: speed of an alarmed agent (m/s)."""
    graze_probability: float = Field(default=0.05, ge=0, le=1)
    """p: probability, per 0.1 s, that an unalarmed agent takes a grazing step."""
    graze_speed: NonNegativeFloat = 0.1
    """Speed of a grazing step (m/s)."""
    avoid_forbidden: bool = Field(
        default=True,
        description="Herdable objects keep out of forbidden regions: within 'forbidden_radius' of "
        "one an agent is pushed away from it (weight 'repulsion_forbidden') and the part of its "
        "move into the region is dropped, so a flock slides around a pond. false: they walk "
        "into forbidden regions as into open ground.",
    )
    forbidden_radius: PositiveFloat = Field(
        default=0.5,
        description="With 'avoid_forbidden': distance (m) from a forbidden region's edge within "
        "which an agent is repelled by it; farther agents move as without the option.",
    )
    repulsion_forbidden: NonNegativeFloat = Field(
        default=3.0,
        description="rho_f: weight of the unit vector away from the nearest forbidden region "
        "(within 'forbidden_radius'), added to the heading like the other weights.",
    )


class World(StrictModel):
    """A complete scene: arena, time step, robots, objects, regions, obstacles and model settings."""

    arena: Arena
    dt: float = Field(default=0.05, gt=0, le=1.0)
    seed: int = 0
    separation: NonNegativeFloat | None = None
    """Minimum distance between robot centres kept by the shield; default: the sum of the two radii
    plus 0.05 m."""
    coverage_cell: PositiveFloat = 0.1
    """Side of the square cells used to measure coverage of regions (metres)."""
    herding: HerdingParams = Field(default_factory=HerdingParams)
    robots: list[Robot] = Field(min_length=1)
    objects: list[WorldObject] = Field(default_factory=list)
    regions: list[Region] = Field(default_factory=list)
    obstacles: list[Obstacle] = Field(default_factory=list)

    def robot(self, robot_id: int) -> Robot:
        """The robot with this id (KeyError if none)."""
        for r in self.robots:
            if r.id == robot_id:
                return r
        raise KeyError(f"no robot with id {robot_id}")

    def region(self, region_id: int) -> Region:
        """The region with this id (KeyError if none)."""
        for r in self.regions:
            if r.id == region_id:
                return r
        raise KeyError(f"no region with id {region_id}")

    def object(self, object_id: int) -> WorldObject:
        """The object with this id (KeyError if none)."""
        for o in self.objects:
            if o.id == object_id:
                return o
        raise KeyError(f"no object with id {object_id}")

    @property
    def forbidden_regions(self) -> list[Region]:
        return [r for r in self.regions if r.forbidden]

    def min_separation(self, a: Robot, b: Robot) -> float:
        """Minimum centre distance the shield keeps between robots ``a`` and ``b`` (metres)."""
        if self.separation is not None:
            return self.separation
        return a.radius + b.radius + 0.05
