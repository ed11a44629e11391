"""What every model of the record shares: frozen models that refuse unknown fields, numbers
that may be undefined (``null``), JSON objects a plugin defines, and sections left out of
``result.json`` when a run did not have them."""

from __future__ import annotations

import math
from typing import Annotated, Any, ClassVar, Optional

from pydantic import (BaseModel, BeforeValidator, ConfigDict, Field, model_serializer,
                      model_validator)

from ..results import to_jsonable

RESULT_SCHEMA_VERSION = "1"


def _finite_or_none(value):
    """JSON has no NaN or infinity: a non-finite number is recorded as ``null``."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value) if math.isfinite(value) else None
    return to_jsonable(value)


#: A number that may be undefined (``null``: NaN or infinite where it was computed).
Number = Annotated[Optional[float], BeforeValidator(_finite_or_none)]
#: A JSON object whose fields a plugin defines (numpy values are converted on the way in).
PluginObject = Annotated[dict[str, Any], BeforeValidator(to_jsonable)]


def _is_none(value) -> bool:
    return value is None


def absent(description: str, default=None):
    """A field left out of ``result.json`` when it is None (a section the run did not have)."""
    return Field(default, description=description, exclude_if=_is_none)


def field(description: str, default=..., **kwargs):
    return Field(default, description=description, **kwargs)


class RecordModel(BaseModel):
    """Base of every model of the record: frozen, unknown fields refused, and no NaN or
    infinity in a plain ``float`` field (JSON has neither: such a value would be written as
    ``null`` and the file could not be read back; a quantity that may be undefined is a
    :data:`Number`)."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class _FlattenedExtras(RecordModel):
    """A model whose fields of free names (library versions, map coordinates) sit beside its
    fixed ones in the JSON object: they are collected into the field named by
    ``extras_field`` on the way in and put back beside the others on the way out (pydantic's
    ``extra="allow"`` would accept them untyped and any misspelt fixed field with them)."""

    extras_field: ClassVar[str] = ""
    #: the JSON Schema of each value of a free name
    extras_schema: ClassVar[dict] = {}

    @model_validator(mode="before")
    @classmethod
    def _collect(cls, data):
        if not isinstance(data, dict):
            return data
        known = set(cls.model_fields)
        extras = {k: v for k, v in data.items() if k not in known}
        return {**{k: v for k, v in data.items() if k in known},
                cls.extras_field: {**data.get(cls.extras_field, {}), **extras}}

    @model_serializer(mode="wrap")
    def _flatten(self, handler):
        data = handler(self)
        return {**{k: v for k, v in data.items() if k != self.extras_field},
                **data[self.extras_field]}

    @classmethod
    def __get_pydantic_json_schema__(cls, core_schema, handler):
        schema = handler.resolve_ref_schema(handler(core_schema))
        schema["properties"].pop(cls.extras_field, None)
        schema["additionalProperties"] = cls.extras_schema
        return schema
