"""YAML loading that remembers where every key is, so errors can name the line, and that is
bounded in time and memory whatever the file holds.

The document is loaded with PyYAML's *safe* constructor only (no arbitrary Python objects). Next
to the data we build a map from each key path (a tuple of keys and list indices) to the 1-based
line of that key (or of the list item), used by :mod:`tcscframe.schema` to print
``FILE:LINE: dotted.path: message``.

Limits (each refusal is a :class:`~tcscframe.errors.ConfigurationError` that says which):

- :data:`MAX_FILE_BYTES` of input (256 kB); the bytes must be UTF-8 (a UTF-8 byte-order mark is
  allowed); UTF-16/UTF-32 and NUL bytes are named as such.
- :data:`MAX_NODES` nodes (20 000) in the file, counted from the parser's events before
  anything is composed, and *after alias expansion*: an alias (``*ref``) counts the whole subtree
  it stands for each time it is used, so "billion laughs" documents (nested aliases that expand
  exponentially) are refused after a walk linear in the file's size, before anything is
  expanded. Recursive aliases are refused.
- :data:`MAX_DEPTH` levels of nesting.

The walks that check duplicate keys and record lines visit each composed node once: a subtree
reached again through an alias is not walked again (its errors are reported at the line of the
key that uses the alias).
"""

from __future__ import annotations

import codecs
from pathlib import Path
from typing import Any

import yaml

from .errors import ConfigurationError

#: Largest experiment file read, in bytes (the shipped cases are below 4 kB). PyYAML's pure-
#: Python scanner reads about 1 MB/s on a loaded machine: this bounds the parse to a fraction
#: of a second.
MAX_FILE_BYTES = 256_000
#: Largest document, in nodes after alias expansion (the shipped cases have below 450);
#: composition stops at this count too, so a file of many small nodes is refused early.
MAX_NODES = 20_000
#: Deepest nesting of mappings and lists (the shipped cases nest 6 levels).
MAX_DEPTH = 50


#: libyaml's safe loader when PyYAML was built with it: it composes a 256 kB file in
#: milliseconds where the pure-Python one takes seconds, and has its own nesting limit. Both
#: construct with PyYAML's SafeConstructor (no Python objects).
_SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _LineLoader(_SAFE_LOADER):
    """Safe loader whose composed nodes we walk for line numbers (construction stays safe)."""


_NODE_EVENTS = (yaml.ScalarEvent, yaml.SequenceStartEvent, yaml.MappingStartEvent,
                yaml.AliasEvent)


def _count_nodes(text: str, file: str) -> None:
    """Refuse a document of more than :data:`MAX_NODES` nodes from its parser events, before
    any node is composed: composing (and walking) 100 000 nodes takes seconds, counting events
    stops after the budget."""
    loader = _SAFE_LOADER(text)
    try:
        count = 0
        while loader.check_event():
            event = loader.get_event()
            if isinstance(event, _NODE_EVENTS):
                count += 1
                if count > MAX_NODES:
                    raise _error(file, event.start_mark.line + 1, f"the document has more "
                                 f"than {MAX_NODES} nodes; refused")
    finally:
        loader.dispose()


def _tab_hint(text: str, mark) -> str:
    """Name a tab when the line of a YAML error is indented with one (or the error is at
    one): PyYAML only says "found character that cannot start any token"."""
    if mark is None:
        return ""
    lines = text.splitlines()
    if not 0 <= mark.line < len(lines):
        return ""
    line = lines[mark.line]
    indent = line[:len(line) - len(line.lstrip(" \t"))]
    if "\t" in indent or line[mark.column:mark.column + 1] == "\t":
        column = (indent.index("\t") if "\t" in indent else mark.column) + 1
        return (f" (a tab character at column {column}: YAML indents with spaces only, "
                "never tabs)")
    return ""


def _error(file, line, message, path=""):
    return ConfigurationError([(file, line, path, message)])


def _line_at(raw: bytes, offset: int) -> int:
    return raw.count(b"\n", 0, offset) + 1


def decode(raw: bytes, file: str) -> str:
    """The text of an experiment file, or a :class:`ConfigurationError` that names the
    encoding problem and its line."""
    if raw.startswith((codecs.BOM_UTF32_LE, codecs.BOM_UTF32_BE)):
        raise _error(file, None, "the file is UTF-32 encoded; save it as UTF-8")
    if raw.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        raise _error(file, None, "the file is UTF-16 encoded; save it as UTF-8")
    nul = raw.find(b"\x00")
    if nul >= 0:
        raise _error(file, _line_at(raw, nul), "the file contains a NUL byte (a binary file, "
                     "or UTF-16 without a byte-order mark?); experiment files are UTF-8 text")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise _error(file, _line_at(raw, exc.start),
                     f"the file is not UTF-8: byte 0x{raw[exc.start]:02x} cannot be decoded "
                     f"(Latin-1 or Windows-1252?); save it as UTF-8") from None


