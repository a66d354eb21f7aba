"""The scenario-file schema: every key, its type, unit, range and default, in tables.

A scenario file (YAML, our own format) has the top-level keys of :data:`SCENARIO_FIELDS`;
``controller`` holds :data:`CONTROLLER_FIELDS`, ``sensors`` one mapping per surface channel
of :func:`channel_fields`, ``downhole`` the keys of :data:`DOWNHOLE_FIELDS` (its telemetry
:data:`TELEMETRY_FIELDS`, its channels :func:`downhole_channel_fields`), and each entry of ``events`` the keys of :data:`EVENT_FIELDS`. What an
event may set or ramp is :func:`quantities`: the live case keys
(:func:`drill_twin.case.schema.live_keys`, with the case schema's own ranges: a bit-rock
law's live keys too), the speed set-point and the rate of penetration. Values in the file
are in the unit their name carries (rpm, m/h); :class:`Quantity` converts them to SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from difflib import get_close_matches
from typing import Any

from drill_twin.case.loader import shown
from drill_twin.case.schema import CORE_KEYS, keys_by_name, live_keys
from drill_twin.control.laws import LAWS
from drill_twin.units import RAD_S_PER_RPM
from drill_twin.physics.plant import MODELS
from drill_twin.run.schema import BY_NAME as RUN_BY_NAME
from drill_twin.scenario.document import Document, KeyPath
from drill_twin.sensors.channels import CHANNELS, default_seed

FEEDBACKS = ("truth", "sensed", "downhole")
BIT_ACTIONS = ("off_bottom", "on_bottom")
HOIST_ACTIONS = ("pick_up", "tag_bottom")
BLOCK = "block_speed_m_s"         # the hoist's block speed: the drive input, not a case key
PICK_UP_SPEED_M_S, TAG_SPEED_M_S = 0.1, 0.02      # the hoist actions' default speeds
MAX_CLEARANCE_M = 30.0            # a pick-up of more than a stand is a trip, not this event
SETPOINT = "speed_setpoint_rpm"
ROP = "rate_of_penetration_m_h"
LENGTH = "pipe_length_m"          # the case key drilling ahead grows
SETPOINT_LIMIT_RPM = 1000.0       # as the controller node's speed_setpoint_rpm descriptor
SEED_MAX = 2 ** 63 - 1            # a ROS 2 integer parameter (int64)
# the control period as the rig's rate allows it (publish_rate_hz in [0.1, 10000] Hz)
PERIOD_MIN_S = 1.0 / RUN_BY_NAME["publish_rate_hz"].maximum
PERIOD_MAX_S = 1.0 / RUN_BY_NAME["publish_rate_hz"].minimum


@dataclass(frozen=True)
class Field:
    """One key of a scenario mapping. ``kind``: number, int, str, mapping or list."""

    name: str
    kind: str
    unit: str
    description: str
    required: bool = False
    default: Any = None
    minimum: float | None = None
    maximum: float | None = None
    exclusive_min: bool = False
    choices: tuple | None = None


SCENARIO_FIELDS: tuple[Field, ...] = (
    Field("name", "str", "-", "scenario name in outputs (default: the file name)"),
    Field("description", "str", "-", "what the scenario tests, for people", default=""),
    Field("case", "str", "-", "shipped case (case1, case2, ...) or a case YAML path, "
          "relative to the scenario file", required=True),
    Field("case_overrides", "mapping", "-", "case keys changed before the run starts "
          "(any key, SI; checked by the case schema)", default={}),
    Field("model", "str", "-", "drill-string model", required=True, choices=MODELS),
    Field("duration_s", "number", "s", "simulated time", required=True, minimum=0.0,
          exclusive_min=True),
    Field(SETPOINT, "number", "rpm", "table speed set-point at t = 0", required=True,
          minimum=-SETPOINT_LIMIT_RPM, maximum=SETPOINT_LIMIT_RPM),
    Field("score_from_s", "number", "s", "the scorecard ignores the run before this time",
          default=0.0, minimum=0.0),
    Field("controller", "mapping", "-", "hints for the controller (law, gains, period)",
          default={}),
    Field("sensors", "mapping", "-", "surface sensor model per channel", default=None),
    Field("downhole", "mapping", "-", "downhole sensor and its telemetry", default=None),
    Field("events", "list", "-", "timed changes, in time order", default=[]),
    Field("objective", "mapping", "-", "what counts as drilling here: bounds a run must keep "
          "over the scored window, or the scorecard says it did not drill", default={}),
    Field("autodriller", "mapping", "-", "the hoist's loop beside the torque law (axial "
          "dynamics only): a WOB or an ROP set-point on the block speed", default=None),
)

# the scorecard's objective (drill_twin.metrics.Objective); the defaults are its defaults
OBJECTIVE_FIELDS: tuple[Field, ...] = (
    Field("max_stick_fraction", "number", "-", "largest share of the scored time with the bit "
          "stuck", default=0.05, minimum=0.0, maximum=1.0),
    Field("max_speed_error_rms_rpm", "number", "rpm", "largest RMS of bit speed minus "
          "set-point", default=10.0, minimum=0.0, exclusive_min=True),
    Field("max_torque_limit_fraction", "number", "-", "largest share of the scored time with "
          "the table torque at its limit", default=0.25, minimum=0.0, maximum=1.0),
    Field("min_rop_m_h", "number", "m/h", "drilling ahead (axial dynamics): the smallest mean "
          "rate of penetration over the scored window", default=None, minimum=0.0,
          exclusive_min=True),
)

# the autodriller (drill_twin.control.Autodriller, docs/control.md): one set-point, its mode
AUTODRILLER_FIELDS: tuple[Field, ...] = (
    Field("weight_on_bit_n", "number", "N", "WOB mode: the weight-on-bit set-point",
          minimum=0.0, exclusive_min=True),
    Field(ROP, "number", "m/h", "ROP mode: the rate-of-penetration set-point", minimum=0.0,
          exclusive_min=True),
    Field("feedback", "str", "-", "the weight it regulates: surface (the weight indicator, "
          "off-bottom hook load minus hook load) or downhole (the bit's)", default="surface",
          choices=("surface", "downhole")),
    Field("time_constant_s", "number", "s", "the closed loop's time constant (the tuning "
          "rule's T_c)", default=20.0, minimum=0.0, exclusive_min=True),
    Field("gains", "mapping", "-", "overrides of its gains and limits by name (SI)",
          default={}),
)

CONTROLLER_FIELDS: tuple[Field, ...] = (
    Field("law", "str", "-", "control law used when the run names none", choices=tuple(LAWS)),
    Field("gains", "mapping", "-", "gain overrides of that law by name (SI)", default={}),
    Field("control_period_s", "number", "s", "control period; scenario changes apply at its "
          "boundaries (1 / the rig's publish_rate_hz)", default=0.01, minimum=PERIOD_MIN_S,
          maximum=PERIOD_MAX_S),
    Field("feedback", "str", "-", "what the controller reads: truth (the plant's table speed "
          "and surface torque), sensed (the surface sensors' output; default when the "
          "scenario has sensors) or downhole (the downhole channels through their "
          "telemetry: the bit speed is the speed it regulates)", choices=FEEDBACKS),
)

# The largest noise and quantisation step of a channel, by the unit of its keys: the set-point
# limit for a speed, the largest table torque the case schema allows (gear ratio 100 x motor
# torque 1e6 N m) for a torque, as much for a force. Beyond them a channel reads nothing of
# the plant, and 1e308 overflowed to inf.
CHANNEL_LIMITS = {"rpm": SETPOINT_LIMIT_RPM, "nm": 1.0e8, "n": 1.0e8}
DEFAULT_CHANNEL_LIMIT = 1.0e8      # a channel of another unit (one a user registers)


def channel_fields(channel: str) -> tuple[Field, ...]:
    """The keys of one surface channel's mapping under ``sensors`` (from its table row)."""
    c = CHANNELS[channel]
    unit, people = c.file_unit, c.people_unit
    limit = CHANNEL_LIMITS.get(unit, DEFAULT_CHANNEL_LIMIT)
    return (
        Field("sample_rate_hz", "number", "Hz", "samples per second (default: one per "
              "control period); its period must be a whole number of control periods",
              minimum=1.0 / PERIOD_MAX_S, maximum=1.0 / PERIOD_MIN_S),
        Field("latency_s", "number", "s", "delay from sampling to delivery; a whole number "
              "of control periods", default=0.0, minimum=0.0),
        Field(f"noise_std_{unit}", "number", people, "standard deviation of the Gaussian "
              "noise added to each sample", default=0.0, minimum=0.0, maximum=limit),
        Field(f"resolution_{unit}", "number", people, "quantisation step (0: none)",
              default=0.0, minimum=0.0, maximum=limit),
        Field("seed", "int", "-", "seed of the channel's own noise generator",
              default=default_seed(channel), minimum=0, maximum=SEED_MAX),
    )


