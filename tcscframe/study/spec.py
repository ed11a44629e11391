"""The study file: a base experiment and the axes to vary; its combinations, validated.

::

    name: paper-comparison
    base: kundur-tcsc-2007.yaml        # a path (relative to this file) or an inline experiment
    max_wall_time: 900                 # s per combination (run in a child process, stopped)
    settling_output: Ptie              # simulation output whose settling time is tabulated
    sweeps:                            # the union of these; each a product of its axes
      - label: backends
        axes:
          synthesis.solver: registered # every installed solver backend
      - label: reducers
        axes:
          reduction.name: [balanced-truncation, residualisation]
          reduction.order: [3, 4, 5, 6, 7, 8]
      - label: synthesisers
        axes:
          synthesis: {registered: true, exclude: [dstab-lmi]}
      - label: explicit
        combinations:                  # an explicit list: each a mapping path -> value
          - {synthesis.specification.min_damping_ratio: 0.08, reduction: null}

``axes`` / ``combinations`` may also be given at the top level (one sweep). ``changes`` (at the
top level and in a sweep) are ``path: value`` pairs applied to every combination before its axis
values, e.g. ``{reduction.compare: [], outputs.figures: false}``; they are not table columns. An axis path is a
dotted path into the experiment (``synthesis``, ``synthesis.solver``, ``reduction.order``,
``plant.parameters.tcsc_compensation``...) or ``base`` (a list of whole cases). A value replaces
what the base has there, except that a mapping given for a mapping merges key by key at that
level, a plain name given for a plugin section (``synthesis: robust-dstab``) replaces its
``name`` and clears its ``parameters``, and ``null`` removes the section. ``registered`` as an
axis's values means every registered (and installed) plugin of the kind the path names.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import Field, ValidationError, model_validator

from tcscframe.errors import ConfigurationError, TcscframeError
from tcscframe.interfaces import StrictParameters
from tcscframe.yamlio import line_of, load_yaml

#: sections that hold a plugin reference (``{name, parameters}``), and the plugin kind
PLUGIN_SECTIONS = {"plant": "plant", "lineariser": "lineariser", "uncertainty": "uncertainty set",
                   "synthesis": "synthesiser", "reduction": "reducer",
                   "simulation": "simulator", "synthesis.solver": "solver backend",
                   "validation.solver": "solver backend"}
#: the key that holds the options of a solver section (``parameters`` elsewhere)
OPTIONS_KEY = {"synthesis.solver": "options", "validation.solver": "options"}


class Registered(StrictParameters):
    """Every registered plugin of the axis's kind, except ``exclude``."""

    registered: bool = True
    exclude: list[str] = Field(default_factory=list)


class SweepSpec(StrictParameters):
    label: str = ""
    changes: dict[str, Any] = Field(default_factory=dict, description="path -> value applied "
                                    "to every combination of this sweep (before its axes)")
    axes: dict[str, list[Any] | Registered] = Field(default_factory=dict)
    combinations: list[dict[str, Any]] = Field(default_factory=list)

    @model_validator(mode="before")
    @classmethod
    def _registered_word(cls, data):
        if isinstance(data, dict) and isinstance(data.get("axes"), dict):
            data = {**data, "axes": {k: ({"registered": True} if v == "registered" else v)
                                     for k, v in data["axes"].items()}}
        return data

    @model_validator(mode="after")
    def _something(self):
        if not self.axes and not self.combinations:
            raise ValueError("a sweep needs 'axes' or 'combinations'")
        return self


class StudySpec(StrictParameters):
    name: str
    description: str = ""
    base: str | dict[str, Any]
    max_wall_time: float | None = Field(None, gt=0, description="s per combination")
    max_memory_mb: float | None = Field(None, gt=0, description="address space per combination "
                                        "(MiB; RLIMIT_AS of its child process)")
    settling_output: str | None = Field(None, description="simulation output for the settling "
                                        "time (default: the first of simulation.signals)")
    changes: dict[str, Any] = Field(default_factory=dict, description="path -> value applied "
                                    "to every combination (before the sweeps' changes)")
    sweeps: list[SweepSpec] = Field(default_factory=list)
    axes: dict[str, list[Any] | Registered] = Field(default_factory=dict)
    combinations: list[dict[str, Any]] = Field(default_factory=list)

    @model_validator(mode="before")
    @classmethod
    def _registered_word(cls, data):
        return SweepSpec._registered_word(data)

    @model_validator(mode="after")
    def _one_shape(self):
        if self.sweeps and (self.axes or self.combinations):
            raise ValueError("give 'sweeps', or 'axes'/'combinations' at the top level, not both")
        if not self.sweeps and not self.axes and not self.combinations:
            raise ValueError("a study needs 'sweeps', 'axes' or 'combinations'")
        if self.max_memory_mb is not None and self.max_wall_time is None:
            # a child out of address space may spin (a BLAS thread pool that cannot start)
            # rather than fail: the time limit is what stops it for sure
            raise ValueError("max_memory_mb needs max_wall_time too")
        return self

    def all_sweeps(self) -> list[tuple[int | None, SweepSpec]]:
        if self.sweeps:
            return list(enumerate(self.sweeps))
        return [(None, SweepSpec(axes=self.axes, combinations=self.combinations))]


