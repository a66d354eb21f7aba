"""Strict ``--params-file`` for the node scripts: the checks of :func:`~drill_twin.case.load_case`,
made before rclpy reads the file.

rclpy alone takes any YAML it can parse: it ignores unknown keys and entries, keeps the last of
two equal keys, fills a key the file leaves out from the node's default case, and reports a
malformed file with a traceback. So ``simulator_node``, ``controller_node`` and
``observer_node`` find the files in their ROS arguments (:func:`params_files`) and check each
(:func:`check_params_files`), exit 2 with one line if one is bad:

* the file: read as :func:`~drill_twin.case.loader.read_document` reads a case file (a key
  given twice, malformed YAML, two documents, an empty file);
* its top-level entries: each holds exactly ``ros__parameters``; an entry applies to this node
  if its name matches the node's full name as rcl matches it (``/**``, ``drill_simulator``,
  ``/ns/drill_simulator``, ``/**/drill_simulator``, ``*`` wildcards); an entry for another node
  is left to it, unless its name is a near miss of one of ours (a misspelt node name);
* the keys of the entries that apply: a case key, a run row of :mod:`drill_twin.run.schema`
  this node declares (a wildcard entry may also hold the other nodes' rows), a control law's
  gain (controller, wildcard entries) or ``use_sim_time``; any other is unknown, with the
  closest name as a suggestion. Run rows are checked by their own rule, gains are doubles;
* case keys: a file that gives any gives them all and is checked as ``load_case`` checks a
  case file, with the same messages. Its case becomes the node's base (``case_base``), so a key
  it leaves out is the schema's default, never another case's value.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any, Mapping

from drill_twin.case import Case, CaseError, case_keys
from drill_twin.case.loader import (entry_parameters, read_document, shown, unknown_keys_error,
                                    validate_parameters)
from drill_twin.run import schema

NODE_NAMES = {schema.SIMULATOR: "drill_simulator", schema.CONTROLLER: "drill_controller",
              schema.OBSERVER: "drill_observer"}
# ROS arguments that take a value (rcl's own list); the others are flags
_VALUE_OPTIONS = {"-p", "--param", "-r", "--remap", "--params-file", "-e", "--enclave",
                  "--log-level", "--log-config-file", "--log-file-name"}
_STANDARD = {"use_sim_time": bool}          # rclpy declares it on every node


def ros_arguments(argv) -> list[str]:
    """The tokens of every ``--ros-args`` section of ``argv`` (up to ``--`` or the end)."""
    tokens, inside = [], False
    for token in argv:
        if token == "--ros-args":
            inside = True
        elif inside and token == "--":
            inside = False
        elif inside:
            tokens.append(token)
    return tokens


def _options(tokens):
    """(option, value) pairs of the ROS arguments; a flag has the value None."""
    it = iter(tokens)
    for token in it:
        if token in _VALUE_OPTIONS:
            value = next(it, None)
            if value is None:
                raise CaseError(f"the ROS argument {token} needs a value")
            yield token, value
        else:
            yield token, None


def params_files(argv) -> list[str]:
    """The ``--params-file`` arguments, in order."""
    return [v for opt, v in _options(ros_arguments(argv)) if opt == "--params-file"]


def node_full_name(argv, default_name: str) -> str:
    """``/namespace/name`` of the node, after ``-r __node:=`` and ``-r __ns:=`` remaps."""
    name, namespace = default_name, "/"
    for opt, value in _options(ros_arguments(argv)):
        if opt not in ("-r", "--remap") or ":=" not in value:
            continue
        lhs, rhs = value.split(":=", 1)
        target, _, key = lhs.rpartition(":")
        if target and target != default_name:
            continue
        if key == "__node":
            name = rhs
        elif key == "__ns":
            namespace = rhs if rhs.startswith("/") else "/" + rhs
    return namespace.rstrip("/") + "/" + name


def entry_matches(pattern: str, full_name: str) -> bool:
    """Whether a parameter file's entry name applies to the node ``full_name`` (rcl's rule:
    ``**`` matches any part of the name, ``*`` one token; a name without a leading ``/`` is
    absolute)."""
    text = pattern if pattern.startswith("/") else "/" + pattern
    regex = "".join(".*" if part == "**" else "[^/]*" if part == "*" else re.escape(part)
                    for part in re.split(r"(\*\*|\*)", text))
    return re.fullmatch(regex, full_name) is not None


def _gain_names() -> frozenset:
    from drill_twin.control import LAWS

    return frozenset(g for law in LAWS.values() for g in law.gain_names)


def _allowed(node_key: str, wildcard: bool) -> dict[str, Any]:
    """{name: row, float (a gain) or bool (use_sim_time)} of the run keys an entry may hold."""
    allowed: dict[str, Any] = dict(_STANDARD)
    for row in schema.PARAMS:
        if node_key in row.nodes or (wildcard and row.nodes):
            allowed[row.name] = row
    if node_key == schema.CONTROLLER or wildcard:
        allowed.update(dict.fromkeys(_gain_names(), float))
    return allowed


def _check_run_value(name: str, rule, value, source: str) -> None:
    double = rule is float or (isinstance(rule, schema.Param) and rule.kind is float)
    if double and isinstance(value, int) and not isinstance(value, bool) \
            and value.bit_length() <= 64:
        raise CaseError(f"{source}: {name} must be a double, got integer {value} (write "
                        f"{value}.0, not {value}: ROS 2 reads it as an integer)")
    if isinstance(rule, schema.Param):
        try:
            rule.check(value)
        except schema.ParamError as exc:
            raise CaseError(f"{source}: {exc}") from None
    elif rule is bool:
        if not isinstance(value, bool):
            raise CaseError(f"{source}: {name} must be true or false, got {shown(value)}")
    elif isinstance(value, bool) or not isinstance(value, float) or not math.isfinite(value):
        raise CaseError(f"{source}: {name} must be a finite double, got "
                        f"{type(value).__name__} {shown(value)}")


def _near_miss(name: str) -> str | None:
    """One of our node names that ``name`` (an entry's last part) nearly spells, or None."""
    from difflib import get_close_matches

    if "*" in name or name in NODE_NAMES.values():
        return None
    close = get_close_matches(name, list(NODE_NAMES.values()), n=1, cutoff=0.8)
    return close[0] if close else None


def check_params_file(path: str, node_key: str, full_name: str) -> Case | None:
    """Check one parameter file for the node ``full_name``; the case it gives (None if it
    gives no case key). Raises :class:`CaseError` with the one-line message."""
    p = Path(path)
    if not p.is_file():
        raise CaseError(f"parameter file not found: {p}")
    source = str(p)
    doc = read_document(p)
    if not isinstance(doc, Mapping) or not doc:
        raise CaseError(f"{source}: expected one top-level entry such as '/**:' holding "
                        f"'ros__parameters:', got {type(doc).__name__}"
                        f"{' with 0 entries' if isinstance(doc, Mapping) else ''}")
    merged: dict[str, Any] = {}
    allowed: dict[str, Any] = {}
    for entry, body in doc.items():
        params = entry_parameters(entry, body, source)
        if not isinstance(entry, str):
            raise CaseError(f"{source}: entry {shown(entry)} must be a node name such as "
                            f"'/**' or '{NODE_NAMES[node_key]}'")
        if not entry_matches(entry, full_name):
            near = _near_miss(entry.rsplit("/", 1)[-1])
            if near is not None:
                raise CaseError(f"{source}: entry {shown(entry)} names no node (did you mean "
                                f"'{near}'?)")
            continue
        allowed.update(_allowed(node_key, "*" in entry))
        merged.update(params)
    case_names = {k.name for k in case_keys()}    # asked now: a law's keys included
    unknown = sorted((k for k in merged if k not in case_names and k not in allowed), key=str)
    if unknown:
        raise unknown_keys_error(unknown, sorted(case_names | set(allowed)), source)
    for name, value in merged.items():
        if name in allowed:
            _check_run_value(name, allowed[name], value, source)
    case_params = {k: v for k, v in merged.items() if k in case_names}
    if not case_params:
        return None
    return Case(**validate_parameters(case_params, source))


def check_params_files(argv, node_key: str) -> Case | None:
    """Check every ``--params-file`` of ``argv`` for the node ``node_key`` (a key of
    :data:`drill_twin.run.schema.NODES`); the case of the last one that gives one, or None.
    Raises :class:`CaseError` with the one-line message."""
    full_name = node_full_name(argv, NODE_NAMES[node_key])
    base = None
    for path in params_files(argv):
        case = check_params_file(path, node_key, full_name)
        base = case if case is not None else base
    return base
