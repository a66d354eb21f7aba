"""Strict loading of scenario files: every error before anything runs, on one line, with the
file, the line and the key (``standard/wob_step.yaml:14: events[1].set.weight_on_bit_n: ...``).

Checked here: the YAML itself (a key given twice), unknown keys (with a did-you-mean), types,
units and ranges (:mod:`drill_twin.scenario.schema`; case keys by the case schema), the case
and its overrides, the controller hints (a law and gains it has), the autodriller (one
set-point, a case with axial dynamics, its gains), the surface sensors (periods and
latencies on the control-period grid), the downhole sensor and its telemetry, events in time order and before the end, keys that
cannot change live. The timeline is then built once with the scenario's own case and control
period (:class:`~drill_twin.scenario.timeline.Timeline`), which checks overlapping changes and
validates every case the run will see.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from drill_twin.case import CaseError, case_path, load_case
from drill_twin.case.schema import keys_by_name, live_keys
from drill_twin.scenario.document import Document, ScenarioError, parse_document, read_document
from drill_twin.scenario.model import AutodrillerHints, ControllerHints, Event, Scenario
from drill_twin.scenario.schema import (AUTODRILLER_FIELDS, BLOCK, CONTROLLER_FIELDS,
                                        DOWNHOLE_FIELDS, EVENT_FIELDS, HOIST_ACTIONS, LENGTH,
                                        OBJECTIVE_FIELDS, PICK_UP_SPEED_M_S, ROP,
                                        SCENARIO_FIELDS, TAG_SPEED_M_S, TELEMETRY_FIELDS,
                                        channel_fields, check_fields, check_number,
                                        downhole_channel_fields, quantities,
                                        unknown_key)
from drill_twin.sensors.channels import CHANNELS, at
from drill_twin.units import RAD_S_PER_RPM


def scenario_dirs() -> list[Path]:
    """Where shipped scenarios live: ``scenarios/`` in the source tree, or the installed
    ``share/drill_twin/scenarios`` (like ``config/``)."""
    here = Path(__file__).resolve()
    dirs = [here.parents[2] / "scenarios"]
    if len(here.parents) > 5:
        dirs.append(here.parents[5] / "share" / "drill_twin" / "scenarios")
    dirs.append(Path(sys.prefix) / "share" / "drill_twin" / "scenarios")
    return dirs


def shipped_scenarios(group: str = "standard") -> list[Path]:
    """The shipped scenario files of a group (``standard``: the scorecard battery), sorted."""
    for d in scenario_dirs():
        if (d / group).is_dir():
            return sorted((d / group).glob("*.yaml"))
    return []


def scenario_path(name_or_path: str | os.PathLike) -> Path:
    """A path to a scenario file, or the name of a shipped one (``standard/wob_step``)."""
    text = str(name_or_path)
    p = Path(text)
    if p.suffix in (".yaml", ".yml") and p.is_file():
        return p
    for d in scenario_dirs():
        for candidate in (d / text, d / f"{text}.yaml"):
            if candidate.is_file():
                return candidate
    if p.suffix in (".yaml", ".yml"):
        raise ScenarioError(f"scenario file not found: {p}")
    names = ", ".join(f"{q.parent.name}/{q.stem}" for q in shipped_scenarios())
    raise ScenarioError(f"unknown scenario {text!r}; shipped: {names}; or give a .yaml path")


def load_scenario(name_or_path: str | os.PathLike) -> Scenario:
    """Load and validate a scenario file (a path or a shipped name). Raises ScenarioError."""
    path = scenario_path(name_or_path)
    return scenario_from_document(read_document(path), base_dir=path.parent, name=path.stem)


def parse_scenario(text: str, source: str = "<scenario>", base_dir: str | os.PathLike = ".",
                   name: str = "scenario") -> Scenario:
    """A scenario from YAML text (tests, notebooks); case paths are relative to ``base_dir``."""
    return scenario_from_document(parse_document(text, source), Path(base_dir), name)


def scenario_from_document(doc: Document, base_dir: Path, name: str) -> Scenario:
    if doc.data is None:
        raise ScenarioError(f"{doc.source}: the file is empty")
    top = check_fields(doc, (), doc.data, SCENARIO_FIELDS)
    case = _load_case(doc, top["case"], base_dir, top["case_overrides"])
    hints, law_gains = _controller(doc, top["controller"], top["sensors"] is not None)
    sensors = None if top["sensors"] is None and top["downhole"] is None else \
        _sensors(doc, top["sensors"], top["downhole"], hints.control_period_s)
    events = _events(doc, top["events"], top["duration_s"])
    objective = _objective(doc, top["objective"])
    autodriller = None if top["autodriller"] is None else \
        _autodriller(doc, top["autodriller"], case, top["model"], top["speed_setpoint_rpm"])
    if autodriller is not None:
        _no_hoist_events(doc, events)
    scenario = Scenario(
        name=top["name"] or name, description=top["description"], source=doc.source,
        case_ref=top["case"], case=case, model=top["model"], duration_s=top["duration_s"],
        setpoint_rpm=top["speed_setpoint_rpm"], score_from_s=top["score_from_s"],
        controller=hints, sensors=sensors, events=events,
        case_overrides=tuple(top["case_overrides"].items()), objective=objective,
        autodriller=autodriller, doc=doc)
    if top["score_from_s"] >= top["duration_s"]:
        raise doc.error(("score_from_s",), f"must be before the end of the run "
                                           f"({top['duration_s']:g} s)")
    if law_gains:
        _check_gains(scenario, law_gains)
    scenario.timeline()            # overlaps, and every case the run will see
    return scenario


def _load_case(doc, ref, base_dir, overrides):
    try:
        text = str(ref)
        if text.endswith((".yaml", ".yml")) and not Path(text).is_absolute():
            text = str(base_dir / text)
        case = load_case(case_path(text))
    except CaseError as exc:
        raise doc.error(("case",), str(exc)) from None
    known = keys_by_name()
    for key, value in overrides.items():
        if key not in known:
            raise unknown_key(doc, ("case_overrides",), key, known)
    try:
        return case.with_changes(**overrides)
    except CaseError as exc:
        named = [k for k in overrides if f"'{k}'" in str(exc)]
        raise doc.error(("case_overrides",) + tuple(named[:1]),
                        str(exc).split(": ", 1)[-1]) from None


def _objective(doc, raw):
    from drill_twin.metrics import Objective

    o = check_fields(doc, ("objective",), raw, OBJECTIVE_FIELDS)
    rop = o["min_rop_m_h"]
    return Objective(max_stick_fraction=o["max_stick_fraction"],
                     max_speed_error_rms_rad_s=o["max_speed_error_rms_rpm"] * RAD_S_PER_RPM,
                     max_torque_limit_fraction=o["max_torque_limit_fraction"],
                     min_rop_m_s=None if rop is None else rop / 3600.0)


def _autodriller(doc, raw, case, model, setpoint_rpm):
    """The autodriller block, checked by building the law on the scenario's case."""
    from drill_twin.control import Autodriller
    from drill_twin.physics.models import model_named

    path = ("autodriller",)
    a = check_fields(doc, path, raw, AUTODRILLER_FIELDS)
    given = [k for k in ("weight_on_bit_n", ROP) if a[k] is not None]
    if len(given) != 1:
        raise doc.error(path, f"give exactly one set-point: weight_on_bit_n [N] (WOB mode) or "
                              f"{ROP} [m/h] (ROP mode), got {len(given)}")
    if case.axial_dynamics == 0.0 or model_named(model).n_inputs < 2:
        raise doc.error(path, f"the autodriller drives the hoist, which needs axial dynamics: "
                              f"axial_dynamics: 1.0 and a model with the hoist as an input "
                              f"(lumped_axial), got axial_dynamics {case.axial_dynamics:g} "
                              f"and {model}")
    mode = "wob" if given[0] == "weight_on_bit_n" else "rop"
    setpoint = a["weight_on_bit_n"] if mode == "wob" else a[ROP] / 3600.0
    gains = {}
    for key, value in a["gains"].items():
        gains[key] = check_number(doc, path + ("gains", key), value, "SI")
    hints = AutodrillerHints(mode, setpoint, a["feedback"], a["time_constant_s"],
                             tuple(gains.items()))
    try:
        Autodriller(case, mode=mode, setpoint=setpoint, speed_setpoint_rpm=setpoint_rpm,
                    feedback=a["feedback"], time_constant_s=a["time_constant_s"], **gains)
    except ValueError as exc:
        bad = [k for k in gains if f"{k}" in str(exc)]
        raise doc.error(path + (("gains", bad[0]) if bad else ()), str(exc)) from None
    return hints