DOWNHOLE_FIELDS: tuple[Field, ...] = (
    Field("telemetry", "mapping", "-", "the link to the surface: a preset name "
          "(mud_pulse, mud_pulse_fast, wired_pipe) or a mapping of preset, bandwidth_bit_s, "
          "latency_s and bits_per_sample",
          required=True),
    Field("channels", "mapping", "-", "the channels sent, each with its sensor noise "
          "(default: every downhole channel, noise-free)", default=None),
)

TELEMETRY_FIELDS: tuple[Field, ...] = (
    Field("preset", "str", "-", "named link whose values the other keys change"),
    Field("bandwidth_bit_s", "number", "bit/s", "bits per second the link carries",
          minimum=0.0, exclusive_min=True),
    Field("latency_s", "number", "s", "travel up the string plus decoding, after the frame "
          "is sent", minimum=0.0),
    Field("bits_per_sample", "int", "-", "bits of one sample's word (its resolution is the "
          "channel's telemetry range / (2^bits - 1))", minimum=1, maximum=32),
)


def downhole_channel_fields(channel: str) -> tuple[Field, ...]:
    """The keys of one downhole channel's mapping under ``downhole.channels``."""
    c = CHANNELS[channel]
    return (
        Field(f"noise_std_{c.file_unit}", "number", c.people_unit, "standard deviation of "
              "the downhole sensor's Gaussian noise, before the telemetry word",
              default=0.0, minimum=0.0,
              maximum=CHANNEL_LIMITS.get(c.file_unit, DEFAULT_CHANNEL_LIMIT)),
        Field("seed", "int", "-", "seed of the channel's own noise generator",
              default=default_seed(channel), minimum=0, maximum=SEED_MAX),
    )