@dataclass(frozen=True)
class Combination:
    """One experiment of a study: where it came from, what it changes, its document."""

    id: str
    sweep: str
    values: dict[str, Any]          # axis path -> value (as written, or the plugin name)
    data: dict[str, Any]            # the full experiment document
    base_path: str                  # the experiment's anchor for relative paths
    digest: str                     # hash of ``data``: what --resume compares
    where: dict[str, tuple] = field(default_factory=dict)  # axis path -> (file, line)
    #: why the combination cannot run (it came from a ``registered`` axis and does not
    #: validate, e.g. a synthesiser with required parameters): it becomes an error row
    invalid: str | None = None


def set_path(document: dict, path: str, value) -> None:
    """Apply one axis value to an experiment document (see the module's rules)."""
    keys = path.split(".")
    node = document
    for key in keys[:-1]:
        if not isinstance(node.get(key), dict):
            node[key] = {}
        node = node[key]
    last = keys[-1]
    if value is None:
        node.pop(last, None)
    elif path in PLUGIN_SECTIONS and isinstance(value, str):
        old = node.get(last) if isinstance(node.get(last), dict) else {}
        params_key = OPTIONS_KEY.get(path, "parameters")
        node[last] = {**{k: v for k, v in old.items() if k != params_key}, "name": value}
    elif isinstance(value, dict) and isinstance(node.get(last), dict):
        node[last] = {**node[last], **copy.deepcopy(value)}
    else:
        node[last] = copy.deepcopy(value)


def label_of(value) -> Any:
    """The short form of an axis value for tables: a plugin section by its name."""
    if isinstance(value, dict) and "name" in value:
        extra = {k: v for k, v in value.items() if k != "name"}
        return value["name"] + (f" {json.dumps(extra, sort_keys=True)}" if extra else "")
    return value


def _registered_names(path: str, spec: Registered, registry) -> list[str]:
    kind = PLUGIN_SECTIONS.get(path.removesuffix(".name"))
    if kind is None:
        raise ValueError(f"'registered' needs a plugin section path ({', '.join(PLUGIN_SECTIONS)})")
    names = [n for n in registry.names(kind) if registry.entry(kind, n).available
             and n not in spec.exclude]
    if not names:
        raise ValueError(f"no installed {kind} besides the excluded ones")
    return names


def digest(data: dict) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:16]


class LoadedStudy:
    """A validated study: its spec, the base document, and every combination."""

    def __init__(self, spec: StudySpec, path: Path, combinations: list[Combination]):
        self.spec, self.path, self.combinations = spec, path, combinations

    @property
    def axis_paths(self) -> list[str]:
        paths = []
        for combination in self.combinations:
            paths += [p for p in combination.values if p not in paths]
        return paths


def _load_base(spec: StudySpec, path: Path, lines):
    if isinstance(spec.base, dict):
        base_lines = {k[1:]: v for k, v in lines.items() if k[:1] == ("base",)}
        return copy.deepcopy(spec.base), base_lines, path
    base_path = Path(spec.base) if Path(spec.base).is_absolute() else path.parent / spec.base
    data, base_lines = load_yaml(base_path)
    return data, base_lines, base_path


