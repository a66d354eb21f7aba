"""Strict loading of case files (ROS 2 parameter-file YAML) and of plain dicts.

A case file has exactly one top-level entry (``/**`` or a node name) holding
``ros__parameters``. Every key of :data:`drill_twin.case.schema.CASE_KEYS` must be present,
no other key may be, and each value must have its type and lie in its range. Any violation
raises :class:`CaseError` naming the key; nothing is loaded half-way.
"""

from __future__ import annotations

import math
import numbers
import os
import sys
from pathlib import Path
from typing import Any, Mapping

from drill_twin.case.schema import CASE_KEYS, DIAMETER_PAIRS, KEYS_BY_NAME
from drill_twin.case.string import check_string

SHIPPED_ALIASES = {
    "case1": "case1_500m",
    "case2": "case2_2000m",
    "case3": "case3_5700m",
    "case4": "case4_deviated_4700m",
}


class CaseError(ValueError):
    """A case file or parameter set is invalid. The message names the key and the fix."""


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
            for p in sorted(d.glob("case*.yaml")):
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


def _ros_parameters(doc: Any, source: str) -> Mapping[str, Any]:
    if not isinstance(doc, Mapping) or len(doc) != 1:
        raise CaseError(f"{source}: expected one top-level entry such as '/**:' holding "
                        f"'ros__parameters:', got {type(doc).__name__}"
                        f"{' with ' + str(len(doc)) + ' entries' if isinstance(doc, Mapping) else ''}")
    (node_key, body), = doc.items()
    if not isinstance(body, Mapping) or "ros__parameters" not in body or len(body) != 1:
        raise CaseError(f"{source}: '{node_key}' must hold exactly one key, 'ros__parameters'")
    params = body["ros__parameters"]
    if not isinstance(params, Mapping):
        raise CaseError(f"{source}: 'ros__parameters' must be a mapping of key: value")
    return params


def _check_value(name: str, value: Any, source: str) -> Any:
    key = KEYS_BY_NAME[name]
    if key.array:
        return _check_array(key, value, source)
    return _check_scalar(key, value, source, f"'{name}'")


def _check_array(key, value: Any, source: str) -> tuple:
    """A ROS 2 double or string array: a YAML list, a tuple, an ``array.array`` or numpy array."""
    kind = "string" if key.kind is str else "double"
    example = '"a", "b"' if key.kind is str else "1.0, 2.0"
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__len__") \
            or not hasattr(value, "__iter__"):
        raise CaseError(f"{source}: '{key.name}' must be an array of {kind}s [{key.unit}] such "
                        f"as [{example}], got "
                        f"{type(value).__name__} {value!r}")
    items = list(value)   # empty: the default (what to_dict() gives back for a key left out)
    if key.kind is float:
        ints = [v for v in items if isinstance(v, numbers.Integral) and not isinstance(v, bool)]
        if ints and all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in items):
            raise CaseError(f"{source}: '{key.name}' must be an array of doubles [{key.unit}], "
                            f"got integer {ints[0]} (write {ints[0]}.0, not {ints[0]}: ROS 2 "
                            f"reads a list of integers as an integer array)")
    return tuple(_check_scalar(key, v, source, f"'{key.name}'[{i}]")
                 for i, v in enumerate(items))