def _no_hoist_events(doc, events) -> None:
    """An autodriller commands the hoist every period: a hoist event would be overridden at
    once, so the two are refused together."""
    for e in events:
        if e.kind in HOIST_ACTIONS or any(name == BLOCK for name, _ in e.values):
            raise doc.error(("events", e.index), "the scenario's autodriller drives the hoist "
                            "every control period: hoist events (hoist: pick_up/tag_bottom, "
                            f"{BLOCK}) cannot go with it")


def _controller(doc, raw, has_sensors) -> tuple[ControllerHints, dict]:
    from drill_twin.control import LAWS

    c = check_fields(doc, ("controller",), raw, CONTROLLER_FIELDS)
    gains = c["gains"]
    if gains and c["law"] is None:
        raise doc.error(("controller", "gains"), "gains need controller.law to say whose")
    clean = {}
    if gains:
        allowed = LAWS[c["law"]].gain_names + ("max_motor_torque_nm",)
        for key, value in gains.items():
            if key not in allowed:
                raise unknown_key(doc, ("controller", "gains"), key, allowed)
            clean[key] = check_number(doc, ("controller", "gains", key), value, "SI")
    feedback = c["feedback"] or ("sensed" if has_sensors else "truth")
    if c["law"] is not None and feedback != "truth":
        from drill_twin.control.laws import check_surface_feedback

        try:
            check_surface_feedback(c["law"], location="surface" if feedback == "sensed"
                                   else "downhole")
        except ValueError as exc:
            raise doc.error(("controller", "feedback"), str(exc)) from None
    hints = ControllerHints(c["law"], tuple(clean.items()), c["control_period_s"], feedback)
    return hints, clean