EVENT_FIELDS: tuple[Field, ...] = (
    Field("at_s", "number", "s", "sim time of the event (applied at the first control-period "
          "boundary at or after it)", required=True, minimum=0.0),
    Field("set", "mapping", "-", "quantities stepped to new values"),
    Field("ramp", "mapping", "-", "quantities ramped linearly to new values over over_s"),
    Field("over_s", "number", "s", "ramp duration", minimum=0.0, exclusive_min=True),
    Field("bit", "str", "-", "off_bottom (weight on bit to 0) or on_bottom (back to the "
          "value before)", choices=BIT_ACTIONS),
    Field("hoist", "str", "-", "with axial dynamics: pick_up (raise the block at speed_m_s "
          "until the bit is distance_m off the bottom, then hold it) or tag_bottom (lower "
          "it at speed_m_s until the bit touches, weight on bit > 0, then drill on at the "
          "block_speed_m_s in force)", choices=HOIST_ACTIONS),
    Field("speed_m_s", "number", "m/s", "hoist events: the block's speed, a magnitude "
          f"(default: pick_up {PICK_UP_SPEED_M_S:g}, tag_bottom {TAG_SPEED_M_S:g})",
          minimum=0.0, maximum=1.0, exclusive_min=True),
    Field("distance_m", "number", "m", "pick_up: how far off the bottom the bit ends, "
          "above the rock the previous blade left", minimum=0.0, maximum=MAX_CLEARANCE_M,
          exclusive_min=True),
    Field("label", "str", "-", "name of the event in scorecards and plots"),
)


@dataclass(frozen=True)
class Quantity:
    """Something an event can set or ramp: ``si = value * to_si``."""

    name: str
    unit: str
    to_si: float
    minimum: float | None
    maximum: float | None
    exclusive_min: bool = False
    case_key: bool = True
    rampable: bool = True


def _case_quantity(name: str) -> Quantity:
    key = keys_by_name()[name]
    return Quantity(name, key.unit, 1.0, key.minimum, key.maximum, key.exclusive_min)


