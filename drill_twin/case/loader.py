"""Strict loading of case files (ROS 2 parameter-file YAML) and of plain dicts.

A case file has exactly one top-level entry (``/**`` or a node name) holding
``ros__parameters``. Every required key of :func:`drill_twin.case.schema.case_keys` (the
schema's own and the bit-rock laws') must be present, no other key may be, and each value
must have its type and lie in its range. Any violation
raises :class:`CaseError` naming the key; nothing is loaded half-way. The parameters this
module checks become a :class:`~drill_twin.case.Case` in :func:`drill_twin.case.derived.load_case`.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path
from typing import Any, Mapping

from drill_twin.case.errors import CaseError
from drill_twin.case.schema import DIAMETER_PAIRS, MIN_WALL_M, case_keys, keys_by_name
from drill_twin.case.string import check_string

MAX_ARRAY = 1000   # sections or survey stations in one case

SHIPPED_ALIASES = {
    "case1": "case1_500m",
    "case2": "case2_2000m",
    "case3": "case3_5700m",
    "case4": "case4_deviated_4700m",
}


def _config_dirs() -> list[Path]:
    dirs = []
    if os.environ.get("DRILL_TWIN_CONFIG_DIR"):
        dirs.append(Path(os.environ["DRILL_TWIN_CONFIG_DIR"]))
    here = Path(__file__).resolve()
    dirs.append(here.parents[2] / "config")  # source tree / editable install
    # colcon/setup.py install: <prefix>/lib/pythonX.Y/site-packages/drill_twin/case/loader.py
    # (a shallow source checkout such as /src/drill_twin/case has fewer parents: skip it)
    if len(here.parents) > 5:
        dirs.append(here.parents[5] / "share" / "drill_twin" / "config")
    dirs.append(Path(sys.prefix) / "share" / "drill_twin" / "config")  # pip into a venv
    return dirs


def shipped_cases() -> dict[str, Path]:
    """Names of the case files shipped in ``config/``, mapped to their paths."""
    found: dict[str, Path] = {}
    for d in _config_dirs():
        if d.is_dir():
            for p in sorted(d.glob("*.yaml")):
                found.setdefault(p.stem, p)
    return found


def case_path(name_or_path: str | os.PathLike) -> Path:
    """Resolve a shipped case name (``case2`` or ``case2_2000m``) or a file path."""
    text = str(name_or_path)
    p = Path(text)
    if p.suffix in (".yaml", ".yml") or os.sep in text:
        if not p.is_file():
            raise CaseError(f"case file not found: {p}")
        return p
    shipped = shipped_cases()
    stem = SHIPPED_ALIASES.get(text, text)
    if stem not in shipped:
        names = ", ".join(sorted(set(SHIPPED_ALIASES) | set(shipped)))
        raise CaseError(f"unknown case {text!r}; shipped cases are: {names}; or give a .yaml path")
    return shipped[stem]


def ros_parameters(doc: Any, source: str) -> Mapping[str, Any]:
    if not isinstance(doc, Mapping) or len(doc) != 1:
        raise CaseError(f"{source}: expected one top-level entry such as '/**:' holding "
                        f"'ros__parameters:', got {type(doc).__name__}"
                        f"{' with ' + str(len(doc)) + ' entries' if isinstance(doc, Mapping) else ''}")
    (node_key, body), = doc.items()
    return entry_parameters(node_key, body, source)


def entry_parameters(node_key: Any, body: Any, source: str) -> Mapping[str, Any]:
    """The ``ros__parameters`` mapping of one top-level entry of a parameter file."""
    if not isinstance(body, Mapping) or "ros__parameters" not in body or len(body) != 1:
        raise CaseError(f"{source}: {shown(node_key)} must hold exactly one key, "
                        f"'ros__parameters'")
    params = body["ros__parameters"]
    if not isinstance(params, Mapping):
        raise CaseError(f"{source}: 'ros__parameters' must be a mapping of key: value")
    return params


def _number_text(x: float) -> str:
    """A bound as people write it: 20000, 0.01, 1e7 (not 1e+07)."""
    text = f"{x:.6g}"
    return text.replace("e+0", "e").replace("e+", "e").replace("e-0", "e-")


def shown(value: Any, limit: int = 60) -> str:
    """``repr(value)`` cut to one short line (a huge integer is not even converted)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 200:
        return f"an integer of ~{int(value.bit_length() * 0.30103)} digits"
    try:
        text = repr(value)
    except Exception:  # a broken __repr__ must not replace the error being reported
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[:limit - 3] + "..."


