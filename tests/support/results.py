"""Reading a run's ``result.json`` in the tests, checked on the way: every record a test reads
fits the published JSON Schema (``tcscframe schema result``, checked by jsonschema, an
independent validator) and reads back into the typed record (:func:`tcscframe.results.load`)
whose JSON form is the file itself (the round trip loses and adds nothing)."""

from __future__ import annotations

import functools
import json
from pathlib import Path

from tcscframe.record import result_schema
from tcscframe.results import load


@functools.lru_cache(maxsize=1)
def _validator():
    import jsonschema

    schema = result_schema()
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def read_result(folder: Path) -> dict:
    """The ``result.json`` of a run folder as JSON, after the three checks above."""
    path = Path(folder) / "result.json"
    raw = json.loads(path.read_text(encoding="utf-8"))
    errors = sorted(_validator().iter_errors(raw), key=lambda e: list(e.absolute_path))
    assert not errors, [f"{'.'.join(map(str, e.absolute_path))}: {e.message[:200]}"
                        for e in errors[:5]]
    assert load(path).model_dump(mode="json") == raw, f"{path}: the record's round trip differs"
    return raw
