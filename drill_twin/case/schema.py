"""The case-file schema: every key, its type, unit and allowed range.

One entry per key of ``config/case*.yaml``, except the keys of a bit-rock law, which the law's
module declares (its ``CASE_KEYS``, :mod:`drill_twin.physics.laws`) and :func:`case_keys`
joins to this table's. The loader checks a file against them all, so a misspelled, missing,
mistyped or out-of-range key is an error that names the key.

Every number has a lower and an upper bound that no real drill string crosses; ``why`` says
where the bound comes from and is shown in the error. The bounds keep each derived constant
(stiffness, inertias, impedance, wave time) finite and positive, so a value such as
``gear_ratio: 1e300`` or ``pipe_length_m: 1e12`` is an ordinary error that names the key,
never an overflow or an allocation that cannot succeed. (What a run may allocate at a given
time step is the memory budget's business: :mod:`drill_twin.physics.budget`.)
"""

from collections.abc import Mapping
from types import MappingProxyType

from drill_twin.case.key import Key
from drill_twin.case.key import option as _opt

# defaults of the optional multi_section keys (not paper values: docs/multi_section.md)
DEFAULT_BIT_INERTIA_KG_M2 = 25.0
DEFAULT_FRICTION_NODE_SPACING_M = 100.0
DEFAULT_BIT_ROCK_LAW = "stribeck"      # drill_twin.physics.laws checks the name at run time


def _num(name, unit, description, lo, hi, why):
    return Key(name, float, unit, description, minimum=lo, maximum=hi, why=why)


# Shared bounds, each with its source. They admit laboratory rigs as well as field strings:
# a lab rig is a motor, a slender shaft of millimetres across and tens of centimetres to a
# few metres long, and a disc or bit pressed on a friction pad or a rock sample (the TU
# Eindhoven setup of Mihajlovic et al., J. Dyn. Sys. Meas. Control 126, 2004: a steel string
# of about 2 mm across; bench rigs with 6-12 mm shafts of 0.5-2 m are common).
# Lengths: the longest wells ever drilled measure ~12-15 km along the hole (Kola SG-3 12.3 km
# deep; Sakhalin's Chayvo/Odoptu extended-reach wells ~15 km), so no section of a string is
# longer than 20 km; a lab shaft or a short sub is a few centimetres at the least.
LENGTH_M = (0.01, 20_000.0, "no well is longer than ~15 km; a lab shaft or a sub is at least "
            "a few cm")
# Outer diameters: from a lab rig's 2 mm steel string and coiled tubing (19 mm) up to the
# largest collars (~0.3 m) and conductor pipe (~0.9 m).
OUTER_M = (0.002, 1.0, "from a lab rig's 2 mm string to 1 m conductor pipe")
# Inner diameters: 0 (a solid bar) up to the outer bound; the wall rule below does the rest.
INNER_M = (0.0, 1.0, "drill-string tubes are at most 1 m across")
# Viscous damping: at 1 rpm (0.105 rad/s) a damper of 1e7 N m s/rad takes ~1 MN m, ten times
# the torque of the largest top drives (~100 kN m); no drive or string damps more.
DAMPING = (0.0, 1.0e7, "1e7 N m s/rad takes 1 MN m at 1 rpm, ten times any top drive")
# Bit-rock friction coefficients: measured values lie within 0.1-1.0; 2 is a generous cap.
MU = (0.0, 2.0, "bit-rock friction coefficients are below ~1")

# The thinnest wall of a tube that carries drilling torque (coiled tubing: ~2-3 mm) is above
# 1 mm; a thinner wall makes the polar moment vanish in rounding (a 'pipe' of zero stiffness).
MIN_WALL_M = 1.0e-3