def range_text(key) -> str:
    """``[1, 20000] m`` or ``(0, 2]``: the key's allowed interval with its unit."""
    lo = "-inf" if key.minimum is None else _number_text(key.minimum)
    hi = "inf" if key.maximum is None else _number_text(key.maximum)
    unit = "" if key.unit == "-" else f" {key.unit}"
    return f"{'(' if key.exclusive_min or key.minimum is None else '['}{lo}, {hi}" \
           f"{')' if key.maximum is None else ']'}{unit}"


def range_error(name: str, value: Any, source: str, what: str | None = None) -> CaseError:
    """The one out-of-range message: key, interval with unit, why, and the value given.

    ``what`` names an array element (``'section_lengths_m'[2]``) instead of the key."""
    key = keys_by_name()[name]
    why = f" ({key.why})" if key.why else ""
    return CaseError(f"{source}: {what or repr(name)} must be in {range_text(key)}{why}, "
                     f"got {shown(value)}")


def _in_range(key, value: float) -> bool:
    if key.zero_allowed and value == 0.0:       # 0: the default, derived from geometry
        return True
    if key.minimum is not None and (value < key.minimum or
                                    (key.exclusive_min and value == key.minimum)):
        return False
    return key.maximum is None or value <= key.maximum


def _check_string(key, value: Any, source: str, what: str) -> str:
    if not isinstance(value, str):
        raise CaseError(f"{source}: {what} must be a string, got {shown(value)}")
    if not value.isprintable() or not _in_range(key, len(value)):
        raise CaseError(f"{source}: {what} must be {key.why or 'a printable string'}, "
                        f"got {shown(value)}")
    return value


def _check_item(key, value: Any, source: str, what: str) -> Any:
    if key.kind is str:
        return _check_string(key, value, source, what)
    if isinstance(value, bool) or not isinstance(value, float):
        hint = ""
        if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() <= 64:
            hint = f" (write {value}.0, not {value}: ROS 2 reads it as an integer)"
        raise CaseError(f"{source}: {what} must be a double [{key.unit}], "
                        f"got {type(value).__name__} {shown(value)}{hint}")
    if not math.isfinite(value):
        raise CaseError(f"{source}: {what} must be finite, got {value!r}")
    if not _in_range(key, value):
        raise range_error(key.name, value, source, what)
    return float(value)   # a plain float, also for a numpy double


def _check_array(key, value: Any, source: str) -> tuple:
    """A ROS 2 double or string array: a YAML list, a tuple, an ``array.array`` or a numpy
    array. Empty is the key's default (what ``to_dict()`` gives back for a key left out)."""
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__len__") \
            or not hasattr(value, "__iter__"):
        kind, example = ("string", '"a", "b"') if key.kind is str else ("double", "1.0, 2.0")
        raise CaseError(f"{source}: '{key.name}' must be an array of {kind}s [{key.unit}] "
                        f"such as [{example}], got {type(value).__name__} {shown(value)}")
    try:
        n = len(value)               # the size first: a million entries are not copied
    except Exception:  # a broken __len__
        n = MAX_ARRAY + 1
    if n > MAX_ARRAY:
        raise CaseError(f"{source}: '{key.name}' has {n} entries; at most "
                        f"{MAX_ARRAY} (one per section or survey station)")
    items = list(value)
    if key.kind is float:
        ints = [v for v in items if isinstance(v, int) and not isinstance(v, bool)]
        if ints and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items) \
                and ints[0].bit_length() <= 64:
            raise CaseError(f"{source}: '{key.name}' must be an array of doubles [{key.unit}], "
                            f"got integer {ints[0]} (write {ints[0]}.0, not {ints[0]}: ROS 2 "
                            f"reads a list of integers as an integer array)")
    return tuple(_check_item(key, v, source, f"'{key.name}'[{i}]") for i, v in enumerate(items))


