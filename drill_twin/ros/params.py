"""Node parameters: the run rows of :mod:`drill_twin.run.schema` and the case YAML keys,
declared with descriptors, and their live validation.

Run parameters (``dt_s``, ``publish_rate_hz``, ``controller``, ...): a node declares the rows
of :data:`drill_twin.run.schema.PARAMS` that list it (:func:`declare_run_parameters`) and
checks them, at start and on a live change, with the rows' own :meth:`Param.check`, so it
refuses a bad value with the same message as :class:`~drill_twin.rig.RigConfig` and the CLI.
Their descriptors carry the unit in the description and the range or choices as
``additional_constraints`` text, not as a ``floating_point_range``: rclpy checks such a range
before the node's callback and refuses in its own words ("out of range Min: ..."), which the
CLI could not repeat. A read-only row is ``read_only`` (rclpy refuses a live change).

Case keys: a node declares ``case`` (a shipped name or a YAML path) and then every key of
:func:`drill_twin.case.case_keys` (the schema's and the registered bit-rock laws'), with
the chosen case's values as defaults. A
``--params-file config/case2_2000m.yaml`` (the same file :func:`~drill_twin.case.load_case`
reads) sets them all; its ``/**`` entry reaches every node. Descriptors carry the unit and the
schema's range; cross-key rules (inner < outer diameter, mu_cb <= mu_sb, ...) are checked by
building a new :class:`~drill_twin.case.Case` with :meth:`Case.with_changes`, whose
:class:`~drill_twin.case.CaseError` message becomes the rejection reason.
"""

from __future__ import annotations

import sys

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import ParameterException

from drill_twin.case import Case, CaseError, case_keys, load_case
from drill_twin.case.loader import validate_parameters
from drill_twin.run.schema import BY_NAME, Param, ParamError, node_params

_BIG = sys.float_info.max
_ROS_TYPES = {float: ParameterType.PARAMETER_DOUBLE, int: ParameterType.PARAMETER_INTEGER,
              str: ParameterType.PARAMETER_STRING, bool: ParameterType.PARAMETER_BOOL}


def float_descriptor(description: str, lo: float = -_BIG, hi: float = _BIG,
                     read_only: bool = False) -> ParameterDescriptor:
    return ParameterDescriptor(type=ParameterType.PARAMETER_DOUBLE, description=description,
                               read_only=read_only, floating_point_range=[
                                   FloatingPointRange(from_value=lo, to_value=hi, step=0.0)])


def str_descriptor(description: str, read_only: bool = False) -> ParameterDescriptor:
    return ParameterDescriptor(type=ParameterType.PARAMETER_STRING, description=description,
                               read_only=read_only)


def run_descriptor(row: Param) -> ParameterDescriptor:
    """The ROS descriptor of a run row: type, description with unit, constraint as text."""
    return ParameterDescriptor(type=_ROS_TYPES[row.kind], description=row.help(),
                               additional_constraints=row.constraint(),
                               read_only=not row.live)


def declare_run_parameters(node, node_key: str) -> dict:
    """Declare the run rows of ``node_key`` (``"simulator"``, ``"controller"``) on ``node``;
    return their checked values, {name: value}. Raises :class:`ParamError`."""
    return {row.name: declare_run_parameter(node, row.name) for row in node_params(node_key)}


def declare_run_parameter(node, name: str):
    """Declare run row ``name`` (unless ``node`` has already) and return its checked value.

    Raises :class:`ParamError` with the row's message (a wrong ROS type: rclpy's words).
    """
    row = BY_NAME[name]
    if node.has_parameter(name):
        return row.check(node.get_parameter(name).value)
    try:
        value = node.declare_parameter(name, row.default, run_descriptor(row)).value
    except ParameterException as exc:     # an override of another ROS type
        raise ParamError(f"parameter {name!r}: {exc}", name) from None
    return row.check(value)


def check_run_changes(parameters) -> str:
    """Why the first run row among a list of rclpy Parameters is refused, or ""."""
    for p in parameters:
        row = BY_NAME.get(p.name)
        if row is not None:
            try:
                row.check(p.value)
            except ParamError as exc:
                return str(exc)
    return ""


def declare_case_parameters(node, base_case: Case | None = None) -> Case:
    """Declare ``case`` and every case key on ``node``; return the validated Case.

    The keys' defaults are ``base_case`` if given (the node script passes the case of its
    ``--params-file``, checked by :mod:`drill_twin.live.params_file`, so a key that file leaves
    out is the schema's default, never another case's value), else the ``case`` parameter's.
    Raises :class:`CaseError` (naming the key) if the file or an override is invalid.
    """
    name = declare_run_parameter(node, "case")
    base = (load_case(name) if base_case is None else base_case).to_dict()
    values = {}
    for key in case_keys():
        if key.array:
            values[key.name] = _declare_array(node, key, base[key.name])
            continue
        if key.kind is str:
            desc = str_descriptor(key.description)
        else:
            lo = -_BIG if key.minimum is None else key.minimum
            lo = 0.0 if key.zero_allowed else lo      # an override key: 0 = from geometry
            hi = _BIG if key.maximum is None else key.maximum
            desc = float_descriptor(f"{key.description} [{key.unit}]", lo, hi)
        try:
            values[key.name] = node.declare_parameter(key.name, base[key.name], desc).value
        except Exception as exc:  # rclpy raises its own types for range and type errors
            raise CaseError(f"parameter {key.name!r}: {exc}") from None
    return Case(**validate_parameters(values, source=f"node {node.get_name()}"))


def _declare_array(node, key, default: tuple):
    """A double or string array key. rclpy cannot type an empty list (it would make ``()`` a
    byte array), so a key at its default (empty) is declared typed but unset, and a
    parameter file or ``-p`` can still set it; unset reads as the default, ``()``."""
    from rclpy.parameter import Parameter

    kind = Parameter.Type.STRING_ARRAY if key.kind is str else Parameter.Type.DOUBLE_ARRAY
    unit = "" if key.kind is str else f" [{key.unit}]"
    desc = ParameterDescriptor(description=f"{key.description}{unit}; empty: the default")
    try:
        value = node.declare_parameter(key.name, list(default) if default else kind, desc).value
    except Exception as exc:  # rclpy raises its own types for type errors
        raise CaseError(f"parameter {key.name!r}: {exc}") from None
    return () if value is None else value


def case_key_names() -> frozenset[str]:
    """The names of every case key, asked of the schema now (a law's keys included)."""
    return frozenset(k.name for k in case_keys())


def changed_case(case: Case, parameters) -> Case | None:
    """``case`` with the case keys among a list of rclpy Parameters applied, or None if there
    are none. Raises :class:`CaseError` (the rejection reason) if they make no valid case."""
    names = case_key_names()
    changes = {p.name: p.value for p in parameters if p.name in names}
    return case.with_changes(**changes) if changes else None
