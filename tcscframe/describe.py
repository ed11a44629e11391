"""What the framework promises, machine-readable: JSON Schemas of experiment files and of
``result.json``, and the parameters of each plugin (``tcscframe schema``, ``tcscframe plugins
NAME``).

The result schema is versioned by :data:`RESULT_SCHEMA_VERSION` (recorded in every
``result.json`` as ``schema_version``): a field may be added without a new version, a field
removed or changed in meaning only with one.
"""

from __future__ import annotations

from typing import Any, get_origin

from .interfaces import Plant

RESULT_SCHEMA_VERSION = "1"
JSON_SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"

_NUMBER_MAP = {"type": "object", "additionalProperties": {"type": ["number", "null"]}}
_MODES = {"type": "array", "items": {
    "type": "object", "required": ["real", "imag", "frequency_hz", "damping_ratio", "kind"],
    "properties": {"real": {"type": "number", "description": "1/s"},
                   "imag": {"type": "number", "description": "rad/s"},
                   "frequency_hz": {"type": "number"}, "damping_ratio": {"type": "number"},
                   "kind": {"type": "string", "description": "inter-area, local-<area> or "
                            "oscillatory (a plant without speed states)"},
                   "speed_participation": {"type": ["number", "null"]},
                   "dominant": {"type": "array"}, "speed_shape": {"type": "object"}}}}
_LOOP = {"type": "object", "required": ["modes", "min_damping_ratio"],
         "properties": {"modes": _MODES, "min_damping_ratio": {"type": ["number", "null"]},
                        "in_region": {"type": "boolean"}}}
_CONTROLLER_CHECK = {
    "type": "object",
    "required": ["certified", "min_damping_ratio", "meets_specification",
                 "meets_specification_everywhere", "validation_model"],
    "properties": {
        "certified": {"type": ["boolean", "null"], "description": "null: LMI not run"},
        "certificate_condition": {"type": ["string", "null"]},
        "certificate_margin": {"type": ["number", "null"]},
        "min_damping_ratio": {"type": ["number", "null"]},
        "points_checked": {"type": "object"},
        "meets_specification": {"type": "boolean"},
        "meets_specification_everywhere": {"type": "boolean"},
        "validation_model": {"type": "object", "additionalProperties": _LOOP},
        "validation_min_damping_ratio": {"type": ["number", "null"]},
        "message": {"type": "string", "description": "the reduction verdict (reduced "
                    "controllers only)"}}}
_DEPLOYMENT = {
    "type": "object", "required": ["checks", "leadlag", "discrete"],
    "properties": {
        "checks": {"type": "object", "required": ["dc_gain", "has_washout", "stable",
                                                  "peak_gain_in_band"],
                   "description": "deployability: DC gain (output per input unit), washout, "
                                  "stability of the controller, peak gain over band_hz"},
        "leadlag": {"type": "object", "description": "exact lead-lag chain (or why none), "
                    "PST pss_con, PSS/E IEEEST and IEEE PSS2A/PSS2B parameters, exact or fitted "
                    "over 0.1-3 Hz "
                    "with max_relative_error"},
        "discrete": {"type": "object", "required": ["sample_rate_hz", "prewarp_hz",
                                                    "max_relative_error"]}}}