PAPER_KEYS: tuple[Key, ...] = (
    Key("case_name", str, "-", "name of the case, used in outputs", minimum=1, maximum=100,
        why="a name of 1 to 100 printable characters on one line"),
    # any drill-string metal: aluminium G 26 GPa, titanium 44, steel 80, tungsten alloy ~160
    _num("shear_modulus_pa", "Pa", "G, shear modulus of the string steel", 1.0e10, 3.0e11,
         "drill-string metals range from aluminium's 26 GPa to tungsten alloy's ~160 GPa"),
    # aluminium 2700, titanium 4500, steel 7850, tungsten alloy up to ~18500 kg/m^3
    _num("density_kg_m3", "kg/m^3", "rho, density of the string steel", 1500.0, 20_000.0,
         "drill-string metals range from aluminium's 2700 to tungsten alloy's ~18500"),
    _num("pipe_length_m", "m", "l_dp, drill pipe length", *LENGTH_M),
    _num("pipe_outer_diameter_m", "m", "d_o,dp, drill pipe outer diameter", *OUTER_M),
    _num("pipe_inner_diameter_m", "m", "d_i,dp, drill pipe inner diameter", *INNER_M),
    _num("hwdp_length_m", "m", "l_hdp, heavy-weight drill pipe length", *LENGTH_M),
    _num("hwdp_outer_diameter_m", "m", "d_o,hw, HWDP outer diameter", *OUTER_M),
    _num("hwdp_inner_diameter_m", "m", "d_i,hw, HWDP inner diameter", *INNER_M),
    _num("collar_length_m", "m", "l_dc, drill collar (BHA) length", *LENGTH_M),
    _num("collar_outer_diameter_m", "m", "d_o,dc, drill collar outer diameter", *OUTER_M),
    _num("collar_inner_diameter_m", "m", "d_i,dc, drill collar inner diameter", *INNER_M),
    # rotary tables and top drives gear 1:1 (direct drive) to ~15:1
    _num("gear_ratio", "-", "n, table torque = n * motor torque", 0.1, 100.0,
         "drilling drives gear 1:1 to ~15:1"),
    # a 20 W lab servo's rotor has ~1e-6 kg m^2 (maxon EC 32: 2e-6), a 1 kW servo's ~1e-3,
    # a multi-MW machine's ~1e3
    _num("motor_inertia_kg_m2", "kg m^2", "J_m, motor inertia", 1.0e-7, 1.0e4,
         "motor rotors have ~1e-6 (20 W lab servo) to ~1e3 (multi-MW) kg m^2"),
    # the paper's table: 930 kg m^2; a lab rig's top disc or coupling hub has ~1e-5
    _num("rotary_table_inertia_kg_m2", "kg m^2", "J_rt, rotary table inertia", 1.0e-7, 1.0e5,
         "from a lab rig's coupling hub (~1e-6) to 100 times the paper's 930 kg m^2 table"),
    # the largest top drives give ~100-135 kN m at the quill; a lab servo ~0.01-1 N m
    _num("max_motor_torque_nm", "N m", "motor torque limit", 1.0e-3, 1.0e6,
         "from a lab servo's ~0.01 N m to ten times the largest top drive's ~100 kN m"),
    _num("drive_damping_nm_s_rad", "N m s/rad", "C_ms, drive-system viscous damping", *DAMPING),
    _num("pipe_damping_nm_s_rad", "N m s/rad", "C_dp, drill-pipe damping (lumped model)",
         *DAMPING),
    _num("bha_damping_nm_s_rad", "N m s/rad", "C_eb, BHA viscous damping", *DAMPING),
    # the largest (36 in) bits are rated ~1.3 MN; the largest rigs hoist ~9 MN in all
    _num("weight_on_bit_n", "N", "W_ob, weight on bit", 0.0, 5.0e6,
         "beyond the ~1.3 MN rating of the largest bits"),
    # a lab rig's friction contact (a pin or pad on a disc) is a few mm from the axis;
    # slim-hole bits are ~38 mm across, the largest conductor bits ~1.07 m (42 in)
    _num("bit_radius_m", "m", "R_b, bit radius (a lab rig: the friction contact's effective "
         "radius)", 1.0e-3, 0.6, "from a lab rig's contact at a few mm to ~1.07 m bits"),
    _num("static_friction_coefficient", "-", "mu_sb, static bit-rock friction coefficient",
         *MU),
    _num("coulomb_friction_coefficient", "-", "mu_cb, Coulomb bit-rock friction coefficient",
         *MU),
    # the Stribeck drop is over within ~1/gamma rad/s: at 100 s/rad, 0.01 rad/s (0.1 rpm)
    _num("friction_decay_s_rad", "s/rad", "gamma_b, Stribeck decay of the friction law",
         0.0, 100.0, "at 100 s/rad the friction drop is over by 0.1 rpm"),
)


