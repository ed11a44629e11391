"""Uncertainty sets built from linear models: the pipeline's own linearisations (``polytope``)
or files exported from other tools (``statespace``)."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np

from pydantic import Field

from tcscframe import hookimpl
from tcscframe.errors import ConfigurationError
from tcscframe.interfaces import StrictParameters
from tcscframe.lti.polytope import VertexPolytope

from tcscframe.modelio import parse_variable, read_models


class ReferenceModeParameters(StrictParameters):
    remove_reference_mode: bool | Literal["auto"] = Field(
        "auto", description="remove the rigid-body / reference modes (equal-angle and "
        "speed-drift directions, recognised from the model's structure: "
        "tcscframe.analysis.rigid_body) by taking states relative to reference states "
        "(tcscframe.analysis.diagnosis.remove_reference_mode); 'auto': when a vertex has one "
        "that no controller from these signals can move (uncontrollable or unobservable), "
        "true: always, false: never")
    reference_state: str | None = Field(
        None, description="the reference state (default: the largest entry of the first "
        "direction)")


def _needs_removal(models) -> bool:
    """'auto': some vertex has a structural rigid-body mode that is uncontrollable or
    unobservable from the model's signals (it would block any design; a controllable and
    observable one is moved by the controller like any other mode)."""
    from tcscframe.analysis import (STRUCTURAL_TOLERANCE, modal_measures, rigid_body_mask,
                                    rigid_body_modes)

    for model in models:
        found = rigid_body_modes(model)
        if not found:
            continue
        eigenvalues, ctrb, obsv, _residue, _p = modal_measures(model.A, model.B, model.C)
        mask = rigid_body_mask(model, eigenvalues, found)
        if np.any(np.minimum(ctrb, obsv)[mask] < STRUCTURAL_TOLERANCE):
            return True
    return False


def _without_reference_mode(models, parameters):
    wanted = parameters.remove_reference_mode
    if not wanted or not models or (wanted == "auto" and not _needs_removal(models)):
        return models
    from tcscframe.analysis.diagnosis import remove_reference_mode

    names = models[0].state_names if models else ()
    if parameters.reference_state is not None and parameters.reference_state not in names:
        raise ConfigurationError([("uncertainty", None, "parameters.reference_state", (
            f"unknown state {parameters.reference_state!r}; the models have {list(names)}"))])
    return list(remove_reference_mode(models, parameters.reference_state).models)


class LinearisedPolytope(VertexPolytope):
    """The convex hull of the models linearised at the experiment's operating points."""

    name = "polytope"
    summary = "convex hull of the linearised operating points"
    Parameters = ReferenceModeParameters

    def _load_vertices(self):
        if not self._input_models:
            raise ConfigurationError([("uncertainty", None, "name", (
                "the 'polytope' uncertainty set needs linearised models: give 'plant', "
                "'lineariser' and 'operating_points', or use 'statespace' with files"))])
        return _without_reference_mode(list(self._input_models), self.parameters)


class StateSpaceFilesParameters(ReferenceModeParameters):
    files: list[str] = Field(min_length=1, description=".npz or .mat files, relative to the "
                             "experiment file (one operating point, or a stack, per file)")
    variables: dict[str, str | list[str]] | None = Field(
        None, description="the file's own variable names for A, B, C, D (and state_names, "
        "input_names, output_names, names), each with an optional 0-based index expression "
        "such as 'b_vr[:, 8]' or 'c_spd[8, :]' (a scalar index keeps its axis); name lists "
        "may be given as lists (docs/pst-cases.md, 'Linear models from other tools')")
    angle_states: str | list[int] | None = Field(
        None, description="rotor-angle states of files without state names, as a 0-based "
        "index expression over the states ('0:16') or a list: named '<k>.angle' so that the "
        "rigid-body modes are recognised from the structure")
    speed_states: str | list[int] | None = Field(
        None, description="speed states, likewise ('16:32'): named '<k>.speed'")
    include_pipeline_models: bool = Field(False, description="also use the linearised "
                                          "operating points as vertices")


def _state_indices(spec, n: int) -> list[int]:
    if spec is None:
        return []
    if isinstance(spec, list):
        items = spec
    else:
        _name, index = parse_variable(f"states[{spec}]")
        if len(index) != 1:
            raise ValueError(f"{spec!r} must index the states along one axis")
        items = np.arange(n)[index[0]].tolist()
    bad = [i for i in items if not -n <= i < n]
    if bad:
        raise ValueError(f"state index {bad[0]} is out of range (the models have {n} states)")
    return [i % n for i in items]


