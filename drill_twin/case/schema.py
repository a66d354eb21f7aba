"""The case-file schema: every key, its type, unit and allowed range.

One entry per key of ``config/case*.yaml``. The loader checks a file against this table, so
a misspelled, missing, mistyped or out-of-range key is an error that names the key.
"""

from dataclasses import dataclass

REQUIRED = object()   # marks a key that every case file must give
# defaults of the optional keys (not paper values: see config/case4_deviated_4700m.yaml)
DEFAULT_BIT_INERTIA_KG_M2 = 25.0
DEFAULT_FRICTION_NODE_SPACING_M = 100.0


@dataclass(frozen=True)
class Key:
    """One case parameter.

    ``minimum``/``maximum`` bound the value; ``exclusive_min`` makes the minimum strict
    (used for lengths, diameters and inertias, which must be positive). ``array`` makes the
    value a ROS 2 array of ``kind`` (double or string array; the bounds hold for each
    element; an empty array is the default). A key with a ``default`` is optional: a file
    without it gets the default (``()`` for an array: :mod:`drill_twin.case.string` says
    what that means).
    """

    name: str
    kind: type
    unit: str
    description: str
    minimum: float | None = None
    maximum: float | None = None
    exclusive_min: bool = False
    array: bool = False
    default: object = REQUIRED

    @property
    def optional(self) -> bool:
        return self.default is not REQUIRED


def _pos(name, unit, description):
    return Key(name, float, unit, description, minimum=0.0, exclusive_min=True)


def _nonneg(name, unit, description):
    return Key(name, float, unit, description, minimum=0.0)


def _mu(name, description):
    return Key(name, float, "-", description, minimum=0.0, maximum=2.0)


CASE_KEYS: tuple[Key, ...] = (
    Key("case_name", str, "-", "name of the case, used in outputs"),
    _pos("shear_modulus_pa", "Pa", "G, shear modulus of the string steel"),
    _pos("density_kg_m3", "kg/m^3", "rho, density of the string steel"),
    _pos("pipe_length_m", "m", "l_dp, drill pipe length"),
    _pos("pipe_outer_diameter_m", "m", "d_o,dp, drill pipe outer diameter"),
    _nonneg("pipe_inner_diameter_m", "m", "d_i,dp, drill pipe inner diameter"),
    _pos("hwdp_length_m", "m", "l_hdp, heavy-weight drill pipe length"),
    _pos("hwdp_outer_diameter_m", "m", "d_o,hw, HWDP outer diameter"),
    _nonneg("hwdp_inner_diameter_m", "m", "d_i,hw, HWDP inner diameter"),
    _pos("collar_length_m", "m", "l_dc, drill collar (BHA) length"),
    _pos("collar_outer_diameter_m", "m", "d_o,dc, drill collar outer diameter"),
    _nonneg("collar_inner_diameter_m", "m", "d_i,dc, drill collar inner diameter"),
    _pos("gear_ratio", "-", "n, table torque = n * motor torque"),
    _pos("motor_inertia_kg_m2", "kg m^2", "J_m, motor inertia"),
    _pos("rotary_table_inertia_kg_m2", "kg m^2", "J_rt, rotary table inertia"),
    _pos("max_motor_torque_nm", "N m", "motor torque limit"),
    _nonneg("drive_damping_nm_s_rad", "N m s/rad", "C_ms, drive-system viscous damping"),
    _nonneg("pipe_damping_nm_s_rad", "N m s/rad", "C_dp, drill-pipe damping (lumped model)"),
    _nonneg("bha_damping_nm_s_rad", "N m s/rad", "C_eb, BHA viscous damping"),
    _nonneg("weight_on_bit_n", "N", "W_ob, weight on bit"),
    _pos("bit_radius_m", "m", "R_b, bit radius"),
    _mu("static_friction_coefficient", "mu_sb, static bit-rock friction coefficient"),
    _mu("coulomb_friction_coefficient", "mu_cb, Coulomb bit-rock friction coefficient"),
    _nonneg("friction_decay_s_rad", "s/rad", "gamma_b, Stribeck decay of the friction law"),
)

# --- the multi_section string (issue 8): all optional, so the paper's files load unchanged ---
_MAX_DEPTH_M = 20000.0   # the deepest wells are ~12-15 km measured depth


def _opt(name, unit, description, default, minimum=0.0, maximum=None, exclusive_min=False,
         kind=float, array=False):
    return Key(name, kind, unit, description, minimum, maximum, exclusive_min, array, default)


STRING_KEYS: tuple[Key, ...] = (
    _opt("section_names", "-", "names of the string's sections, surface first (default: "
         "section 1, 2, ...; without section_lengths_m: drill pipe, HWDP, collars)", (),
         minimum=None, kind=str, array=True),
    _opt("section_lengths_m", "m", "lengths of the string's sections, surface first (default: "
         "the drill pipe, HWDP and collars of the keys above)", (), maximum=_MAX_DEPTH_M,
         exclusive_min=True, array=True),
    _opt("section_outer_diameters_m", "m", "outer diameters of the sections, surface first",
         (), maximum=2.0, exclusive_min=True, array=True),
    _opt("section_inner_diameters_m", "m", "inner diameters of the sections, surface first",
         (), maximum=2.0, array=True),
    _opt("bit_inertia_kg_m2", "kg m^2", "lumped inertia at the bottom of the multi_section "
         f"string: bit and near-bit subs (default {DEFAULT_BIT_INERTIA_KG_M2:g}, an estimate, "
         "not a paper value)", DEFAULT_BIT_INERTIA_KG_M2, maximum=1.0e5, exclusive_min=True),
    _opt("string_damping_nm_s_rad_m", "N m s/rad per m", "viscous damping along the string: "
         "a torque per metre of c * w(x) (default 0)", 0.0, maximum=1.0e3),
    _opt("survey_measured_depths_m", "m", "well path: measured depths of the survey stations, "
         "increasing (default: vertical well)", (), maximum=_MAX_DEPTH_M, array=True),
    _opt("survey_inclinations_deg", "deg", "well path: inclination at each survey station, "
         "linear in between; the first holds above the first station and the last below "
         "the last", (), maximum=180.0, array=True),
    _opt("mud_density_kg_m3", "kg/m^3", "drilling-fluid density, for the string's buoyed "
         "weight (default 0: no mud)", 0.0, maximum=3000.0),
    _opt("wall_static_friction_coefficient", "-", "string-wall static friction coefficient "
         "(soft string: normal force = buoyed weight per metre * sin(inclination); default 0)",
         0.0, maximum=2.0),
    _opt("wall_coulomb_friction_coefficient", "-", "string-wall sliding (Coulomb) friction "
         "coefficient, at most the static one (default 0)", 0.0, maximum=2.0),
    _opt("friction_node_spacing_m", "m", "spacing of the nodes that carry the string damping "
         f"and the wall friction (default {DEFAULT_FRICTION_NODE_SPACING_M:g}; rounded to whole "
         "time steps of wave travel)", DEFAULT_FRICTION_NODE_SPACING_M, maximum=_MAX_DEPTH_M,
         exclusive_min=True),
)
CASE_KEYS = CASE_KEYS + STRING_KEYS

KEYS_BY_NAME = {k.name: k for k in CASE_KEYS}

# (inner, outer) pairs: the inner diameter must be strictly below the outer one.
DIAMETER_PAIRS = (
    ("pipe_inner_diameter_m", "pipe_outer_diameter_m"),
    ("hwdp_inner_diameter_m", "hwdp_outer_diameter_m"),
    ("collar_inner_diameter_m", "collar_outer_diameter_m"),
)