def result_schema() -> dict[str, Any]:
    """The JSON Schema of ``result.json``."""
    return {
        "$schema": JSON_SCHEMA_DIALECT,
        "$id": f"https://tcscframe.invalid/schemas/result-{RESULT_SCHEMA_VERSION}.json",
        "title": "tcscframe result",
        "description": "The record of one run; units in each field's description or name "
                       "(_s seconds, _hz Hz, _mw MW, damping ratios dimensionless).",
        "type": "object",
        "required": ["schema_version", "experiment", "source", "status", "timings_s",
                     "software", "figures", "files"],
        "properties": {
            "schema_version": {"const": RESULT_SCHEMA_VERSION},
            "experiment": {"type": "string"}, "description": {"type": "string"},
            "source": {"type": "string", "description": "the experiment file"},
            "status": {"enum": ["ok", "infeasible"]},
            "timings_s": _NUMBER_MAP,
            "design_model": {"type": "object", "required": ["n_states", "state_names"]},
            "operating_points": {"type": "object", "additionalProperties": {
                "type": "object", "required": ["parameters", "equilibrium", "open_loop"],
                "properties": {"parameters": {"type": "object"},
                               "equilibrium": {"type": "object"},
                               "summary": _NUMBER_MAP, "open_loop": _LOOP}}},
            "uncertainty": {"type": "object", "required": ["name", "vertices", "n_states"],
                            "properties": {"open_loop": {
                                "type": "object", "additionalProperties": _LOOP,
                                "description": "modes of each vertex (runs without a plant: "
                                               "models from files or generated)"}}},
            "design": {"type": "object", "properties": {
                "status": {"enum": ["feasible", "infeasible", "inaccurate", "error"]},
                "order": {"type": ["integer", "null"]}}},
            "reduction": {"type": "object", "required": ["method", "order", "original_order"]},
            "reduction_comparison": {"type": "object"},
            "order_selection": {"type": "object"},
            "verification": {"type": "object", "required": ["specification", "controllers"],
                             "properties": {"controllers": {
                                 "type": "object", "additionalProperties": _CONTROLLER_CHECK,
                                 "description": "keyed full, reduced, reduced:<reducer>"}}},
            "simulation": {"type": "object", "required": ["duration_s", "runs", "arrays"]},
            "siting": {"type": "object", "required": ["points", "modes", "proposed",
                                                      "unreachable", "measures"],
                       "description": "candidate sites per target mode, worst case over the "
                                      "operating points (docs/siting.md)"},
            "deployment": {"type": "object", "additionalProperties": _DEPLOYMENT,
                           "description": "keyed like verification.controllers: every "
                                          "controller the run writes"},
            "software": {"type": "object", "required": ["python", "tcscframe", "plugins"]},
            "figures": {"type": "object", "additionalProperties": {"type": "string"}},
            "files": {"type": "array", "items": {"type": "string"}},
        },
    }


#: The experiment sections naming a plugin: section path -> (plugin kind, key of its
#: parameters). The schema states each registered plugin's parameters under its name.
PLUGIN_SECTIONS = {
    ("plant",): ("plant", "parameters"),
    ("lineariser",): ("lineariser", "parameters"),
    ("uncertainty",): ("uncertainty set", "parameters"),
    ("synthesis",): ("synthesiser", "parameters"),
    ("reduction",): ("reducer", "parameters"),
    ("simulation",): ("simulator", "parameters"),
    ("synthesis", "solver"): ("solver backend", "options"),
    ("validation", "solver"): ("solver backend", "options"),
}


def experiment_schema(registry=None) -> dict[str, Any]:
    """The JSON Schema of an experiment file: its structure and, for every plugin registered
    in ``registry`` (default: the installed ones), the plugin's name and parameters under the
    section that names it, and a plant's operating-point parameters (what editors complete and
    check; ``tcscframe validate`` checks the same and more, e.g. that files exist)."""
    from .registry import AUTO_BACKEND, get_registry
    from .schema import Experiment

    registry = registry or get_registry()
    schema = Experiment.model_json_schema()
    schema["$schema"] = JSON_SCHEMA_DIALECT
    schema["$id"] = "https://tcscframe.invalid/schemas/experiment-1.json"
    defs = schema.setdefault("$defs", {})
    conditions = []
    for path, (kind, key) in PLUGIN_SECTIONS.items():
        names = [{"const": name, "description": entry.cls.summary or kind}
                 for name, entry in sorted(registry.entries[kind].items())]
        if kind == "solver backend":
            names.append({"const": AUTO_BACKEND, "description": "the preferred installed "
                          "backend"})
        conditions.append(_nested(path, {"properties": {"name": {"anyOf": names}}}))
        for name, entry in sorted(registry.entries[kind].items()):
            chosen = _nested(path, {"properties": {"name": {"const": name}},
                                    "required": ["name"]})
            then = {"properties": {key: _hoisted(entry.cls.Parameters, f"{kind}.{name}",
                                                 defs)}}
            conditions.append({"if": chosen, "then": _nested(path, then)})
            if kind == "plant":
                point = _hoisted(entry.cls.OperatingPointParameters,
                                 f"{kind}.{name}.operating-point", defs)
                points = {"type": "array", "items": {"properties": {"parameters": point}}}
                conditions.append({"if": chosen, "then": {"properties": {
                    "operating_points": points, "validation": {"properties": {
                        "operating_points": points}}}}})
    schema["allOf"] = conditions
    return schema