def _read(path: Path) -> str:
    file = str(path)
    try:
        with open(path, "rb") as handle:
            raw = handle.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise _error(file, None, f"cannot read file: {exc.strerror or exc}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise _error(file, None, f"the file is larger than {MAX_FILE_BYTES} bytes; experiment "
                     f"files are small (point to large data with file names)")
    return decode(raw, file)


def _children(node):
    if isinstance(node, yaml.MappingNode):
        return [child for pair in node.value for child in pair]
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    return []


def check_bounds(root, file: str) -> None:
    """Refuse documents whose alias expansion exceeds :data:`MAX_NODES` nodes or whose nesting
    exceeds :data:`MAX_DEPTH`, and recursive aliases, in one pass over the composed nodes
    (shared subtrees are measured once: the walk is linear in the file, not in the
    expansion)."""
    size: dict[int, int] = {}
    depth: dict[int, int] = {}
    open_nodes: set[int] = set()
    stack = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            open_nodes.discard(key)
            children = _children(node)
            size[key] = 1 + sum(size[id(c)] for c in children)
            depth[key] = 1 + max((depth[id(c)] for c in children), default=0)
            line = node.start_mark.line + 1
            if size[key] > MAX_NODES:
                raise _error(file, line, f"the document expands to more than {MAX_NODES} "
                             f"nodes (YAML aliases count once per use); refused")
            if depth[key] > MAX_DEPTH:
                raise _error(file, line, f"nesting deeper than {MAX_DEPTH} levels; refused")
            continue
        if key in size:
            continue
        if key in open_nodes:
            raise _error(file, node.start_mark.line + 1, "recursive YAML alias (a node that "
                         "contains itself); refused")
        open_nodes.add(key)
        stack.append((node, True))
        stack.extend((child, False) for child in _children(node) if id(child) not in size)


def _dotted(path) -> str:
    return ".".join(str(p) for p in path)


def _walk(node, path, lines, file, seen):
    """Record the line of every key path and refuse duplicate or non-scalar keys; a node
    reached again through an alias is not walked again."""
    if id(node) in seen:
        return
    seen.add(id(node))
    if isinstance(node, yaml.MappingNode):
        first = {}
        for key_node, value_node in node.value:
            line = key_node.start_mark.line + 1
            if not isinstance(key_node, yaml.ScalarNode):
                raise _error(file, line, "a key must be plain text or a number", _dotted(path))
            key = key_node.value
            child = path + (key,)
            if key in first and key != "<<":
                raise _error(file, line, f"duplicate key (first at line {first[key]})",
                             _dotted(child))
            first[key] = line
            lines.setdefault(child, line)
            _walk(value_node, child, lines, file, seen)
    elif isinstance(node, yaml.SequenceNode):
        for index, item in enumerate(node.value):
            child = path + (index,)
            lines.setdefault(child, item.start_mark.line + 1)
            _walk(item, child, lines, file, seen)


def load_yaml(path: str | Path) -> tuple[Any, dict[tuple, int]]:
    """Load ``path`` safely and return ``(data, lines)``.

    Raises
    ------
    ConfigurationError
        When the file cannot be read, is too large, is not UTF-8, is not valid YAML (with the
        line of the problem), holds more than one document, exceeds the node or depth budget
        (see the module docstring), or a mapping repeats a key.
    """
    path = Path(path)
    file = str(path)
    text = _read(path)
    try:
        loader = _LineLoader(text)  # the reader checks every character here
    except yaml.reader.ReaderError as exc:
        raise _error(file, text.count("\n", 0, exc.position) + 1,
                     f"the file contains the control character U+{exc.character:04X}, which "
                     f"YAML does not allow") from None
    try:
        _count_nodes(text, file)
        node = loader.get_single_node()
        lines: dict[tuple, int] = {}
        if node is None:
            return None, lines
        check_bounds(node, file)
        _walk(node, (), lines, file, set())
        data = loader.construct_document(node)
    except ConfigurationError:
        raise
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = " ".join(p for p in (exc.context, exc.problem) if p)
        raise _error(file, line, f"invalid YAML: {problem}{_tab_hint(text, mark)}") from None
    except yaml.reader.ReaderError as exc:
        raise _error(file, text.count("\n", 0, exc.position) + 1,
                     f"the file contains the control character U+{exc.character:04X}, which "
                     f"YAML does not allow") from None
    except yaml.YAMLError as exc:
        raise _error(file, None, f"invalid YAML: {exc}") from None
    except RecursionError:
        raise _error(file, None, f"nesting deeper than {MAX_DEPTH} levels; refused") from None
    except (ValueError, TypeError, OverflowError) as exc:
        # the safe constructor's own conversions: an integer of more than 4300 digits, a
        # timestamp such as 2024-13-45
        raise _error(file, None, f"invalid YAML value: {exc}") from None
    finally:
        loader.dispose()
    return data, lines


def line_of(lines: dict[tuple, int], path: tuple) -> int | None:
    """Line of the longest prefix of ``path`` that is a known key (``None`` if none)."""
    for length in range(len(path), 0, -1):
        if tuple(path[:length]) in lines:
            return lines[tuple(path[:length])]
    return 1 if lines else None
