"""YAML loading that remembers where every key is, so errors can name the line.

The document is loaded with PyYAML's *safe* constructor only (no arbitrary Python objects). Next
to the data we build a map from each key path (a tuple of keys and list indices) to the 1-based
line of that key (or of the list item), used by :mod:`tcscframe.schema` to print
``FILE:LINE: dotted.path: message``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from .errors import ConfigurationError


class _LineLoader(yaml.SafeLoader):
    """SafeLoader whose composed nodes we walk for line numbers (construction stays safe)."""


def _walk(node, path, lines):
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            key = key_node.value
            child = path + (key,)
            lines[child] = key_node.start_mark.line + 1
            _walk(value_node, child, lines)
    elif isinstance(node, yaml.SequenceNode):
        for index, item in enumerate(node.value):
            child = path + (index,)
            lines[child] = item.start_mark.line + 1
            _walk(item, child, lines)


def load_yaml(path: str | Path) -> tuple[Any, dict[tuple, int]]:
    """Load ``path`` safely and return ``(data, lines)``.

    Raises
    ------
    ConfigurationError
        When the file cannot be read, is not valid YAML (with the line of the problem), holds
        more than one document, or a mapping repeats a key.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigurationError([(str(path), None, "", f"cannot read file: {exc.strerror}")]
                                 ) from None
    loader = _LineLoader(text)
    try:
        node = loader.get_single_node()
        lines: dict[tuple, int] = {}
        if node is not None:
            _check_duplicates(node, str(path))
            _walk(node, (), lines)
            data = loader.construct_document(node)
        else:
            data = None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = " ".join(p for p in (exc.context, exc.problem) if p)
        raise ConfigurationError([(str(path), line, "", f"invalid YAML: {problem}")]) from None
    except yaml.YAMLError as exc:
        raise ConfigurationError([(str(path), None, "", f"invalid YAML: {exc}")]) from None
    finally:
        loader.dispose()
    return data, lines


def _check_duplicates(node, file):
    """PyYAML silently keeps the last of repeated keys; in an experiment that hides mistakes."""
    if isinstance(node, yaml.MappingNode):
        seen = {}
        for key_node, value_node in node.value:
            if key_node.value in seen:
                raise ConfigurationError([(file, key_node.start_mark.line + 1, key_node.value,
                                           f"duplicate key (first at line {seen[key_node.value]})")])
            seen[key_node.value] = key_node.start_mark.line + 1
            _check_duplicates(value_node, file)
    elif isinstance(node, yaml.SequenceNode):
        for item in node.value:
            _check_duplicates(item, file)


def line_of(lines: dict[tuple, int], path: tuple) -> int | None:
    """Line of the longest prefix of ``path`` that is a known key (``None`` if none)."""
    for length in range(len(path), 0, -1):
        if tuple(path[:length]) in lines:
            return lines[tuple(path[:length])]
    return 1 if lines else None
