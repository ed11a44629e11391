"""Operating-point grids: a compact YAML syntax expanded into named operating points.

An entry of ``operating_points`` (or ``validation.operating_points``) may be a grid instead of a
single point::

    operating_points:
      - name: base
      - grid:
          L7: {set: [loads.L7.p, loads.L7.q], from: 0.9, to: 1.1, num: 3}
          L9: {set: [loads.L9.p, loads.L9.q], values: [0.9, 1.1]}
        name: "L7={L7:g}/L9={L9:g}"      # optional; this is the default pattern
        parameters: {}                    # optional; shared by every point of the grid

The grid is the Cartesian product of its axes (first axis slowest). Each axis is a range
``{from, to, num}`` (inclusive, ``numpy.linspace``), an explicit ``values`` list, or a bare list;
``set`` names the dotted paths into the plant's operating-point parameters that take the axis
value (default: the axis name itself, e.g. ``loads.L7.p``). Explicit points and grids mix freely.
Expansion happens before the experiment is validated, so a generated point is checked like a
written one, and its errors point at the grid's line. Robustness maps
(:mod:`tcscframe.config.maps`) reuse :class:`GridAxis`.
"""

from __future__ import annotations

import copy
import itertools
from typing import Any

import numpy as np
from pydantic import ConfigDict, Field, ValidationError, model_validator

from tcscframe.errors import ConfigurationError
from tcscframe.interfaces import StrictParameters
from tcscframe.yamlio import line_of

#: the operating-point lists where grids are allowed
GRID_LISTS = (("operating_points",), ("validation", "operating_points"))
#: the largest grid expanded into an experiment (a map of 10^4 points is a map, not a polytope)
MAX_GRID_POINTS = 100_000


class GridAxis(StrictParameters):
    """One axis of a grid: a range ``{from, to, num}`` or explicit ``values``; ``set`` are the
    dotted parameter paths the value goes to (default: the axis name); ``unset`` is the value a
    point that does not give the parameter has (used to place design vertices on a map)."""

    model_config = ConfigDict(populate_by_name=True)  # merged with the strict base's

    set: list[str] = Field(default_factory=list)
    start: float | None = Field(None, alias="from")
    stop: float | None = Field(None, alias="to")
    num: int | None = Field(None, ge=1, le=10_000)
    values: list[float] | None = Field(None, min_length=1)
    unset: float | None = None

    @model_validator(mode="before")
    @classmethod
    def _bare_list(cls, data):
        if isinstance(data, (list, tuple)):
            return {"values": list(data)}
        if isinstance(data, str):
            # a scalar parameter path would be a frequent slip: a grid axis is a mapping or list
            raise ValueError("a grid axis is {from, to, num}, {values: [...]} or a list")
        if isinstance(data, dict) and isinstance(data.get("set"), str):
            data = {**data, "set": [data["set"]]}
        return data

    @model_validator(mode="after")
    def _one_form(self):
        ranged = (self.start, self.stop, self.num)
        if self.values is not None and any(v is not None for v in ranged):
            raise ValueError("give either {from, to, num} or values, not both")
        if self.values is None and any(v is None for v in ranged):
            missing = [k for k, v in zip(("from", "to", "num"), ranged) if v is None]
            raise ValueError(f"a range needs from, to and num (missing: {', '.join(missing)})")
        return self

    def points(self) -> list[float]:
        """The axis values, in order."""
        if self.values is not None:
            return [float(v) for v in self.values]
        return [float(v) for v in np.linspace(self.start, self.stop, self.num)]

    def paths(self, name: str) -> list[str]:
        return list(self.set) or [name]


class GridSpec(StrictParameters):
    """A grid entry of an operating-point list."""

    grid: dict[str, GridAxis] = Field(min_length=1)
    name: str | None = Field(None, description="str.format pattern over the axis names")
    parameters: dict[str, Any] = Field(default_factory=dict)


def set_dotted(target: dict, path: str, value) -> None:
    """Set ``target[a][b][c] = value`` for ``path = "a.b.c"``, creating mappings on the way."""
    keys = path.split(".")
    node = target
    for key in keys[:-1]:
        child = node.get(key)
        if not isinstance(child, dict):
            child = node[key] = {}
        node = child
    node[keys[-1]] = value


