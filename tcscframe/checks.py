"""Phase two of experiment validation: plugins and cross-section consistency.

Works on the raw YAML data, so that it runs (and reports) even when phase one (the document's
structure, :class:`tcscframe.schema.Experiment`) found errors: a section that is not the right
shape is skipped here, its problem is phase one's. Each problem is one
``(file, line, dotted.path, message)``:

- every ``name:`` resolves in the registry and its plugin's requirements are installed (solver
  backends wherever they are named, and ``auto`` when an LMI will be solved);
- every ``parameters:`` block fits its plugin's model, and the files it names are readable
  (:meth:`~tcscframe.interfaces.Plugin.check_files`); plant-parameter overrides
  (``validation.plant_parameters``, ``simulation.plant_parameters``) are reported at their own
  lines only, for the keys they set;
- operating-point names are unique across every section that names operating points;
- simulation events and signals are resolved against the simulated plant's
  :meth:`~tcscframe.interfaces.Plant.vocabulary` (the plant says what exists);
- a controller file is readable and its signals match the plant's.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from .errors import ConfigurationError, PluginError, TcscframeError
from .registry import AUTO_BACKEND, Registry
from .yamlio import line_of


def pydantic_issues(exc: ValidationError, file: str, lines, prefix: tuple = ()
                    ) -> list[tuple[str, int | None, str, str]]:
    """pydantic's errors as the issues a :class:`~tcscframe.errors.ConfigurationError` reports,
    each at its YAML line: how the experiment, the study file and every plugin's parameters
    are reported, and how a plugin or script reports a YAML file of its own.

    Parameters
    ----------
    exc : pydantic.ValidationError
        From validating data read with :func:`tcscframe.yamlio.load_yaml`.
    file : str
        The file named in the issues.
    lines : mapping
        The line map :func:`~tcscframe.yamlio.load_yaml` returned with the data.
    prefix : tuple
        Where the validated data sit in the document (e.g. ``("plant", "parameters")``).

    Returns
    -------
    list of (file, line, dotted.path, message)
        ``line`` is that of the nearest key the YAML has (``None`` if none); an unknown key
        reads "unknown key (not allowed here)", a missing one "required key missing", others
        pydantic's message. ``ConfigurationError(issues)`` prints them as
        ``FILE:LINE: dotted.path: message``.

    Examples
    --------
    A section of a plugin's own YAML file, reported at its lines::

        data, lines = load_yaml(path)
        try:
            section = MySection.model_validate(data)  # a StrictParameters model
        except ValidationError as exc:
            raise ConfigurationError(pydantic_issues(exc, str(path), lines)) from None
    """
    issues = []
    for error in exc.errors():
        loc = prefix + tuple(error["loc"])
        message = error["msg"]
        if error["type"] == "extra_forbidden":
            message = "unknown key (not allowed here)"
        elif error["type"] == "missing":
            message = "required key missing"
        issues.append((file, line_of(lines, loc), ".".join(str(p) for p in loc), message))
    return issues


class _Errors:
    """A filtered list of pydantic errors, shaped like a ``ValidationError`` for
    :func:`pydantic_issues`."""

    def __init__(self, errors):
        self._errors = errors

    def errors(self):
        return self._errors


def _mapping(value) -> dict | None:
    return value if isinstance(value, dict) else None


@dataclass
class _Checker:
    data: dict
    registry: Registry
    file: str
    lines: dict
    base_dir: Path
    issues: list = field(default_factory=list)

    def add(self, where: tuple, message: str) -> None:
        self.issues.append((self.file, line_of(self.lines, where),
                            ".".join(map(str, where)), message))

    def section(self, *keys) -> dict | None:
        value: Any = self.data
        for key in keys:
            value = _mapping(value)
            if value is None:
                return None
            value = value.get(key)
        return _mapping(value)

    def plugin(self, kind: str, name, where: tuple) -> type | None:
        """The plugin class called ``name`` (with its requirements installed), or ``None``
        after recording why not."""
        if not isinstance(name, str):
            return None  # phase one reports a missing or mistyped name
        try:
            entry = self.registry.entry(kind, name)
        except PluginError as exc:
            self.add(where, str(exc))
            return None
        if entry.missing_requirements:
            note = f" ({entry.cls.licence_note})" if entry.cls.licence_note else ""
            self.add(where, f"{kind} {name!r} needs {', '.join(entry.missing_requirements)}, "
                     f"which is not installed{note}; {self.registry.listing(kind)}")
            return None
        return entry.cls

    def parameters(self, model: type[BaseModel], raw, where: tuple,
                   keep=None) -> BaseModel | None:
        """``raw`` validated with ``model``; errors recorded at ``where`` (those for which
        ``keep(error)`` is true, when given: pydantic's error dicts)."""
        if raw is None:
            raw = {}
        if not isinstance(raw, dict):
            return None  # phase one's
        try:
            return model.model_validate(raw)
        except ValidationError as exc:
            errors = [e for e in exc.errors() if keep is None or keep(e)]
            if errors:
                self.issues.extend(pydantic_issues(_Errors(errors), self.file, self.lines,
                                                   where))
            return None

    def ref(self, kind: str, key: str, params_key: str = "parameters"):
        """Check section ``key`` (``name`` + ``parameters``); returns ``(cls, parameters)``."""
        section = self.section(key)
        if section is None:
            return None, None
        cls = self.plugin(kind, section.get("name"), (key, "name"))
        if cls is None:
            return None, None
        params = self.parameters(cls.Parameters, section.get(params_key), (key, params_key))
        if params is not None:
            for path, message in cls.check_files(params, self.base_dir):
                self.add((key, params_key, *path), message)
        return cls, params


def check_experiment(data: dict, registry: Registry, file: str, lines: dict,
                     base_dir: Path) -> list[tuple]:
    """Every phase-two problem of a raw experiment document (see the module docstring)."""
    checker = _Checker(data, registry, file, lines, Path(base_dir))
    plant = _check_plant(checker)
    checker.ref("lineariser", "lineariser")
    checker.ref("uncertainty set", "uncertainty")
    checker.ref("synthesiser", "synthesis")
    _check_backends(checker)
    reduction = checker.section("reduction")
    checker.ref("reducer", "reduction")
    if reduction is not None and isinstance(reduction.get("compare"), list):
        for index, other in enumerate(reduction["compare"]):
            checker.plugin("reducer", other, ("reduction", "compare", index))
    checker.ref("simulator", "simulation")
    _check_operating_point_names(checker)
    _check_simulation(checker, plant)
    _check_controller(checker, plant)
    return checker.issues


# -- plant and operating points --------------------------------------------------------------
def _build_plant(checker: _Checker, cls, params, where: tuple):
    try:
        return cls(params)
    except TcscframeError as exc:
        checker.add(where, f"the plant cannot be built with these parameters: {exc}")
    except Exception as exc:  # noqa: BLE001 - a plugin's own failure, reported as such
        checker.add(where, f"the plant cannot be built with these parameters: "
                    f"{type(exc).__name__}: {exc}")
    return None


def _model_errors(model: type[BaseModel], raw: dict) -> set[str]:
    """Messages of ``raw``'s whole-model errors (those with no field)."""
    try:
        model.model_validate(raw)
    except ValidationError as exc:
        return {e["msg"] for e in exc.errors() if not e["loc"]}
    return set()


def _check_plant(checker: _Checker) -> dict:
    """The plant class and instances (design and simulation), for the checks that need them."""
    out = {"cls": None, "design": None, "simulation": None}
    cls, params = checker.ref("plant", "plant")
    if cls is None:
        return out
    out["cls"] = cls
    base = _mapping(checker.section("plant").get("parameters")) or {}
    if params is not None:
        out["design"] = _build_plant(checker, cls, params, ("plant", "parameters"))
    for section in ("validation", "simulation"):
        overrides = _mapping((checker.section(section) or {}).get("plant_parameters")) or {}
        where = (section, "plant_parameters")
        if overrides:
            # Report here only what the override causes: an error of a key it does not set,
            # or a whole-model error plant.parameters has too, is plant.parameters' to report.
            already = _model_errors(cls.Parameters, base)

            def caused_here(error, overrides=overrides, already=already):
                if error["loc"]:
                    return error["loc"][0] in overrides
                return error["msg"] not in already

            merged = checker.parameters(cls.Parameters, {**base, **overrides}, where,
                                        caused_here)
            if merged is not None and section == "simulation":
                out["simulation"] = _build_plant(checker, cls, merged, where)
        elif section == "simulation":
            out["simulation"] = out["design"]
    point_model = cls.OperatingPointParameters
    for where, points in _operating_point_groups(checker):
        for index, point in enumerate(points):
            if isinstance(point, dict):
                checker.parameters(point_model, point.get("parameters"),
                                   where + (index, "parameters"))
    return out


def _operating_point_groups(checker: _Checker):
    groups = []
    if isinstance(checker.data.get("operating_points"), list):
        groups.append((("operating_points",), checker.data["operating_points"]))
    validation = checker.section("validation")
    if validation is not None and isinstance(validation.get("operating_points"), list):
        groups.append((("validation", "operating_points"), validation["operating_points"]))
    return groups


def _check_operating_point_names(checker: _Checker) -> None:
    """One name, one operating point: results are keyed by name, so a validation point named
    like a design point would overwrite its record."""
    first: dict[str, tuple] = {}
    for where, points in _operating_point_groups(checker):
        for index, point in enumerate(points):
            name = point.get("name") if isinstance(point, dict) else None
            if not isinstance(name, str):
                continue
            path = where + (index, "name")
            if name in first:
                checker.add(path, f"operating point name {name!r} is already used at line "
                            f"{line_of(checker.lines, first[name])} "
                            f"({'.'.join(map(str, first[name]))}); names must be unique "
                            f"across operating_points and validation.operating_points")
            else:
                first[name] = path


# -- solver backends ---------------------------------------------------------------------------
def _check_backends(checker: _Checker) -> None:
    """Every named backend exists and is installed; ``auto`` has something to choose when an
    LMI will be solved (a synthesis, or a validation with ``lmi: true``)."""
    wanted = []
    synthesis, validation = checker.section("synthesis"), checker.section("validation")
    if synthesis is not None:
        wanted.append((("synthesis", "solver"), synthesis.get("solver", {})))
    if validation is not None and validation.get("lmi", True) is not False:
        if validation.get("solver") is not None:
            wanted.append((("validation", "solver"), validation.get("solver")))
        elif synthesis is None:
            wanted.append((("validation",), {}))
    for where, solver in wanted:
        solver = _mapping(solver)
        if solver is None:
            continue
        name = solver.get("name", AUTO_BACKEND)
        if name == AUTO_BACKEND:
            if not checker.registry.backend_preference():
                checker.add(where, "no solver backend is installed for 'auto'; registered: "
                            f"{', '.join(checker.registry.names('solver backend')) or '(none)'}")
            continue
        cls = checker.plugin("solver backend", name, where + ("name",))
        if cls is not None:
            checker.parameters(cls.Parameters, solver.get("options"), where + ("options",))


# -- simulation ----------------------------------------------------------------------------
def _check_simulation(checker: _Checker, plant: dict) -> None:
    simulation = checker.section("simulation")
    if simulation is None:
        return
    points = checker.data.get("operating_points")
    names = [p.get("name") for p in points if isinstance(p, dict)] if isinstance(
        points, list) else []
    chosen = simulation.get("operating_point")
    if isinstance(chosen, str) and names and chosen not in names:
        checker.add(("simulation", "operating_point"), f"unknown operating point; defined: "
                    f"{', '.join(map(str, names))}")
    rings = simulation.get("ring_downs")
    rings = [r if isinstance(r, dict) else {} for r in rings] if isinstance(rings, list) else []
    duration = simulation.get("duration")
    for index, ring in enumerate(rings):
        window = ring.get("window_s")
        if (isinstance(duration, (int, float)) and isinstance(window, list) and len(window) == 2
                and isinstance(window[1], (int, float)) and window[1] > duration):
            checker.add(("simulation", "ring_downs", index, "window_s"),
                        f"the window ends at {window[1]} s, after the simulation's duration "
                        f"({duration} s)")
        point = ring.get("operating_point")
        if isinstance(point, str) and names and point not in names + ["trajectory"]:
            checker.add(("simulation", "ring_downs", index, "operating_point"),
                        f"unknown operating point; defined: {', '.join(map(str, names))} "
                        "(or 'trajectory')")
    instance = plant.get("simulation")
    if instance is None:
        return
    vocabulary = instance.vocabulary()
    if vocabulary.event_changes is not None and isinstance(simulation.get("events"), list):
        for index, event in enumerate(simulation["events"]):
            if isinstance(event, dict):
                checker.parameters(vocabulary.event_changes, event.get("changes"),
                                   ("simulation", "events", index, "changes"))
    if vocabulary.signals is not None:
        known = set(vocabulary.signals)
        signals = simulation.get("signals")
        for index, signal in enumerate(signals if isinstance(signals, list) else []):
            if isinstance(signal, str) and signal not in known:
                checker.add(("simulation", "signals", index),
                            f"unknown signal {signal!r}; the simulated plant has "
                            f"{', '.join(vocabulary.signals)}")
        for index, ring in enumerate(rings):
            named = [(("signal",), ring.get("signal"))] + [
                ((key, k), name) for key in ("with_signals", "reference")
                for k, name in enumerate(ring.get(key) if isinstance(ring.get(key), list)
                                         else [])]
            for where, signal in named:
                if isinstance(signal, str) and signal not in known:
                    checker.add(("simulation", "ring_downs", index, *where),
                                f"unknown signal {signal!r}; the simulated plant has "
                                f"{', '.join(vocabulary.signals)}")


# -- a given controller ------------------------------------------------------------------------
def _check_controller(checker: _Checker, plant: dict) -> None:
    from .modelio import check_controller_signals, read_controller_file

    controller = checker.section("controller")
    if controller is None or not isinstance(controller.get("file"), str):
        return
    where = ("controller", "file")
    design = plant.get("design")
    inputs = design.output_names if design is not None else ("y",)
    outputs = design.input_names if design is not None else ("u",)
    input_name = controller.get("input_name") or inputs[0]
    output_name = controller.get("output_name") or outputs[0]
    path = Path(controller["file"])
    path = path if path.is_absolute() else checker.base_dir / path
    try:
        model = read_controller_file(path, str(input_name), str(output_name))
        if design is not None:
            check_controller_signals(model, path, design.output_names, design.input_names)
    except ConfigurationError as exc:
        for file, _, _, message in exc.issues:
            checker.add(where, f"{file}: {message}" if file else message)
