# The axial-torsional example: the published parameter set of Aarsnes & van de Wouw,
# "Axial and torsional self-excited vibrations of a distributed drill-string",
# J. Sound Vib. 2019: one uniform 2000 m section of 5 in drill pipe on a PDC bit that cuts
# and rubs by the Richard-Germay-Detournay law (docs/model.md, Bit-rock law rgd).
# Run it with the lumped_axial model, or with multi_section for axial and torsional waves
# along the string, at 60 rpm (a speed controller) and the block lowered at 30 m/h. The
# lumped model needs HWDP and collar lengths: 1 m each of the same pipe, so the string is
# uniform. The drive and the lumped dampers are case 2's (the paper gives none).
/**:
  ros__parameters:
    case_name: "case5_axial_torsional_2000m"
    shear_modulus_pa: 77.0e+9           # G [Pa]
    density_kg_m3: 8000.0               # rho [kg/m^3]
    youngs_modulus_pa: 200.0e+9         # E [Pa]
    pipe_length_m: 2000.0               # one uniform section [m]
    pipe_outer_diameter_m: 0.127        # 5 in pipe, 127 / 108 mm
    pipe_inner_diameter_m: 0.108
    hwdp_length_m: 1.0                  # the same pipe (the lumped model's BHA keys)
    hwdp_outer_diameter_m: 0.127
    hwdp_inner_diameter_m: 0.108
    collar_length_m: 1.0
    collar_outer_diameter_m: 0.127
    collar_inner_diameter_m: 0.108
    section_lengths_m: [2000.0]         # multi_section: one uniform section
    section_outer_diameters_m: [0.127]
    section_inner_diameters_m: [0.108]
    gear_ratio: 7.2
    motor_inertia_kg_m2: 23.0
    rotary_table_inertia_kg_m2: 930.0
    max_motor_torque_nm: 2500.0
    drive_damping_nm_s_rad: 425.0
    pipe_damping_nm_s_rad: 23.0
    bha_damping_nm_s_rad: 50.0
    weight_on_bit_n: 100000.0           # used only with axial_dynamics 0.0
    bit_radius_m: 0.108                 # a [m]
    static_friction_coefficient: 0.8    # the Stribeck law's (not used by rgd)
    coulomb_friction_coefficient: 0.5
    friction_decay_s_rad: 0.9
    bit_rock_law: "rgd"
    axial_dynamics: 1.0
    block_speed_m_s: 8.333333333333333e-03   # 30 m/h: the hoist's speed at the start
    rgd_intrinsic_specific_energy_pa: 60.0e+6   # eps
    rgd_force_ratio: 0.6                        # zeta
    rgd_contact_strength_pa: 60.0e+6            # sigma
    rgd_wear_flat_length_m: 0.011               # l
    rgd_contact_friction_coefficient: 0.6       # mu
    rgd_bit_constant: 2.0                       # gamma (= 1 in codes writing gamma mu a W_f)
    bit_blade_count: 4.0                        # N