# --- the multi_section string: all optional, so the paper's files load unchanged.
# Without section_* keys the sections are the drill pipe, HWDP and collars above.
STRING_KEYS: tuple[Key, ...] = (
    _opt("section_names", "-", "names of the string's sections, surface first (default "
         "'section 1', ...; without section_lengths_m it names pipe, HWDP, collars)", 1, 100,
         "a name of 1 to 100 printable characters on one line", (), kind=str, array=True),
    _opt("section_lengths_m", "m", "lengths of the string's sections, surface first (default: "
         "the drill pipe, HWDP and collars of the keys above)", *LENGTH_M, (), array=True),
    _opt("section_outer_diameters_m", "m", "outer diameters of the sections, surface first",
         *OUTER_M, (), array=True),
    _opt("section_inner_diameters_m", "m", "inner diameters of the sections, surface first",
         *INNER_M, (), array=True),
    # a lab rig's bit disc has ~1e-4 kg m^2; a 6 in bit alone ~0.3; 1e4 is ten collars' worth
    _opt("bit_inertia_kg_m2", "kg m^2", "lumped inertia at the bottom of the multi_section "
         f"string: bit and near-bit subs (default {DEFAULT_BIT_INERTIA_KG_M2:g}, an estimate, "
         "not a paper value; 0 a massless bit, its speed from the torque balance against the "
         "line)", 0.0, 1.0e4, "from a massless bit (0) or a lab rig's disc (~1e-4) to a whole "
         "BHA (1e4)",
         DEFAULT_BIT_INERTIA_KG_M2),
    # over 20 km of string, 500 per metre is the 1e7 N m s/rad bound of the lumped dampers
    _opt("string_damping_nm_s_rad_m", "N m s/rad per m", "viscous damping along the string: "
         "a torque per metre of c * w(x) (default 0)", 0.0, 500.0,
         "over a 20 km string, the 1e7 N m s/rad bound of the lumped dampers", 0.0),
    _opt("survey_measured_depths_m", "m", "well path: measured depths of the survey stations, "
         "increasing (default: a vertical well)", 0.0, LENGTH_M[1], LENGTH_M[2], (),
         array=True),
    _opt("survey_inclinations_deg", "deg", "well path: inclination at each survey station, "
         "linear in measured depth between them; the first holds above the first station, "
         "the last below the last", 0.0, 180.0,
         "0 is vertical down, 90 horizontal, 180 vertical up", (), array=True),
    # the heaviest drilling muds are ~2.6 SG (2600 kg/m^3); 0 means no mud (air)
    _opt("mud_density_kg_m3", "kg/m^3", "drilling-fluid density, for the string's buoyed "
         "weight (default 0: no mud)", 0.0, 3000.0, "the heaviest muds are ~2600 kg/m^3", 0.0),
    # torque-and-drag friction factors lie within ~0.1-0.5 (Johancsik et al., SPE 11380)
    _opt("wall_static_friction_coefficient", "-", "string-wall static friction coefficient "
         "(soft string: normal force = buoyed weight per metre * sin(inclination); default 0)",
         *MU[:2], "string-wall friction factors are ~0.1-0.5", 0.0),
    _opt("wall_coulomb_friction_coefficient", "-", "string-wall sliding (Coulomb) friction "
         "coefficient, at most the static one (default 0)", *MU[:2],
         "string-wall friction factors are ~0.1-0.5", 0.0),
    # the nodes lie a whole number of wave-travel steps apart (c dt = 3.2 m at 1 ms) anyway
    _opt("friction_node_spacing_m", "m", "spacing of the nodes that carry the string damping "
         f"and the wall friction (default {DEFAULT_FRICTION_NODE_SPACING_M:g}; rounded to whole "
         "steps of wave travel, at least one)", 0.01, LENGTH_M[1],
         "no finer than 1 cm; no coarser than a string", DEFAULT_FRICTION_NODE_SPACING_M),
)
# --- the bit-rock law: which one (drill_twin.physics.laws); the law's own parameters are
# keys of its module (its CASE_KEYS: law_keys() below), the paper's are keys above
LAW_CHOICE: tuple[Key, ...] = (
    _opt("bit_rock_law", "-", f"the bit-rock friction law, a name of drill_twin.physics.laws "
         f"(default {DEFAULT_BIT_ROCK_LAW}: the paper's Stribeck law with the Karnopp switch)",
         1, 100, "a law's name", DEFAULT_BIT_ROCK_LAW, kind=str),
)

