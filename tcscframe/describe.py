"""What the framework promises, machine-readable: JSON Schemas of experiment files and of
``result.json``, and the parameters of each plugin (``tcscframe schema``, ``tcscframe plugins
NAME``).

The result schema is that of the typed record, :class:`tcscframe.record.RunRecord` (its
models' ``model_json_schema()``), versioned by :data:`RESULT_SCHEMA_VERSION` (recorded in
every ``result.json`` as ``schema_version``): a field may be added without a new version, a
field removed or changed in meaning only with one.
"""

from __future__ import annotations

from typing import Any, get_origin

from .interfaces import Plant

JSON_SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"


def result_schema() -> dict[str, Any]:
    """The JSON Schema of ``result.json``: the typed record's
    (:func:`tcscframe.record.result_schema`)."""
    from .record import result_schema as schema

    return schema()


def __getattr__(name: str):
    # the record's models are built on first use (some 0.2 s): ``tcscframe plugins`` and the
    # experiment schema do not need them
    if name == "RESULT_SCHEMA_VERSION":
        from .record import RESULT_SCHEMA_VERSION

        return RESULT_SCHEMA_VERSION
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
