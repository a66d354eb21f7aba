"""Node parameters from the case YAML: declaration with descriptors, and live validation.

A node declares ``case`` (a shipped name or a YAML path) and then every key of
:data:`drill_twin.case.CASE_KEYS`, with the chosen case's values as defaults. A
``--params-file config/case2_2000m.yaml`` (the same file :func:`~drill_twin.case.load_case`
reads) sets them all; its ``/**`` entry reaches every node. Descriptors carry the unit and the
schema's range; cross-key rules (inner < outer diameter, mu_cb <= mu_sb, ...) are checked by
building a new :class:`~drill_twin.case.Case` with :meth:`Case.with_changes`, whose
:class:`~drill_twin.case.CaseError` message becomes the rejection reason.
"""

from __future__ import annotations

import sys

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.msg import ParameterType

from drill_twin.case import CASE_KEYS, Case, CaseError, load_case
from drill_twin.case.loader import validate_parameters

CASE_KEY_NAMES = frozenset(k.name for k in CASE_KEYS)
_BIG = sys.float_info.max


def float_descriptor(description: str, lo: float = -_BIG, hi: float = _BIG,
                     read_only: bool = False) -> ParameterDescriptor:
    return ParameterDescriptor(type=ParameterType.PARAMETER_DOUBLE, description=description,
                               read_only=read_only, floating_point_range=[
                                   FloatingPointRange(from_value=lo, to_value=hi, step=0.0)])


def int_descriptor(description: str, lo: int, hi: int, read_only: bool = False):
    return ParameterDescriptor(type=ParameterType.PARAMETER_INTEGER, description=description,
                               read_only=read_only,
                               integer_range=[IntegerRange(from_value=lo, to_value=hi, step=1)])


def str_descriptor(description: str, read_only: bool = False) -> ParameterDescriptor:
    return ParameterDescriptor(type=ParameterType.PARAMETER_STRING, description=description,
                               read_only=read_only)


def declare_case_parameters(node, default_case: str = "case2") -> Case:
    """Declare ``case`` and every case key on ``node``; return the validated Case.

    Raises :class:`CaseError` (naming the key) if the file or an override is invalid.
    """
    name = node.declare_parameter(
        "case", default_case,
        str_descriptor("shipped case (case1, case2, case3) or a case YAML path; gives the "
                       "defaults of the case keys", read_only=True)).value
    base = load_case(name).to_dict()
    values = {}
    for key in CASE_KEYS:
        if key.kind is str:
            desc = str_descriptor(key.description)
        else:
            lo = -_BIG if key.minimum is None else key.minimum
            hi = _BIG if key.maximum is None else key.maximum
            desc = float_descriptor(f"{key.description} [{key.unit}]", lo, hi)
        try:
            values[key.name] = node.declare_parameter(key.name, base[key.name], desc).value
        except Exception as exc:  # rclpy raises its own types for range and type errors
            raise CaseError(f"parameter {key.name!r}: {exc}") from None
    return Case(**validate_parameters(values, source=f"node {node.get_name()}"))


def case_changes(parameters) -> dict:
    """The case keys among a list of rclpy Parameters, as {name: value}."""
    return {p.name: p.value for p in parameters if p.name in CASE_KEY_NAMES}


def changed_case(case: Case, parameters) -> tuple[Case | None, str]:
    """(new case, "") if the case keys in ``parameters`` make a valid case; (None, reason)."""
    changes = case_changes(parameters)
    if not changes:
        return case, ""
    try:
        return case.with_changes(**changes), ""
    except CaseError as exc:
        return None, str(exc)
