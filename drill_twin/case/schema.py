"""The case-file schema: every key, its type, unit and allowed range.

One entry per key of ``config/case*.yaml``. The loader checks a file against this table, so
a misspelled, missing, mistyped or out-of-range key is an error that names the key.
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class Key:
    """One case parameter.

    ``minimum``/``maximum`` bound the value; ``exclusive_min`` makes the minimum strict
    (used for lengths, diameters and inertias, which must be positive).
    """

    name: str
    kind: type
    unit: str
    description: str
    minimum: float | None = None
    maximum: float | None = None
    exclusive_min: bool = False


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

KEYS_BY_NAME = {k.name: k for k in CASE_KEYS}

# The case keys a running simulation may change (scenario events, live parameters): the
# bit-rock interaction and the damping. Geometry, material and the drive are fixed for a run;
# the pipe length changes only by drilling ahead (a scenario's rate of penetration).
LIVE_KEYS: tuple[str, ...] = (
    "weight_on_bit_n",
    "static_friction_coefficient",
    "coulomb_friction_coefficient",
    "friction_decay_s_rad",
    "drive_damping_nm_s_rad",
    "pipe_damping_nm_s_rad",
    "bha_damping_nm_s_rad",
)

# (inner, outer) pairs: the inner diameter must be strictly below the outer one.
DIAMETER_PAIRS = (
    ("pipe_inner_diameter_m", "pipe_outer_diameter_m"),
    ("hwdp_inner_diameter_m", "hwdp_outer_diameter_m"),
    ("collar_inner_diameter_m", "collar_outer_diameter_m"),
)