# --- measured constants that override the geometry (a lab rig is known by its measured
# stiffness and inertia, not by pipe tables). Optional; 0 (the default) derives the value
# from the geometry keys, which stay in the file. The stiffness and J_ds act on the lumped
# model, J_eb on the distributed one (and on J_ds); the wave models' pipes are built from
# impedance and travel time per section, which one stiffness does not fix, and the
# multi_section bit lump is bit_inertia_kg_m2: there the geometry keys hold (docs/lab_rig.md).
OVERRIDE_KEYS: tuple[Key, ...] = (
    # a 2 mm steel string of 1.5 m: ~0.08 N m/rad; a 0.3 m collar 1 m long: ~6e7
    Key("pipe_stiffness_nm_rad", float, "N m/rad", "K_dp, measured torsional stiffness of "
        "the string: overrides G Jp / l_dp of the geometry in the lumped model (0: from the "
        "geometry)", minimum=1.0e-3, maximum=1.0e8, default=0.0, zero_allowed=True,
        why="from a lab rig's 2 mm string (~0.08) to a 1 m collar (~6e7); 0: from the "
        "geometry"),
    # a lab rig's bit disc: ~1e-4 kg m^2; the paper's J_ds ~ 400; a whole BHA ~1e4
    Key("lumped_bit_inertia_kg_m2", float, "kg m^2", "J_ds, measured bit-side inertia: "
        "overrides J_dc + J_dp/3 + J_hdp of the geometry in the lumped model (0: from the "
        "geometry)", minimum=1.0e-7, maximum=1.0e5, default=0.0, zero_allowed=True,
        why="from a lab rig's disc (~1e-4) to ten whole BHAs; 0: from the geometry"),
    # the D-L model's bit-side lump: the paper's J_eb ~ 250-400 kg m^2; a lab disc ~1e-4
    Key("bha_inertia_kg_m2", float, "kg m^2", "J_eb, measured bit-side inertia of the "
        "distributed model (and of the lumped J_ds = J_eb + J_dp/3 unless that is given): "
        "overrides J_dc + J_hdp of the geometry (0: from the geometry)", minimum=1.0e-7,
        maximum=1.0e5, default=0.0, zero_allowed=True,
        why="from a lab rig's disc (~1e-4) to ten whole BHAs; 0: from the geometry"),
)

# --- the axial side: all optional (docs/model.md, Axial-torsional lumped model), so every
# other case file loads and runs unchanged (the rgd law's own keys are in its module,
# drill_twin/physics/laws/rgd.py). The ranges: steels and drill-pipe alloys (aluminium
# 70 GPa, titanium 110, steel 200-210), Aarsnes & van de Wouw (J. Sound Vib. 2019).
AXIAL_KEYS: tuple[Key, ...] = (
    _opt("axial_dynamics", "-", "1.0: the axial motion of the bit is a state of the "
         "axial-torsional model (weight on bit from the hoist and the bit-rock law); 0.0: "
         "weight on bit is weight_on_bit_n (default 0.0)", 0.0, 1.0, "0.0 (off) or 1.0 (on)",
         0.0),
    _opt("youngs_modulus_pa", "Pa", "E, Young's modulus of the string metal (default 200 GPa, "
         "steel)", 5.0e10, 4.5e11, "aluminium's 70 GPa to tungsten alloy's ~400 GPa", 2.0e11),
    _opt("bit_mass_kg", "kg", "the bit's own axial lump, added to the BHA's (default 0: a "
         "massless bit)", 0.0, 1.0e4, "a bit weighs 10-500 kg; 1e4 kg is a whole BHA", 0.0),
    _opt("string_axial_damping_n_s_m2", "N s/m per m", "viscous axial damping along the "
         "string: a force per metre of c * v (default 0)", 0.0, 1.0e3,
         "over 20 km, 2e7 N s/m: 20 MN at 1 m/s, twice any hook rating", 0.0),
    _opt("hook_stiffness_n_m", "N/m", "axial stiffness of the hook, block and derrick between "
         "the block speed and the string's top (default 0: rigid)", 0.0, 1.0e10,
         "0 means rigid; derricks and lines are ~1e7-1e8 N/m", 0.0),
    _opt("block_speed_m_s", "m/s", "the hoist's block speed, down positive: the driller's "
         "rate-of-penetration set-point (default 0: the block held)", -1.0, 1.0,
         "drilling is 1-100 m/h (3e-4 to 3e-2 m/s); tripping up to ~1 m/s", 0.0),
)
# the schema's own keys; each bit-rock law adds its own (its CASE_KEYS): case_keys()
CORE_KEYS = PAPER_KEYS + STRING_KEYS + LAW_CHOICE + OVERRIDE_KEYS + AXIAL_KEYS
_CORE_BY_NAME = {k.name: k for k in CORE_KEYS}


