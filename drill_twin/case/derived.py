"""The case object and every derived constant, computed from geometry in one place.

Polar second moment of a tube ``Jp = pi/32 (do^4 - di^4)`` [m^4]; mass moment of inertia of a
tube section ``rho * l * Jp`` [kg m^2] (docs/model.md, Derived constants).

Three constants can also be given as measured values, which then override the geometry
(:data:`drill_twin.case.schema.OVERRIDE_KEYS`): ``pipe_stiffness_nm_rad`` and
``lumped_bit_inertia_kg_m2`` of the lumped model, ``bha_inertia_kg_m2`` of the D-L model's
bit-side lump (which also enters the lumped J_ds unless that is given). Each is a case key whose default 0 means "from the geometry";
``case.pipe_stiffness_nm_rad`` is always the value in force (the measured one, else G Jp / l),
``case.to_dict()`` and the case files hold what was given (0 when derived), and
``case.geometry_pipe_stiffness_nm_rad`` the geometry's value. A derived value is a
:class:`Derived` float, so that ``dataclasses.replace`` on a case (a new pipe length) derives
it again instead of freezing the old one.

The keys a bit-rock law declares (its ``CASE_KEYS``: :func:`drill_twin.case.schema.law_keys`)
are no fields of :class:`Case`: they live in its :class:`LawValues` mapping ``law_values``,
and ``case.<key>`` reads them there as if they were, so ``Case(**params)``,
``dataclasses.replace(case, key=value)``, ``case.to_dict()`` and ``case.with_changes(...)``
take and give them like every other key, whichever law registered them.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Mapping
from dataclasses import MISSING, dataclass, fields, replace
from functools import cached_property

from drill_twin.case.loader import (case_path, range_error, read_document, ros_parameters,
                                   validate_parameters)
from drill_twin.case.schema import (DEFAULT_BIT_INERTIA_KG_M2, DEFAULT_BIT_ROCK_LAW,
                                   DEFAULT_FRICTION_NODE_SPACING_M, keys_by_name, law_keys)
from drill_twin.case.string import Section, WellPath, build_sections, polar_moment_m4


class Derived(float):
    """A constant derived from geometry (not given in the case): passed back into a Case, it
    means "derive" again."""


class _Overridable:
    """A case key that overrides a derived constant: reads as the given value, or (0 given)
    as the geometry's ``derive(case)``. A data descriptor, so the dataclass's __init__ stores
    the given value through it."""

    def __init__(self, derive):
        self.derive = derive

    def __set_name__(self, owner, name):
        self.slot = f"_given_{name}"

    def __get__(self, obj, owner=None):
        if obj is None:
            return 0.0                       # the dataclass field's default: derived
        given = obj.__dict__.get(self.slot, 0.0)
        return float(given) if given else Derived(self.derive(obj))

    def __set__(self, obj, value):
        obj.__dict__[self.slot] = 0.0 if isinstance(value, Derived) else float(value)

    def given(self, obj) -> float:
        return obj.__dict__.get(self.slot, 0.0)


def _geometry_stiffness(case) -> float:
    """K_dp = G Jp_dp / l_dp (Eq 5 without its stray 3)."""
    return case.shear_modulus_pa * case.pipe_polar_moment_m4 / case.pipe_length_m


def _geometry_bit_inertia(case) -> float:
    """J_ds = J_eb + J_dp/3 (Eq 4: J_dc + J_dp/3 + J_hdp; a measured J_eb in its place)."""
    return case.bha_inertia_kg_m2 + case.pipe_inertia_kg_m2 / 3.0


def _geometry_bha_inertia(case) -> float:
    """J_eb = J_dc + J_hdp, the D-L bit-side lump (Eq 27 without its stray G_s)."""
    return case.collar_inertia_kg_m2 + case.hwdp_inertia_kg_m2


OVERRIDES = ("pipe_stiffness_nm_rad", "lumped_bit_inertia_kg_m2", "bha_inertia_kg_m2")


class LawValues(Mapping):
    """The values of the bit-rock laws' own case keys, {key: value}, read-only and hashable
    (so a Case stays a frozen, hashable value)."""

    __slots__ = ("_values",)

    def __init__(self, values=()):
        self._values = dict(values)

    def __getitem__(self, name):
        return self._values[name]

    def __iter__(self):
        return iter(self._values)

    def __len__(self):
        return len(self._values)

    def __hash__(self):
        return hash(tuple(self._values.items()))

    def __repr__(self):
        return f"LawValues({self._values!r})"


@dataclass(frozen=True, init=False)
class Case:
    """A validated parameter set (one ``config/case*.yaml``). SI units throughout.

    ``Case(**params)`` takes every case key by name: a field, or a bit-rock law's key (kept
    in ``law_values``, read as ``case.<key>``); a name that is neither is a TypeError.
    """

    case_name: str
    shear_modulus_pa: float
    density_kg_m3: float
    pipe_length_m: float
    pipe_outer_diameter_m: float
    pipe_inner_diameter_m: float
    hwdp_length_m: float
    hwdp_outer_diameter_m: float
    hwdp_inner_diameter_m: float
    collar_length_m: float
    collar_outer_diameter_m: float
    collar_inner_diameter_m: float
    gear_ratio: float
    motor_inertia_kg_m2: float
    rotary_table_inertia_kg_m2: float
    max_motor_torque_nm: float
    drive_damping_nm_s_rad: float
    pipe_damping_nm_s_rad: float
    bha_damping_nm_s_rad: float
    weight_on_bit_n: float
    bit_radius_m: float
    static_friction_coefficient: float
    coulomb_friction_coefficient: float
    friction_decay_s_rad: float
    # --- the multi_section string (optional keys; see drill_twin.case.string) ---
    section_names: tuple[str, ...] = ()
    section_lengths_m: tuple[float, ...] = ()
    section_outer_diameters_m: tuple[float, ...] = ()
    section_inner_diameters_m: tuple[float, ...] = ()
    bit_inertia_kg_m2: float = DEFAULT_BIT_INERTIA_KG_M2
    string_damping_nm_s_rad_m: float = 0.0
    survey_measured_depths_m: tuple[float, ...] = ()
    survey_inclinations_deg: tuple[float, ...] = ()
    mud_density_kg_m3: float = 0.0
    wall_static_friction_coefficient: float = 0.0
    wall_coulomb_friction_coefficient: float = 0.0
    friction_node_spacing_m: float = DEFAULT_FRICTION_NODE_SPACING_M
    # --- the bit-rock law (drill_twin.physics.laws) ---
    bit_rock_law: str = DEFAULT_BIT_ROCK_LAW
    # --- measured constants of the lumped model (0: from the geometry) ---
    pipe_stiffness_nm_rad: float = _Overridable(_geometry_stiffness)
    lumped_bit_inertia_kg_m2: float = _Overridable(_geometry_bit_inertia)
    bha_inertia_kg_m2: float = _Overridable(_geometry_bha_inertia)
    # --- the axial side and the rgd law (docs/model.md, Axial-torsional lumped model) ---
    axial_dynamics: float = 0.0
    youngs_modulus_pa: float = 2.0e11
    bit_mass_kg: float = 0.0
    string_axial_damping_n_s_m2: float = 0.0
    hook_stiffness_n_m: float = 0.0
    block_speed_m_s: float = 0.0
    # --- the bit-rock laws' own keys (each law's CASE_KEYS), by name ---
    law_values: LawValues = LawValues()

    def __init__(self, law_values: Mapping = LawValues(), **params):
        values = dict(law_values)
        for f in _FIELDS:
            if f.name in params:
                value = params.pop(f.name)
            elif f.default is not MISSING:
                value = f.default
            else:
                raise TypeError(f"Case() missing the key {f.name!r}")
            object.__setattr__(self, f.name, value)
        if params:                     # the rest: keys of the registered laws
            law = {k.name for k in law_keys()}
            strange = [n for n in params if n not in law]
            if strange:
                raise TypeError(f"Case() got an unexpected key {strange[0]!r}")
            values.update(params)
        object.__setattr__(self, "law_values", LawValues(values))

    def __getattr__(self, name: str):
        """A bit-rock law's key (only asked when no field or property has the name); a key
        of a law registered after this case was made reads as its default."""
        if not name.startswith("__"):
            values = self.__dict__.get("law_values")
            if values is not None and name in values:
                return values[name]
            key = next((k for k in law_keys() if k.name == name), None)
            if key is not None:
                return key.default
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def to_dict(self) -> dict:
        """The case keys as given (an override key not given is 0), the laws' keys too."""
        out = {f.name: getattr(self, f.name) for f in _FIELDS}   # values are immutable
        for name in OVERRIDES:
            out[name] = type(self).__dict__[name].given(self)
        out.update({k.name: self.law_values.get(k.name, k.default) for k in law_keys()})
        return out

    @property
    def overridden(self) -> tuple[str, ...]:
        """The derived constants this case gives as measured values."""
        return tuple(n for n in OVERRIDES if type(self).__dict__[n].given(self))

    def overrides_unused_by(self, used) -> tuple[str, ...]:
        """The measured constants this case gives that a model does not use (its string is
        built from the geometry there: docs/lab_rig.md); ``used``: those the model reads
        (its contract's ``overrides_used``, :mod:`drill_twin.physics.models.contract`)."""
        return tuple(n for n in self.overridden if n not in used)

    def with_changes(self, **changes) -> "Case":
        """A new validated case with some keys changed; raises CaseError if invalid.

        Python integers (``weight_on_bit_n=60000``) are taken as doubles here; only a YAML
        file must write doubles as ``1.0``, because ROS 2 types its parameters from the text.
        If the first of ``section_lengths_m`` is the drill pipe (equal to ``pipe_length_m``),
        a new ``pipe_length_m`` lengthens it too (drilling ahead).
        """
        def double(name, value):
            if isinstance(value, numbers.Integral) and not isinstance(value, bool):
                try:
                    return float(value)
                except OverflowError:  # an integer beyond any double
                    raise range_error(name, value, self.case_name) from None
            return value

        def as_double(name, value):
            key = by_name.get(name)
            if key is None or key.kind is not float:
                return value
            if key.array and not isinstance(value, (str, bytes)) and hasattr(value, "__iter__"):
                return tuple(double(name, v) for v in value)
            return double(name, value)

        by_name = keys_by_name()
        changes = {k: as_double(k, v) for k, v in changes.items()}
        if "pipe_length_m" in changes and "section_lengths_m" not in changes \
                and self.section_lengths_m and self.section_lengths_m[0] == self.pipe_length_m:
            # the top section is the drill pipe: drilling ahead (a new pipe_length_m, as the
            # scenarios write it) lengthens both descriptions of it
            delta = changes["pipe_length_m"] - self.pipe_length_m \
                if isinstance(changes["pipe_length_m"], float) else 0.0
            changes["section_lengths_m"] = (self.section_lengths_m[0] + delta,) \
                + self.section_lengths_m[1:]
        params = validate_parameters({**self.to_dict(), **changes}, source=self.case_name)
        return replace(self, **params)

    # --- geometry ---
    @property
    def pipe_polar_moment_m4(self) -> float:
        return polar_moment_m4(self.pipe_outer_diameter_m, self.pipe_inner_diameter_m)

    # --- Table A-1 (docs/model.md, Derived constants) ---
    @property
    def geometry_pipe_stiffness_nm_rad(self) -> float:
        """K_dp = G Jp_dp / l_dp (Eq 5 without its stray 3), whatever the case overrides."""
        return _geometry_stiffness(self)

    @property
    def drive_inertia_kg_m2(self) -> float:
        """J_ms = J_rt + n^2 J_m (Eq 3)."""
        return self.rotary_table_inertia_kg_m2 + self.gear_ratio ** 2 * self.motor_inertia_kg_m2

    @property
    def pipe_inertia_kg_m2(self) -> float:
        """J_dp = rho l_dp Jp_dp."""
        return self.density_kg_m3 * self.pipe_length_m * self.pipe_polar_moment_m4

    @property
    def collar_inertia_kg_m2(self) -> float:
        return self.density_kg_m3 * self.collar_length_m * polar_moment_m4(
            self.collar_outer_diameter_m, self.collar_inner_diameter_m)

    @property
    def hwdp_inertia_kg_m2(self) -> float:
        return self.density_kg_m3 * self.hwdp_length_m * polar_moment_m4(
            self.hwdp_outer_diameter_m, self.hwdp_inner_diameter_m)

    @property
    def geometry_bha_inertia_kg_m2(self) -> float:
        """J_eb = J_dc + J_hdp (Eq 27 without its stray G_s), whatever the case overrides."""
        return _geometry_bha_inertia(self)

    @property
    def geometry_lumped_bit_inertia_kg_m2(self) -> float:
        """J_ds = J_dc + J_dp/3 + J_hdp (Eq 4), whatever the case overrides."""
        return _geometry_bit_inertia(self)

    @property
    def wave_speed_m_s(self) -> float:
        """c = sqrt(G / rho), torsional wave speed."""
        return math.sqrt(self.shear_modulus_pa / self.density_kg_m3)

    @property
    def pipe_impedance_nm_s_rad(self) -> float:
        """xi = Jp_dp sqrt(G rho), characteristic impedance of the pipe (Eq 18)."""
        return self.pipe_polar_moment_m4 * math.sqrt(self.shear_modulus_pa * self.density_kg_m3)

    @property
    def wave_travel_time_s(self) -> float:
        """tau = l_dp / c, one-way torsional wave travel time."""
        return self.pipe_length_m / self.wave_speed_m_s

    # --- bit-rock friction (Eqs 6-8) ---
    @property
    def static_friction_torque_nm(self) -> float:
        """T_sb = R_b W_ob mu_sb."""
        return self.bit_radius_m * self.weight_on_bit_n * self.static_friction_coefficient

    @property
    def coulomb_friction_torque_nm(self) -> float:
        """R_b W_ob mu_cb, the high-speed limit of the cutting torque T_cb."""
        return self.bit_radius_m * self.weight_on_bit_n * self.coulomb_friction_coefficient

    # --- the string as plain data (drill_twin.case.string) ---
    @cached_property
    def sections(self) -> tuple[Section, ...]:
        """The string's sections, surface first, with their polar moments, inertias,
        impedances, wave travel times and buoyed weights per metre."""
        return build_sections(self)

    @cached_property
    def well_path(self) -> WellPath:
        """Inclination against measured depth: ``case.well_path.inclination_deg(md_m)``."""
        return WellPath(self.survey_measured_depths_m, self.survey_inclinations_deg)

    @property
    def string_length_m(self) -> float:
        """Measured depth of the bit: the sum of the section lengths."""
        return sum(s.length_m for s in self.sections)

    def with_top_section_length(self, length_m: float) -> "Case":
        """The case after drilling ahead: the top section (pipe added at the surface) is
        ``length_m`` long. ``pipe_length_m`` grows by the same amount, so the paper's two
        models, whose top section is the drill pipe, drill ahead too."""
        delta = float(length_m) - self.sections[0].length_m
        changes = {"pipe_length_m": self.pipe_length_m + delta}
        if self.section_lengths_m:
            changes["section_lengths_m"] = (float(length_m),) + self.section_lengths_m[1:]
        return self.with_changes(**changes)

    def derived(self) -> dict[str, float]:
        """All derived constants by name, for printing and for the README."""
        names = ("pipe_stiffness_nm_rad", "drive_inertia_kg_m2", "pipe_inertia_kg_m2",
                 "lumped_bit_inertia_kg_m2", "bha_inertia_kg_m2", "pipe_impedance_nm_s_rad",
                 "wave_speed_m_s", "wave_travel_time_s", "static_friction_torque_nm",
                 "coulomb_friction_torque_nm")
        return {n: float(getattr(self, n)) for n in names}


_FIELDS = tuple(f for f in fields(Case) if f.name != "law_values")


def load_case(name_or_path: str | os.PathLike = "case2") -> Case:
    """Load and validate a case: a shipped name (``"case2"``) or a path to a YAML file.

    Returns a :class:`Case`. Raises :class:`~drill_twin.case.CaseError` on any bad input.
    """
    path = case_path(name_or_path)
    doc = read_document(path)
    params = validate_parameters(ros_parameters(doc, str(path)), str(path))
    return Case(**params)