def _check_gains(scenario, gains) -> None:
    for key, value in gains.items():
        try:
            scenario.make_controller(**{key: value})
        except ValueError as exc:
            raise scenario.error(("controller", "gains", key), str(exc)) from None


def _sensors(doc, raw, downhole, control_period_s):
    from drill_twin.sensors import SensorError, SensorModel

    specs = {}
    if raw is not None:
        specs.update(_surface_specs(doc, raw))
    telemetry = None
    if downhole is not None:
        telemetry, downhole_specs = _downhole_specs(doc, downhole)
        specs.update(downhole_specs)
    model = SensorModel(telemetry=telemetry, **specs)
    try:
        model.grid(control_period_s)
    except SensorError as exc:
        raise doc.error(("sensors", exc.channel, exc.setting), str(exc)) from None
    return model


def _surface_specs(doc, raw) -> dict:
    from drill_twin.sensors import ChannelSpec

    if not isinstance(raw, dict):
        raise doc.error(("sensors",), "must be a mapping of channel: settings")
    surface = {c.name: c for c in at("surface")}
    specs = {}
    for name, body in raw.items():
        if name not in surface:
            if name in CHANNELS:
                raise doc.error(("sensors", name), f"{name} is a {CHANNELS[name].location} "
                                f"channel: set it under {CHANNELS[name].location}.channels")
            raise unknown_key(doc, ("sensors",), name, surface)
        c = surface[name]
        v = check_fields(doc, ("sensors", name), body, channel_fields(name))
        specs[name] = ChannelSpec(v["sample_rate_hz"], v["latency_s"],
                                  v[f"noise_std_{c.file_unit}"] * c.to_si,
                                  v[f"resolution_{c.file_unit}"] * c.to_si, v["seed"])
    return specs