_BLOCK_KEY = next(k for k in CORE_KEYS if k.name == BLOCK)   # a schema key, not a law's
_DRIVE_QUANTITIES = {
    SETPOINT: Quantity(SETPOINT, "rpm", RAD_S_PER_RPM, -SETPOINT_LIMIT_RPM, SETPOINT_LIMIT_RPM,
                       case_key=False),
    ROP: Quantity(ROP, "m/h", 1.0 / 3600.0, 0.0, 1000.0, case_key=False, rampable=False),
    BLOCK: Quantity(BLOCK, "m/s", 1.0, _BLOCK_KEY.minimum, _BLOCK_KEY.maximum,
                    case_key=False),
}


def quantities() -> dict[str, Quantity]:
    """What an event may set or ramp, by name: the live case keys (asked of the case schema
    now, so a bit-rock law registered since has its live keys here), the speed set-point and
    the rate of penetration."""
    return {**{name: _case_quantity(name) for name in live_keys()}, **_DRIVE_QUANTITIES}


# --- checking values against a table ---
def unknown_key(doc: Document, path: KeyPath, key: str, allowed) -> Exception:
    close = get_close_matches(key, list(allowed), n=1)
    names = list(allowed)
    listed = ", ".join(names) if len(names) <= 12 else \
        f"{', '.join(names[:10])}, ... ({len(names)} keys)"
    hint = f" (did you mean '{close[0]}'?)" if close else f"; allowed: {listed}"
    return doc.error(path + (key,), f"unknown key {shown(key)}{hint}")


def check_number(doc: Document, path: KeyPath, value, unit: str, minimum=None, maximum=None,
                 exclusive_min=False) -> float:
    """A finite number (int or float, not bool) within the bounds, as float."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise doc.error(path, f"must be a number [{unit}], got {shown(value)}")
    try:
        value = float(value)
    except OverflowError:            # an integer of hundreds of digits
        raise doc.error(path, f"must be a number [{unit}] a double can hold, got "
                              f"{shown(value)}") from None
    if not math.isfinite(value):
        raise doc.error(path, f"must be finite, got {value!r}")
    low_ok = minimum is None or (value > minimum if exclusive_min else value >= minimum)
    if not low_ok or (maximum is not None and value > maximum):
        if maximum is not None:
            rng = f"in {'(' if exclusive_min else '['}{minimum:g}, {maximum:g}]"
        else:
            rng = f"{'>' if exclusive_min else '>='} {minimum:g}"
        raise doc.error(path, f"must be {rng} [{unit}], got {value:g}")
    return value


def check_fields(doc: Document, path: KeyPath, mapping, fields: tuple[Field, ...]) -> dict:
    """Validate ``mapping`` against ``fields``; return every field's value (defaults filled)."""
    if not isinstance(mapping, dict):
        raise doc.error(path, f"must be a mapping of key: value, got {type(mapping).__name__}")
    by_name = {f.name: f for f in fields}
    for key in mapping:
        if key not in by_name:
            raise unknown_key(doc, path, key, by_name)
    out = {}
    for f in fields:
        p = path + (f.name,)
        if f.name not in mapping or mapping[f.name] is None and f.kind != "mapping":
            if f.required:
                raise doc.error(path, f"missing key '{f.name}' ({f.description})")
            out[f.name] = f.default
            continue
        out[f.name] = _check_field(doc, p, mapping[f.name], f)
    return out


def _check_field(doc: Document, path: KeyPath, value, f: Field):
    if f.kind == "number":
        return check_number(doc, path, value, f.unit, f.minimum, f.maximum, f.exclusive_min)
    if f.kind == "int":
        if isinstance(value, bool) or not isinstance(value, int) or \
                (f.minimum is not None and value < f.minimum) or \
                (f.maximum is not None and value > f.maximum):
            rng = f">= {f.minimum:g}" if f.maximum is None else \
                f"in [{f.minimum}, {f.maximum}]"
            raise doc.error(path, f"must be an integer {rng}, got {shown(value)}")
        return value
    if f.kind == "str":
        if not isinstance(value, str):
            raise doc.error(path, f"must be a string, got {shown(value)}")
        if f.choices is not None and value not in f.choices:
            close = get_close_matches(value, f.choices, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise doc.error(path, f"must be one of {', '.join(f.choices)}, got "
                                  f"{shown(value)}{hint}")
        return value
    if f.kind == "mapping":
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise doc.error(path, f"must be a mapping of key: value, got "
                                  f"{type(value).__name__}")
        return value
    if not isinstance(value, list):
        raise doc.error(path, f"must be a list, got {type(value).__name__}")
    return value