def _check_scalar(key, value: Any, source: str, what: str) -> Any:
    name = what
    if key.kind is str:
        if not isinstance(value, str):
            raise CaseError(f"{source}: {name} must be a string, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, float):
        hint = f" (write {value}.0, not {value}: ROS 2 reads it as an integer)" \
            if isinstance(value, int) and not isinstance(value, bool) else ""
        raise CaseError(f"{source}: {name} must be a double [{key.unit}], "
                        f"got {type(value).__name__} {value!r}{hint}")
    value = float(value)
    if not math.isfinite(value):
        raise CaseError(f"{source}: {name} must be finite, got {value!r}")
    if key.minimum is not None and key.maximum is not None and not key.exclusive_min:
        if not key.minimum <= value <= key.maximum:
            raise CaseError(f"{source}: {name} must be in [{key.minimum:g}, {key.maximum:g}] "
                            f"[{key.unit}], got {value!r}")
        return value
    if key.minimum is not None:
        if key.exclusive_min and value <= key.minimum:
            raise CaseError(f"{source}: {name} must be > {key.minimum} [{key.unit}], got {value!r}")
        if value < key.minimum:
            raise CaseError(f"{source}: {name} must be >= {key.minimum} [{key.unit}], got {value!r}")
    if key.maximum is not None and value > key.maximum:
        raise CaseError(f"{source}: {name} must be at most {key.maximum:g} [{key.unit}], "
                        f"got {value!r}")
    return value


def validate_parameters(params: Mapping[str, Any], source: str = "case") -> dict[str, Any]:
    """Check a full parameter mapping against the schema and return a clean copy."""
    unknown = sorted(set(params) - set(KEYS_BY_NAME))
    if unknown:
        from difflib import get_close_matches
        hints = []
        for u in unknown:
            close = get_close_matches(u, KEYS_BY_NAME, n=1)
            hints.append(f"'{u}'" + (f" (did you mean '{close[0]}'?)" if close else ""))
        raise CaseError(f"{source}: unknown key(s) {', '.join(hints)}")
    missing = [k.name for k in CASE_KEYS if k.name not in params and not k.optional]
    if missing:
        raise CaseError(f"{source}: missing key(s) {', '.join(repr(m) for m in missing)}")
    clean = {k.name: _check_value(k.name, params[k.name], source) if k.name in params
             else k.default for k in CASE_KEYS}
    for inner, outer in DIAMETER_PAIRS:
        if clean[inner] >= clean[outer]:
            raise CaseError(f"{source}: '{inner}' ({clean[inner]} m) must be smaller than "
                            f"'{outer}' ({clean[outer]} m)")
    if clean["coulomb_friction_coefficient"] > clean["static_friction_coefficient"]:
        raise CaseError(f"{source}: 'coulomb_friction_coefficient' "
                        f"({clean['coulomb_friction_coefficient']}) must not exceed "
                        f"'static_friction_coefficient' ({clean['static_friction_coefficient']})")
    check_string(clean, source)
    return clean


def _yaml_problem(exc) -> str:
    """PyYAML's multi-line report as one line: what is wrong and where."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    return where + " ".join(str(problem).split())


def _strict_loader():
    """A safe YAML loader that rejects a key written twice (PyYAML keeps the last silently)."""
    import yaml

    class StrictLoader(yaml.SafeLoader):
        def construct_mapping(self, node, deep=False):
            seen = set()
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=deep)
                if not isinstance(key, (str, int, float, bool)):
                    continue  # unhashable keys: SafeLoader reports them itself
                if key in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"key {key!r} is given twice", key_node.start_mark)
                seen.add(key)
            return super().construct_mapping(node, deep=deep)

    return StrictLoader


def load_case(name_or_path: str | os.PathLike = "case2"):
    """Load and validate a case: a shipped name (``"case2"``) or a path to a YAML file.

    Returns a :class:`drill_twin.case.Case`. Raises :class:`CaseError` on any bad input.
    """
    import yaml

    from drill_twin.case.derived import Case

    path = case_path(name_or_path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(f"{path}: cannot read the case file: {exc}") from None
    try:
        doc = yaml.load(text, Loader=_strict_loader())
    except yaml.YAMLError as exc:
        raise CaseError(f"{path}: not valid YAML: {_yaml_problem(exc)}") from None
    if doc is None:
        raise CaseError(f"{path}: the file is empty; expected '/**:' holding 'ros__parameters:'")
    params = validate_parameters(_ros_parameters(doc, str(path)), str(path))
    return Case(**params)