def _named_structure(models, parameters, path):
    """Models whose angle and speed states carry the names that the structural recognition of
    rigid-body modes reads (only for states the file left unnamed)."""
    if parameters.angle_states is None and parameters.speed_states is None:
        return models
    n = models[0].n_states
    indices = {}
    for field in ("angle_states", "speed_states"):
        try:
            indices[field] = _state_indices(getattr(parameters, field), n)
        except ValueError as exc:
            raise ConfigurationError([(str(path), None, field, str(exc))]) from None
    angles, speeds = indices["angle_states"], indices["speed_states"]
    names = list(models[0].state_names)
    for i in angles:
        names[i] = f"{names[i]}.angle"
    for i in speeds:
        names[i] = f"{names[i]}.speed"
    return [m.replace(state_names=tuple(names)) for m in models]


def _read(path, parameters):
    return _named_structure(read_models(path, parameters.variables), parameters, path)


class StateSpaceFiles(VertexPolytope):
    """The convex hull of linear models read from ``.npz``/``.mat`` files (one model, or a stack
    of models, per file; see :mod:`tcscframe_statespace.models_io`)."""

    name = "statespace"
    summary = "vertices read from .npz/.mat files"
    Parameters = StateSpaceFilesParameters

    @classmethod
    def conformance_examples(cls, workdir):
        from tcscframe.modelio import write_model
        from tcscframe.testing.synthetic import synthetic_polytope

        files = []
        for k, model in enumerate(synthetic_polytope(n_states=6, n_vertices=3, seed=7)):
            suffix = ".npz" if k % 2 == 0 else ".mat"
            files.append(str(write_model(model, Path(workdir) / f"vertex{k}{suffix}")))
        return [{"files": files}]

    @classmethod
    def check_files(cls, parameters, base_dir):
        """Read every file now, so that ``validate`` reports a bad one at its YAML line."""
        problems, sizes = [], {}
        for index, name in enumerate(parameters.files):
            path = Path(name) if Path(name).is_absolute() else Path(base_dir) / name
            try:
                models = _read(path, parameters)
            except ConfigurationError as exc:
                # a problem of the mapping is reported at the mapping's line, naming the file
                problems.extend(((tuple(field.split(".")) if field else ("files", index)),
                                 f"{file}: {message}" if file else message)
                                for file, _, field, message in exc.issues)
                continue
            sizes[index] = {(m.n_states, m.input_names, m.output_names) for m in models}
        shapes = set().union(*sizes.values()) if sizes else set()
        if len(shapes) > 1:
            first = next(iter(sizes))
            for index, found in sizes.items():
                if found != sizes[first]:
                    problems.append((("files", index), (
                        f"{parameters.files[index]}: its models' (states, inputs, outputs) "
                        f"{sorted(found)} differ from those of {parameters.files[first]} "
                        f"{sorted(sizes[first])}; vertices of one set share their signals")))
        return problems

    def _load_vertices(self):
        base = Path(self.base_dir) if self.base_dir is not None else Path.cwd()
        models = list(self._input_models) if self.parameters.include_pipeline_models else []
        for name in self.parameters.files:
            path = Path(name) if Path(name).is_absolute() else base / name
            models.extend(_read(path, self.parameters))
        return _without_reference_mode(models, self.parameters)


class SyntheticParameters(StrictParameters):
    n_states: int = Field(23, ge=2, description="order of every vertex")
    n_vertices: int = Field(5, ge=1)
    spread: float = Field(0.02, ge=0, lt=1, description="relative vertex-to-vertex "
                          "perturbation of every mode and of B, C")
    seed: int = Field(0, ge=0)
    n_poor_modes: int = Field(1, ge=0, description="oscillatory modes below 5 % damping "
                              "(0.1-1 Hz)")
    unstable: bool = Field(False, description="first poorly damped mode slightly unstable at "
                           "every other vertex")


class SyntheticPolytope(VertexPolytope):
    """Seeded synthetic polytope of :func:`tcscframe.testing.synthetic.synthetic_polytope`: stiff,
    badly scaled models with poorly damped oscillatory modes, for cases and benchmarks at any
    size without a plant."""

    name = "synthetic"
    summary = "seeded synthetic polytope (tcscframe.testing.synthetic) of any size"
    Parameters = SyntheticParameters

    @classmethod
    def conformance_examples(cls, workdir):
        return [{"n_states": 6, "n_vertices": 3, "seed": 7}]

    def _load_vertices(self):
        from tcscframe.testing.synthetic import synthetic_polytope

        p = self.parameters
        return synthetic_polytope(p.n_states, p.n_vertices, p.spread, seed=p.seed,
                                  n_poor_modes=p.n_poor_modes, unstable=p.unstable)


@hookimpl
def tcsc_register_uncertainty_sets():
    return [LinearisedPolytope, StateSpaceFiles, SyntheticPolytope]
