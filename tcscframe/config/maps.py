"""The specification of robustness maps: an experiment's ``maps:`` list, and its phase-two
checks (the stage is :mod:`tcscframe.run.maps`, the figure
:func:`tcscframe.report.figures.map_figure`, the report section
:func:`tcscframe.report.content.map_section`).

YAML::

    maps:
      - name: loads
        grid:                                   # exactly two axes (tcscframe.config.grids)
          L7: {set: [loads.L7.p, loads.L7.q], from: 0.85, to: 1.15, num: 21, unset: 1.0}
          L9: {set: [loads.L9.p, loads.L9.q], from: 0.85, to: 1.15, num: 21, unset: 1.0}
        plant_parameters: {variant: full}       # overrides for the map's model
        controllers: [full, reduced]            # default: every controller of the run
"""

from __future__ import annotations

from typing import Any

from pydantic import Field, ValidationError, field_validator

from ..interfaces import StrictParameters
from ..yamlio import line_of
from .grids import GridAxis, grid_points


class MapSpec(StrictParameters):
    """One robustness map of an experiment."""

    name: str
    grid: dict[str, GridAxis]
    parameters: dict[str, Any] = Field(default_factory=dict,
                                       description="operating-point parameters shared by the grid")
    plant_parameters: dict[str, Any] = Field(default_factory=dict,
                                             description="overrides of the plant's parameters")
    controllers: list[str] | None = Field(None, description="labels (full, reduced, "
                                          "reduced:NAME); default every controller of the run")

    @field_validator("grid")
    @classmethod
    def _two_axes(cls, grid):
        if len(grid) != 2:
            raise ValueError(f"a map has exactly two axes (got {len(grid)})")
        return grid

    def points(self) -> list[dict]:
        return grid_points(self.grid, None, self.parameters)

    def first_point(self) -> dict:
        """The grid's first point, without expanding the grid (a map of 10^6 points would
        take seconds and a gigabyte to expand only for its first point to be checked)."""
        first = {name: axis.model_copy(update={"values": [axis.points()[0]], "start": None,
                                               "stop": None, "num": None})
                 for name, axis in self.grid.items()}
        return grid_points(first, None, self.parameters)[0]

    @property
    def shape(self) -> tuple[int, int]:
        a, b = self.grid.values()
        return len(a.points()), len(b.points())


def map_point_issues(experiment, op_model, file, lines) -> list[tuple]:
    """Phase-two check of the maps' grids: one generated point's parameters against the
    plant's ``OperatingPointParameters`` (all points share the keys, only values differ)."""
    issues = []
    for index, spec in enumerate(experiment.maps):
        where = ("maps", index, "grid")
        try:
            op_model.model_validate(spec.first_point()["parameters"])
        except ValidationError as exc:
            for error in exc.errors():
                issues.append((file, line_of(lines, where), ".".join(map(str, where)),
                               f"{'.'.join(map(str, error['loc']))}: {error['msg']}"))
        except ValueError as exc:
            issues.append((file, line_of(lines, where), ".".join(map(str, where)), str(exc)))
        if spec.controllers is not None:
            allowed = {"full", "reduced"} | {f"reduced:{n}" for n in (
                experiment.reduction.compare if experiment.reduction else [])}
            for k, label in enumerate(spec.controllers):
                if label not in allowed:
                    issues.append((file, line_of(lines, ("maps", index, "controllers", k)),
                                   f"maps.{index}.controllers.{k}",
                                   f"unknown controller {label!r}; one of {sorted(allowed)}"))
    if experiment.maps and experiment.plant is None:
        issues.append((file, line_of(lines, ("maps",)), "maps", "'maps' needs a 'plant'"))
    return issues
