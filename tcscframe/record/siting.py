"""The ranking of candidate actuator sites (docs/siting.md)."""

from __future__ import annotations

from .base import Number, RecordModel, field


class TargetMode(RecordModel):
    """A mode siting looks for actuators and signals for."""

    label: str = field("the mode's label")
    kind: str = field("mode kind")
    frequency_hz: Number = field("frequency, Hz")
    worst_damping_ratio: Number = field("worst open-loop damping ratio over the points, a "
                                        "fraction")
    eigenvalues: list[tuple[float, float]] = field("the mode's eigenvalue at each point "
                                                   "(1/s, rad/s)")


class Site(RecordModel):
    """An actuator input driven from a measured output."""

    input: str = field("plant input (actuator)")
    output: str = field("plant output (measurement)")


class SiteMeasure(Site):
    """The measures of one site for one target mode, worst case over the points."""

    mode: str = field("target mode label")
    controllability: Number = field("geometric controllability, 0-1")
    observability: Number = field("geometric observability, 0-1")
    joint: Number = field("joint measure (product at each point, minimum over the points), 0-1")
    residue: Number = field("smallest |residue| over the points, output units per input "
                            "unit per s")
    residue_angle_deg: Number = field("angle of that residue, degrees")
    worst_point: str = field("operating point of the smallest joint measure")


class Siting(RecordModel):
    """The ranking of candidate sites per target mode (docs/siting.md)."""

    points: list[str] = field("operating points ranked over")
    reach_fraction: float = field("a proposed site reaches this fraction of the best joint "
                                  "measure, 0-1")
    sites_per_mode: int = field("each target mode is covered by up to this many proposed "
                                "sites", 1)
    modes: list[TargetMode] = field("target modes")
    proposed: list[Site] = field("proposed sites")
    unreachable: list[str] = field("target modes no candidate reaches")
    measures: list[SiteMeasure] = field("every site for every target mode")
