"""Robustness maps: the minimum damping ratio over a grid of operating points."""

from __future__ import annotations

from typing import ClassVar, Optional

from .base import Number, PluginObject, RecordModel, _FlattenedExtras, field


class MapAxis(RecordModel):
    """One axis of a robustness map."""

    name: str = field("axis name")
    set: list[str] = field("the dotted parameter paths it sets")
    values: list[float] = field("the values along the axis (the parameters' units)")


class MapWorst(_FlattenedExtras):
    """The worst point of one loop of a map; its coordinates are stored under the axis names
    beside the two numbers."""

    extras_field: ClassVar[str] = "coordinates"
    extras_schema: ClassVar[dict] = {"type": "number"}
    min_damping_ratio: Number = field("minimum damping ratio over the map, a fraction")
    frequency_hz: Number = field("frequency of that mode, Hz")
    coordinates: dict[str, float] = field("the point, per axis name (the parameters' units)",
                                          {})


class MapVertex(RecordModel):
    """An operating point of the experiment on the map's axes."""

    name: str = field("operating point")
    coordinates: list[float] = field("its value on each axis")


class FailedPoint(RecordModel):
    """A map point without an equilibrium."""

    name: str = field("point name")
    error: str = field("why")


class RobustnessMap(RecordModel):
    """One robustness map: the minimum damping ratio over a 2-D grid of operating points."""

    name: str = field("map name")
    axes: list[MapAxis] = field("the two axes (rows, columns)")
    plant_parameters: PluginObject = field("plant parameters overridden for the map", {})
    n_points: int = field("points of the grid")
    executor: str = field("where the points were evaluated")
    workers: int = field("workers")
    wall_time_s: float = field("wall time, s")
    specification_min_damping_ratio: Number = field("the specification's zeta_0, a fraction")
    min_damping_ratio: dict[str, list[list[Number]]] = field(
        "per loop (open loop, controller labels), the grid of minimum damping ratios "
        "(fractions; null: no equilibrium), row-major")
    least_damped_frequency_hz: dict[str, list[list[Number]]] = field(
        "per loop, the grid of the least-damped mode's frequency, Hz")
    worst: dict[str, Optional[MapWorst]] = field("per loop, the worst point (null: none "
                                                 "evaluated)")
    share_meeting_specification: dict[str, float] = field(
        "per loop, the share of evaluated points meeting the specification, 0-1")
    vertices: list[MapVertex] = field("the experiment's operating points on the axes", [])
    failed_points: list[FailedPoint] = field("points without an equilibrium", [])