def _expand(spec: StudySpec, path: Path, lines, registry) -> list[tuple]:
    """``(sweep label, changes, values, where)`` for every combination, in order;
    ``changes`` is the study's and the sweep's ``(values, where)``."""
    out, issues, file = [], [], str(path)
    for index, sweep in spec.all_sweeps():
        prefix = ("sweeps", index) if index is not None else ()
        label = sweep.label or (f"sweep-{index}" if index is not None else "")
        axes = {}
        for axis, values in sweep.axes.items():
            where = (file, line_of(lines, prefix + ("axes", axis)))
            if isinstance(values, Registered):
                try:
                    values = _registered_names(axis, values, registry)
                except ValueError as exc:
                    issues.append((file, where[1], ".".join(map(str, prefix + ("axes", axis))),
                                   str(exc)))
                    continue
                # the third element marks values nobody wrote: see Combination.invalid
                axes[axis] = [(v, (*where, "registered")) for v in values]
            else:
                axes[axis] = [(v, (file, line_of(lines, prefix + ("axes", axis, k))))
                              for k, v in enumerate(values)]
        explicit = [({p: (v, (file, line_of(lines, prefix + ("combinations", k, p))))
                      for p, v in c.items()}) for k, c in enumerate(sweep.combinations)] or [{}]
        changes = [({p: v for p, v in c.items()},
                    {p: (file, line_of(lines, at + (p,))) for p in c})
                   for c, at in ((spec.changes, ("changes",)),
                                 (sweep.changes, prefix + ("changes",)))]
        for fixed in explicit:
            for product in itertools.product(*axes.values()):
                chosen = {**fixed, **dict(zip(axes, product))}
                out.append((label, changes, {p: v for p, (v, _) in chosen.items()},
                            {p: w for p, (_, w) in chosen.items()}))
    if issues:
        raise ConfigurationError(issues)
    return out


def _relocate(exc: ConfigurationError, combination_id, where, base_file) -> list[tuple]:
    """An experiment error of a combination, at the study line of the axis value that made the
    faulty field when there is one (else at the base experiment's line)."""
    issues = []
    for _file, line, dotted, message in exc.issues:
        owner = max((p for p in where if p != "base" and (dotted == p
                                                             or dotted.startswith(p + "."))),
                    key=len, default=None)
        if owner is not None:
            file, line = where[owner][:2]
        else:
            file = base_file
        issues.append((file, line, dotted, f"{message} (combination {combination_id})"))
    return issues


def load_study(path: str | Path, registry=None, limits=None) -> LoadedStudy:
    """Load a study file and validate every combination as an experiment before anything
    runs; ``limits`` (``--limit NAME=VALUE``) replace those of every combination's
    ``limits:`` section.

    Raises
    ------
    ConfigurationError
        With every problem of the study file and of every combination, each at its file and
        line (a combination's fault at the line of the axis value that caused it).
    """
    from tcscframe.registry import get_registry
    from tcscframe.checks import pydantic_issues
    from tcscframe.schema import validate_experiment

    from tcscframe.limits import Limits, raised

    path = Path(path)
    registry = registry or get_registry()
    raised(Limits(), limits)  # a misspelt --limit: one line, not one per combination
    raw, lines = load_yaml(path)
    if not isinstance(raw, dict):
        raise ConfigurationError([(str(path), 1, "", "a study must be a YAML mapping")])
    try:
        spec = StudySpec.model_validate(raw)
    except ValidationError as exc:
        raise ConfigurationError(pydantic_issues(exc, str(path), lines)) from None
    base, base_lines, base_path = _load_base(spec, path, lines)
    combinations, issues = [], []
    for k, (sweep, changes, values, where) in enumerate(_expand(spec, path, lines, registry)):
        cid = f"c{k:03d}"
        data, anchor, anchor_lines = copy.deepcopy(base), base_path, base_lines
        every = {}  # path -> (file, line) of every change applied, for error locations
        try:
            for axis, value in values.items():
                if axis == "base":
                    anchor = Path(value) if Path(value).is_absolute() else path.parent / value
                    data, anchor_lines = load_yaml(anchor)
            for fixed, at in changes:
                every.update(at)
                for axis, value in fixed.items():
                    set_path(data, axis, value)
            every.update(where)
            for axis, value in values.items():
                if axis != "base":
                    set_path(data, axis, value)
            validate_experiment(data, anchor_lines, anchor, registry, limits)
        except ConfigurationError as exc:
            found = _relocate(exc, cid, every, str(anchor))
            if not any(len(w) > 2 for w in where.values()):
                issues.extend(found)
                continue
            invalid = "; ".join(f"{f}:{line}: {d}: {m}" for f, line, d, m in found)
        except TcscframeError as exc:
            issues.append((str(path), None, "", f"combination {cid}: {exc}"))
            continue
        else:
            invalid = None
        shown = {axis: label_of(v) for axis, v in values.items()}
        combinations.append(Combination(cid, sweep, shown, data, str(anchor), digest(data),
                                        where, invalid))
    if issues:
        raise ConfigurationError(issues)
    return LoadedStudy(spec, path, combinations)