def _nested(path: tuple[str, ...], leaf: dict) -> dict:
    """``leaf`` as the schema of the object at ``path`` (``properties`` nested per key)."""
    for key in reversed(path):
        leaf = {"properties": {key: leaf}}
    return leaf


def _hoisted(model, prefix: str, defs: dict) -> dict:
    """The JSON Schema of a pydantic ``model`` with its ``$defs`` moved into ``defs`` under
    ``prefix`` (two plugins may name their sub-models alike); ``{"type": "object"}`` for a
    model with a field JSON Schema cannot state (a Python object)."""
    from pydantic.errors import PydanticInvalidForJsonSchema

    try:
        own = model.model_json_schema()
    except PydanticInvalidForJsonSchema:
        return {"type": "object"}
    local = own.pop("$defs", {})
    prefix = "".join(c if c.isalnum() or c in "._-" else "-" for c in prefix)
    rename = {f"#/$defs/{name}": f"#/$defs/{prefix}.{name}" for name in local}

    def rewrite(node):
        if isinstance(node, dict):
            return {k: rename.get(v, v) if k == "$ref" else rewrite(v) for k, v in node.items()}
        if isinstance(node, list):
            return [rewrite(v) for v in node]
        return node

    for name, definition in local.items():
        defs[f"{prefix}.{name}"] = rewrite(definition)
    return rewrite(own)


def plugin_parameters(cls) -> list[dict[str, str]]:
    """One row per parameter of a plugin class: name, type, default, description."""
    rows = []
    for name, info in cls.Parameters.model_fields.items():
        annotation = info.annotation
        type_name = (str(annotation) if get_origin(annotation) is not None
                     else getattr(annotation, "__name__", str(annotation)))
        default = "(required)" if info.is_required() else repr(info.get_default(
            call_default_factory=True))
        rows.append({"name": name, "type": type_name.replace("typing.", ""),
                     "default": default, "description": info.description or ""})
    return rows


def describe_plugin(registry, name: str) -> list[str]:
    """Lines describing every plugin called ``name`` (any kind): summary, source, licence,
    availability, and its parameters."""
    lines = []
    for kind in registry.entries:
        if name not in registry.entries[kind]:
            continue
        entry = registry.entry(kind, name)
        cls = entry.cls
        lines.append(f"{kind} {name!r}: {cls.summary or cls.__doc__.splitlines()[0]}")
        origin = f"{entry.distribution or entry.source} {entry.version or ''}"
        lines.append(f"  from {origin.rstrip()}")
        if cls.licence_note:
            lines.append(f"  licence: {cls.licence_note}")
        if not entry.available:
            lines.append(f"  not available: needs {', '.join(cls.missing_requirements())}")
        rows = plugin_parameters(cls)
        lines.append("  parameters:" if rows else "  parameters: none")
        for row in rows:
            lines.append(f"    {row['name']}: {row['type']} = {row['default']}"
                         + (f"  -- {row['description']}" if row["description"] else ""))
        if issubclass(cls, Plant) and cls.OperatingPointParameters.model_fields:
            lines.append("  operating point parameters:")
            for row in plugin_parameters(type("_", (), {
                    "Parameters": cls.OperatingPointParameters})):
                lines.append(f"    {row['name']}: {row['type']} = {row['default']}"
                             + (f"  -- {row['description']}" if row["description"] else ""))
    return lines