def law_keys() -> tuple[Key, ...]:
    """The case keys the registered bit-rock laws declare (each law's ``CASE_KEYS``), in the
    registry's order: asked of the registry at each call, so a law registered later
    (:func:`drill_twin.physics.laws.register_law`) has its keys checked, loaded, written and
    declared as ROS parameters like every other key. Every law's keys are keys of every
    case (a case that selects another law keeps their defaults). ValueError if a law
    declares a key of the schema's own."""
    from drill_twin.physics.laws import declared_case_keys

    keys = declared_case_keys()             # the same tuple while the registry is unchanged
    if keys is not _joined[0]:
        clash = [k.name for k in keys if k.name in _CORE_BY_NAME]
        if clash:
            raise ValueError(f"bit-rock law key(s) {', '.join(clash)} are keys of the case "
                             "schema already (drill_twin/case/schema.py): a law declares "
                             "only its own")
        _joined[:] = [keys, CORE_KEYS + keys,
                      MappingProxyType({**_CORE_BY_NAME, **{k.name: k for k in keys}})]
    return keys


_joined: list = [None, CORE_KEYS, MappingProxyType(_CORE_BY_NAME)]   # of the last law_keys()


def case_keys() -> tuple[Key, ...]:
    """Every case key: the schema's own (:data:`CORE_KEYS`), then the laws' (:func:`law_keys`)."""
    law_keys()
    return _joined[1]


def keys_by_name() -> Mapping[str, Key]:
    """{name: Key} of every case key (:func:`case_keys`), read-only."""
    law_keys()
    return _joined[2]


# The case keys a running simulation may change (scenario events, live parameters): the
# bit-rock interaction, the damping and the wall friction (with the mud's buoyancy). Geometry, material and the drive are fixed for a run;
# the pipe length changes only by drilling ahead (a scenario's rate of penetration).
LIVE_KEYS: tuple[str, ...] = (
    "weight_on_bit_n",
    "static_friction_coefficient",
    "coulomb_friction_coefficient",
    "friction_decay_s_rad",
    "drive_damping_nm_s_rad",
    "pipe_damping_nm_s_rad",
    "bha_damping_nm_s_rad",
    "string_damping_nm_s_rad_m",
    "wall_static_friction_coefficient",
    "wall_coulomb_friction_coefficient",
    "mud_density_kg_m3",
)



def live_keys() -> tuple[str, ...]:
    """The case keys a running simulation may change: :data:`LIVE_KEYS` and the laws' own
    keys that their ``LIVE_KEYS`` name (asked of the law registry now)."""
    from drill_twin.physics.laws import declared_live_keys

    law_keys()                              # the laws' keys, checked against the schema's
    return LIVE_KEYS + tuple(n for n in declared_live_keys() if n not in LIVE_KEYS)


# (inner, outer) pairs: the inner diameter must be below the outer one by two walls.
DIAMETER_PAIRS = (
    ("pipe_inner_diameter_m", "pipe_outer_diameter_m"),
    ("hwdp_inner_diameter_m", "hwdp_outer_diameter_m"),
    ("collar_inner_diameter_m", "collar_outer_diameter_m"),
)
