"""Write a case as a ROS 2 parameter file that :func:`~drill_twin.case.load_case` loads.

Given the file the case came from, the new file keeps its text (comments, key order,
layout) and replaces only the values that changed, each followed by a note; otherwise it is
written from the schema, one commented line per key. Doubles are written as doubles
(``1.0``, ``1.0e-05``: ROS 2 and PyYAML read ``1e-05`` as a string and ``1`` as an integer).
The file is loaded back before it is kept, so what is on disk is what the caller meant.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from drill_twin.case.schema import case_keys
from drill_twin.files.atomic import write_text


def format_double(value: float, digits: int | None = None) -> str:
    """``value`` as a YAML/ROS 2 double: rounded to ``digits`` significant digits, or (None)
    the shortest text that reads back as exactly ``value``."""
    text = repr(float(value)) if digits is None else f"{float(value):.{digits}g}"
    mantissa, _, exponent = text.partition("e")
    if "." not in mantissa:
        mantissa += ".0"
    if exponent:
        sign = "-" if exponent.startswith("-") else "+"
        return f"{mantissa}e{sign}{exponent.lstrip('+-').lstrip('0') or '0'}"
    return mantissa


def _value_text(key, value, digits: int | None = None) -> str:
    if key.array:        # a ROS 2 double or string array (never empty: left out instead)
        return "[" + ", ".join(_value_text(_ITEM[key.kind], v, digits) for v in value) + "]"
    if key.kind is str:
        return '"' + str(value).replace('"', '\\"') + '"'
    return format_double(value, digits)


class _Item:
    """One element of an array key, for :func:`_value_text`."""

    def __init__(self, kind):
        self.kind, self.array = kind, False


_ITEM = {str: _Item(str), float: _Item(float)}


def _from_schema(values: dict, notes: dict) -> list[str]:
    lines = ["/**:", "  ros__parameters:"]
    for key in case_keys():
        if key.array and not values[key.name]:
            continue     # an empty array is the key's default, and ROS 2 cannot type it
        note = f"; {notes[key.name]}" if key.name in notes else ""
        lines.append(f"    {key.name}: {_value_text(key, values[key.name])}"
                     f"    # {key.description} [{key.unit}]{note}")
    return lines


def _replace_values(source: str, changed: dict, notes: dict) -> list[str] | None:
    """The source's lines with the changed keys' values replaced; None if a key is not on
    a line of its own."""
    lines = source.splitlines()
    for name, text in changed.items():
        pattern = re.compile(rf"^(\s+{re.escape(name)}:\s*)([^#\s][^#]*?)(\s*)(#.*)?$")
        hits = [i for i, line in enumerate(lines) if pattern.match(line)]
        if len(hits) != 1:
            return None
        m = pattern.match(lines[hits[0]])
        head, old, pad, comment = m.group(1), m.group(2), m.group(3), m.group(4)
        pad = " " * max(1, len(old) + len(pad) - len(text)) if comment else ""
        comment = comment or "#"
        note = f"; {notes[name]}" if name in notes else ""
        lines[hits[0]] = f"{head}{text}{pad}{comment}{note}"
    return lines


def case_yaml(case, source_text: str | None = None, header: list[str] = (),
              notes: dict | None = None, digits: int = 6) -> str:
    """The text of ``case`` as a case file (see the module doc). ``notes``: key -> a short
    remark appended to its comment; ``header``: comment lines put first."""
    values, notes = case.to_dict(), dict(notes or {})
    lines = None
    if source_text is not None:
        from drill_twin.case.loader import ros_parameters
        from drill_twin.files import safe_yaml

        old = ros_parameters(safe_yaml.load(source_text), "source")
        changed = {}
        for key in case_keys():
            before = old.get(key.name, key.default if key.optional else None)
            if isinstance(before, list):
                before = tuple(before)
            if before != values[key.name]:
                changed[key.name] = _value_text(key, values[key.name], digits)
        lines = _replace_values(source_text, changed, notes)
    if lines is None:
        lines = _from_schema(values, notes)
    return "\n".join([f"# {h}" if h else "#" for h in header] + lines) + "\n"


def write_case(case, path, source_path=None, header: list[str] = (), notes=None,
               digits: int = 6):
    """Write ``case`` to ``path`` and load it back; returns the loaded case.

    Floats that changed from the source are rounded to ``digits`` significant digits, so the
    loaded case holds those rounded values. Raises WriteError if the file cannot be written,
    CaseError if it would not load (it is then removed)."""
    from drill_twin.case.derived import load_case
    from drill_twin.case.errors import CaseError

    source = Path(source_path).read_text(encoding="utf-8") if source_path else None
    text = case_yaml(case, source, list(header), notes, digits)
    path = Path(path)
    write_text(path, text)
    try:
        loaded = load_case(path)
    except CaseError:
        path.unlink(missing_ok=True)
        raise
    given = loaded.to_dict()          # as given: an override key not given reads back as 0
    for name, value in case.to_dict().items():
        got = given[name]
        if isinstance(value, float) and not math.isclose(got, value, rel_tol=10 ** (1 - digits)):
            path.unlink(missing_ok=True)
            raise CaseError(f"{path}: {name} reads back as {got!r}, not {value!r}")
    return loaded