def _downhole_specs(doc, raw):
    """(the telemetry, {channel: ChannelSpec}) of the ``downhole`` block: each sent channel
    sampled once per frame, delivered a frame plus the latency later, as a telemetry word
    (:mod:`drill_twin.sensors.telemetry`); a downhole channel not sent takes no samples."""
    from drill_twin.sensors import ChannelSpec
    from drill_twin.sensors.telemetry import PRESETS

    path = ("downhole",)
    if isinstance(raw, dict) and isinstance(raw.get("telemetry"), str):
        preset = raw["telemetry"]
        if preset not in PRESETS:
            raise _unknown_preset(doc, path + ("telemetry",), preset)
        raw = {**raw, "telemetry": {"preset": preset}}
    d = check_fields(doc, path, raw, DOWNHOLE_FIELDS)
    t = check_fields(doc, path + ("telemetry",), d["telemetry"], TELEMETRY_FIELDS)
    if t["preset"] is not None:
        if t["preset"] not in PRESETS:
            raise _unknown_preset(doc, path + ("telemetry", "preset"), t["preset"])
        link = PRESETS[t["preset"]]
    else:
        missing = [k for k in ("bandwidth_bit_s", "latency_s", "bits_per_sample")
                   if t[k] is None]
        if missing:
            raise doc.error(path + ("telemetry",), f"missing key '{missing[0]}' (a link "
                            f"without a preset needs bandwidth_bit_s, latency_s and "
                            f"bits_per_sample)")
        from drill_twin.sensors.telemetry import Telemetry

        link = Telemetry("custom", t["bandwidth_bit_s"], t["latency_s"], t["bits_per_sample"])
    link = link.with_changes(**{k: t[k] for k in ("bandwidth_bit_s", "latency_s",
                                                   "bits_per_sample") if t[k] is not None})
    downhole = {c.name: c for c in at("downhole")}
    chosen = d["channels"] if d["channels"] is not None else dict.fromkeys(downhole)
    if not isinstance(chosen, dict) or not chosen:
        raise doc.error(path + ("channels",), "must be a mapping of channel: settings, "
                                              f"from {', '.join(downhole)}")
    noise = {}
    for name, body in chosen.items():
        if name not in downhole:
            if name in CHANNELS:
                raise doc.error(path + ("channels", name), f"{name} is a "
                                f"{CHANNELS[name].location} channel: set it under sensors")
            raise unknown_key(doc, path + ("channels",), name, downhole)
        c = downhole[name]
        v = check_fields(doc, path + ("channels", name), body or {},
                         downhole_channel_fields(name))
        noise[name] = (v[f"noise_std_{c.file_unit}"] * c.to_si, v["seed"])
    n = len(noise)
    specs = {}
    for name, c in downhole.items():
        if name not in noise:
            specs[name] = ChannelSpec(enabled=False)
            continue
        sigma, seed = noise[name]
        specs[name] = ChannelSpec(1.0 / link.frame_s(n), link.delay_s(n), sigma,
                                  link.resolution(c.telemetry_range), seed,
                                  word_range=c.telemetry_range, round_up=True)
    return link, specs


def _unknown_preset(doc, path, preset):
    from difflib import get_close_matches

    from drill_twin.sensors.telemetry import PRESETS

    close = get_close_matches(preset, list(PRESETS), n=1)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    return doc.error(path, f"unknown telemetry preset '{preset}'{hint}; presets: "
                           f"{', '.join(PRESETS)}")