def _check_value(key, value: Any, source: str) -> Any:
    if key.array:
        return _check_array(key, value, source)
    return _check_item(key, value, source, repr(key.name))


def unknown_keys_error(unknown, known, source: str) -> CaseError:
    """The one message for unknown keys, each with the closest known name if there is one."""
    from difflib import get_close_matches

    hints = []
    for u in unknown:
        close = get_close_matches(u, list(known), n=1) if isinstance(u, str) else []
        hints.append(shown(u) + (f" (did you mean '{close[0]}'?)" if close else ""))
    return CaseError(f"{source}: unknown key(s) {', '.join(hints)}")


def validate_parameters(params: Mapping[str, Any], source: str = "case") -> dict[str, Any]:
    """Check a full parameter mapping against the schema and return a clean copy."""
    if not isinstance(params, Mapping):
        raise CaseError(f"{source}: expected a mapping of key: value, got {type(params).__name__}")
    keys = case_keys()                 # asked now: a law registered since has its keys here
    names = keys_by_name()
    unknown = sorted((k for k in params if k not in names), key=str)
    if unknown:
        raise unknown_keys_error(unknown, names, source)
    missing = [k.name for k in keys if k.name not in params and not k.optional]
    if missing:
        raise CaseError(f"{source}: missing key(s) {', '.join(repr(m) for m in missing)}")
    clean = {k.name: _check_value(k, params[k.name], source) if k.name in params
             else k.default for k in keys}
    for inner, outer in DIAMETER_PAIRS:
        if clean[inner] > clean[outer] - 2.0 * MIN_WALL_M:
            raise CaseError(f"{source}: '{inner}' ({clean[inner]} m) must be smaller than "
                            f"'{outer}' ({clean[outer]} m) by two walls of at least "
                            f"{MIN_WALL_M * 1e3:g} mm")
    if clean["coulomb_friction_coefficient"] > clean["static_friction_coefficient"]:
        raise CaseError(f"{source}: 'coulomb_friction_coefficient' "
                        f"({clean['coulomb_friction_coefficient']}) must not exceed "
                        f"'static_friction_coefficient' ({clean['static_friction_coefficient']})")
    if clean["axial_dynamics"] not in (0.0, 1.0):
        raise CaseError(f"{source}: 'axial_dynamics' is a switch, 0.0 (off) or 1.0 (on), got "
                        f"{clean['axial_dynamics']!r}")
    if clean["axial_dynamics"] == 1.0 and clean["bit_rock_law"] != "rgd":
        raise CaseError(f"{source}: axial_dynamics 1.0 needs bit_rock_law: rgd (the weight on "
                        f"bit then comes from the cutting law), got {clean['bit_rock_law']}")
    check_string(clean, source)
    return clean


def read_document(path: Path) -> Any:
    """The one YAML document of a case or parameter file, read strictly by the one YAML
    reader (:mod:`drill_twin.files.safe_yaml`: a key given twice, malformed YAML, too big,
    too deep or too many aliases, two documents or an empty file are errors). Raises
    :class:`CaseError`."""
    import yaml

    from drill_twin.files import safe_yaml

    try:
        text = safe_yaml.read_text(path)
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(f"{path}: cannot read the case file: {exc}") from None
    except yaml.YAMLError as exc:
        raise CaseError(f"{path}: not valid YAML for a case: "
                        f"{safe_yaml.problem_text(exc)}") from None
    try:
        docs = safe_yaml.load_all(text)
    except yaml.YAMLError as exc:
        raise CaseError(f"{path}: not valid YAML: {safe_yaml.problem_text(exc)}") from None
    except RecursionError:
        raise CaseError(f"{path}: not valid YAML for a case: nested too deeply") from None
    except ValueError as exc:  # e.g. an integer beyond Python's 4300-digit conversion limit
        raise CaseError(f"{path}: not valid YAML for a case: {shown(str(exc), 120)}") from None
    if len(docs) > 1:
        raise CaseError(f"{path}: holds {len(docs)} YAML documents (separated by '---'); "
                        f"a case file holds one")
    doc = docs[0] if docs else None
    if doc is None:
        raise CaseError(f"{path}: the file is empty; expected '/**:' holding 'ros__parameters:'")
    return doc
