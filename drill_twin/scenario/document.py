"""A YAML document that remembers where each value was written, for one-line errors.

:func:`read_document` composes the file with PyYAML (safe) and converts the node tree to plain
Python values itself, keeping each node's line. ``doc.error(path, text)`` then builds a
:class:`ScenarioError` that names the file, the line and the key path
(``events[2].set.weight_on_bit_n``), so every complaint fits on one line and points at the
spot to fix.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any


class ScenarioError(ValueError):
    """A scenario file (or its combination with a case and run settings) is invalid.

    The message is one line: ``file:line: key.path: what is wrong``.
    """


KeyPath = tuple   # a key path: ("events", 2, "set", "weight_on_bit_n")


def key_path(path: KeyPath) -> str:
    """``("events", 2, "set", "x")`` -> ``events[2].set.x``."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


class Document:
    """Plain values of a YAML file plus the line of every key and list item."""

    def __init__(self, data: Any, lines: dict[KeyPath, int], source: str):
        self.data, self.lines, self.source = data, lines, source

    def line(self, path: KeyPath) -> int:
        """Line of ``path``, or of its nearest enclosing entry (1 for the top level)."""
        path = tuple(path)
        while path:
            if path in self.lines:
                return self.lines[path]
            path = path[:-1]
        return self.lines.get((), 1)

    def where(self, path: KeyPath) -> str:
        where = f"{self.source}:{self.line(path)}"
        return f"{where}: {key_path(path)}" if path else where

    def error(self, path: KeyPath, text: str) -> ScenarioError:
        return ScenarioError(f"{self.where(path)}: {text}")


def _one_line(exc) -> str:
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    return where + " ".join(str(problem).split())


def parse_document(text: str, source: str) -> Document:
    """Parse YAML text; raise :class:`ScenarioError` for bad YAML or a key written twice."""
    import yaml

    loader = yaml.SafeLoader(text)
    try:
        try:
            root = loader.get_single_node()
        except yaml.YAMLError as exc:
            raise ScenarioError(f"{source}: not valid YAML: {_one_line(exc)}") from None
        lines: dict[KeyPath, int] = {}

        def convert(node, path):
            lines.setdefault(path, node.start_mark.line + 1)
            if isinstance(node, yaml.MappingNode):
                out = {}
                for key_node, value_node in node.value:
                    key = loader.construct_object(key_node, deep=True)
                    if not isinstance(key, str):
                        raise ScenarioError(f"{source}:{key_node.start_mark.line + 1}: "
                                            f"keys must be names, got {key!r}")
                    if key in out:
                        raise ScenarioError(f"{source}:{key_node.start_mark.line + 1}: "
                                            f"{key_path(path + (key,))}: key given twice")
                    lines[path + (key,)] = key_node.start_mark.line + 1
                    out[key] = convert(value_node, path + (key,))
                return out
            if isinstance(node, yaml.SequenceNode):
                return [convert(item, path + (i,)) for i, item in enumerate(node.value)]
            try:
                return loader.construct_object(node, deep=True)
            except yaml.YAMLError as exc:
                raise ScenarioError(f"{source}:{node.start_mark.line + 1}: "
                                    f"{key_path(path)}: {_one_line(exc)}") from None

        data = None if root is None else convert(root, ())
    finally:
        loader.dispose()
    return Document(data, lines, source)


def read_document(path: str | Path) -> Document:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"scenario file not found: {p}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{p}: cannot read the scenario file: {exc}") from None
    return parse_document(text, str(p))