def _events(doc, raw, duration_s) -> tuple[Event, ...]:
    out, last = [], None
    for i, body in enumerate(raw):
        path = ("events", i)
        e = check_fields(doc, path, body, EVENT_FIELDS)
        actions = [a for a in ("set", "ramp", "bit", "hoist") if e[a] is not None]
        if len(actions) != 1:
            raise doc.error(path, "an event needs exactly one of set, ramp, bit or hoist, got "
                                  f"{', '.join(actions) if actions else 'none'}")
        action = actions[0]
        speed, distance = _hoist_keys(doc, path, e, action)
        if e["over_s"] is not None and action != "ramp":
            raise doc.error(path + ("over_s",), "over_s applies to ramp events only")
        if action == "ramp" and e["over_s"] is None:
            raise doc.error(path, "missing key 'over_s' (a ramp needs its duration)")
        if e["at_s"] >= duration_s:
            raise doc.error(path + ("at_s",), f"{e['at_s']:g} s is at or after the end of "
                                              f"the run (duration_s = {duration_s:g} s)")
        if last is not None and e["at_s"] < last[0]:
            raise doc.error(path + ("at_s",), f"events must be in time order: {e['at_s']:g} s "
                                              f"comes after {last[0]:g} s (line {last[1]})")
        last = (e["at_s"], doc.line(path))
        values = () if action in ("bit", "hoist") else \
            _values(doc, path + (action,), e[action], action)
        kind = e[action] if action in ("bit", "hoist") else action
        ev = Event(i, doc.line(path), e["at_s"], kind, values, e["over_s"], e["label"] or "",
                   speed, distance)
        out.append(ev if ev.label else Event(i, ev.line, ev.at_s, kind, values, ev.over_s,
                                             ev.describe(), speed, distance))
    return tuple(out)


def _hoist_keys(doc, path, e, action):
    """(speed_m_s, distance_m) of a hoist event, defaults filled; errors for the keys an
    event of another kind, or a tag, does not take."""
    if action != "hoist":
        for key in ("speed_m_s", "distance_m"):
            if e[key] is not None:
                raise doc.error(path + (key,), f"{key} applies to hoist events only")
        return None, None
    if e["hoist"] == "tag_bottom":
        if e["distance_m"] is not None:
            raise doc.error(path + ("distance_m",), "tag_bottom lowers until the bit touches: "
                                                    "it takes no distance_m")
        return (TAG_SPEED_M_S if e["speed_m_s"] is None else e["speed_m_s"]), None
    if e["distance_m"] is None:
        raise doc.error(path, "missing key 'distance_m' (how far off the bottom pick_up "
                              "lifts the bit) [m]")
    return (PICK_UP_SPEED_M_S if e["speed_m_s"] is None else e["speed_m_s"]), e["distance_m"]


def _values(doc, path, raw, action) -> tuple[tuple[str, float], ...]:
    if not raw:
        raise doc.error(path, f"a {action} needs at least one quantity")
    out, known = [], quantities()
    for key, value in raw.items():
        q = known.get(key)
        if q is None:
            if key == LENGTH:
                raise doc.error(path + (key,), f"'{key}' changes only by drilling ahead: "
                                               f"set {ROP}")
            if key in keys_by_name():
                raise doc.error(path + (key,), f"'{key}' cannot change live; the live case "
                                               f"keys are {', '.join(live_keys())}")
            raise unknown_key(doc, path, key, known)
        if action == "ramp" and not q.rampable:
            raise doc.error(path + (key,), f"'{key}' can be set, not ramped")
        v = check_number(doc, path + (key,), value, q.unit, q.minimum, q.maximum,
                         q.exclusive_min)
        out.append((key, v * q.to_si))
    return tuple(out)