def get_dotted(source: dict, path: str, default=None):
    node = source
    for key in path.split("."):
        if not isinstance(node, dict) or key not in node:
            return default
        node = node[key]
    return node


def default_name(axes: dict[str, GridAxis]) -> str:
    return "/".join(f"{name}={{{name}:g}}" for name in axes)


def grid_points(axes: dict[str, GridAxis], pattern: str | None = None,
                common: dict | None = None) -> list[dict]:
    """The operating points ``{"name", "parameters"}`` of a product grid (first axis slowest).

    Raises
    ------
    ValueError
        When the name pattern refers to an unknown axis or does not make the names unique.
    """
    names = list(axes)
    pattern = pattern or default_name(axes)
    points = []
    for combination in itertools.product(*(axes[n].points() for n in names)):
        values = dict(zip(names, combination))
        parameters = copy.deepcopy(common or {})
        for name, value in values.items():
            for path in axes[name].paths(name):
                set_dotted(parameters, path, value)
        try:
            label = pattern.format(**values)
        except (KeyError, IndexError, ValueError) as exc:
            raise ValueError(f"name pattern {pattern!r}: {exc!r} (axes: {', '.join(names)})"
                             ) from None
        points.append({"name": label, "parameters": parameters})
    labels = [p["name"] for p in points]
    if len(set(labels)) != len(labels):
        raise ValueError(f"name pattern {pattern!r} gives repeated names (e.g. {labels[0]!r}); "
                         "use a format with more digits")
    return points


def _issues(exc: ValidationError, file, lines, prefix):
    out = []
    for error in exc.errors():
        loc = prefix + tuple(p for p in error["loc"] if p != "function-before")
        message = ("unknown key (not allowed here)" if error["type"] == "extra_forbidden"
                   else error["msg"])
        out.append((file, line_of(lines, loc), ".".join(map(str, loc)), message))
    return out


def _remap(lines, old_prefix: tuple, new_prefix: tuple, out: dict) -> None:
    n = len(old_prefix)
    for key, line in lines.items():
        if key[:n] == old_prefix:
            out[new_prefix + key[n:]] = line


def expand_grids(data: Any, lines: dict[tuple, int], file: str):
    """Expand every grid entry of the experiment's operating-point lists in place of the entry.

    Returns ``(data, lines)``: a new document (``data`` is not modified) and a line map in which
    every generated point and its keys carry the line of the grid that made it.

    Raises
    ------
    ConfigurationError
        For a malformed grid, with the grid's file and line.
    """
    if not isinstance(data, dict):
        return data, lines
    issues, new_lines, data = [], dict(lines), copy.deepcopy(data)
    for list_path in GRID_LISTS:
        parent = data
        for key in list_path[:-1]:
            parent = parent.get(key) if isinstance(parent, dict) else None
        if not isinstance(parent, dict) or not isinstance(parent.get(list_path[-1]), list):
            continue
        entries = parent[list_path[-1]]
        if not any(isinstance(e, dict) and "grid" in e for e in entries):
            continue
        expanded = []
        for k in [key for key in new_lines if key[:len(list_path)] == list_path
                  and len(key) > len(list_path)]:
            del new_lines[k]
        for index, entry in enumerate(entries):
            old = list_path + (index,)
            if not (isinstance(entry, dict) and "grid" in entry):
                _remap(lines, old, list_path + (len(expanded),), new_lines)
                expanded.append(entry)
                continue
            try:
                spec = GridSpec.model_validate(entry)
                points = grid_points(spec.grid, spec.name, spec.parameters)
            except ValidationError as exc:
                issues.extend(_issues(exc, file, lines, old))
                continue
            except ValueError as exc:
                issues.append((file, line_of(lines, old + ("name",)),
                               ".".join(map(str, old)), str(exc)))
                continue
            if len(expanded) + len(points) > MAX_GRID_POINTS:
                issues.append((file, line_of(lines, old), ".".join(map(str, old)),
                               f"grid of {len(points)} points exceeds {MAX_GRID_POINTS}"))
                continue
            for point in points:
                new = list_path + (len(expanded),)
                new_lines[new] = new_lines[new + ("name",)] = line_of(lines, old)
                new_lines[new + ("parameters",)] = line_of(lines, old + ("grid",))
                expanded.append(point)
        parent[list_path[-1]] = expanded
    if issues:
        raise ConfigurationError(issues)
    return data, new_lines
