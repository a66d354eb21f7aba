# Case 4 (the deviated 4700 m well) drilling through the rgd bit-rock law with the axial side
# on: run it with the multi_section model (its axial waves, the hook, the wall friction along
# the combined axial and tangential slip; the section "Axial waves in the multi_section
# model" of docs/model.md). The law's rock and cutter parameters are case 5's (the published
# set of Aarsnes & van de Wouw) on this 12 1/4 in bit; 4 blades; the block at 30 m/h.
# Everything else is case 4.
# Case 4 (not from the paper): a deviated 12 1/4 in hole drilled to 4700 m measured depth with
# a 5 in drill string, for the multi_section model. Vertical to 500 m, building at
# 1.64 deg/30 m to 60 deg at 1600 m, holding 60 deg to the bit. 4300 m of drill pipe, 200 m
# of HWDP and 200 m of 8 in collars, water-based mud of 1200 kg/m^3.
# ROS 2 parameter-file format, like the paper's cases: the simulator and controller nodes read
# this file with --params-file, and drill_twin.physics.load_case("case4") reads it offline.
# All values are SI (m, kg, s, N, rad; inclinations in degrees). Doubles are written as
# doubles (1.0, not 1), arrays as [1.0, 2.0].
# Where each number comes from: "API" = API Spec 5DP / RP 7G nominal dimensions, "paper" =
# Table A-1 of Alkaragoolee, Ebrahimi & Whalley (the same rig as cases 1-3), "typical" = a
# common field value with no single source, "estimate" = our own order-of-magnitude figure.
/**:
  ros__parameters:
    case_name: "case4_deviated_rgd_4700m"
    # --- material (steel; paper) ---
    shear_modulus_pa: 79.6e+9           # G [Pa]
    density_kg_m3: 7850.0               # rho [kg/m^3]
    # --- the string for the paper's two models (the same three sections as below) ---
    pipe_length_m: 4300.0               # 5 in drill pipe
    pipe_outer_diameter_m: 0.127        # API: 5 in 19.50 lb/ft, OD 5.000 in
    pipe_inner_diameter_m: 0.1086       # API: ID 4.276 in (0.362 in wall)
    hwdp_length_m: 200.0                # typical: about 21 joints (7 stands) of HWDP above the collars
    hwdp_outer_diameter_m: 0.127        # typical 5 in HWDP (49.3 lb/ft), tube OD 5 in
    hwdp_inner_diameter_m: 0.0762       # ID 3 in
    collar_length_m: 200.0              # typical: about 21 collars of 9.4 m (31 ft)
    collar_outer_diameter_m: 0.2032     # typical for a 12 1/4 in hole: 8 in collars (API Spec 7-1 size)
    collar_inner_diameter_m: 0.0714375  # bore 2 13/16 in, the standard bore of 8 in collars
    # --- the same string as sections, surface first (read by the multi_section model) ---
    section_names: ["5 in drill pipe", "5 in HWDP", "8 in collars"]
    section_lengths_m: [4300.0, 200.0, 200.0]
    section_outer_diameters_m: [0.127, 0.127, 0.2032]
    section_inner_diameters_m: [0.1086, 0.0762, 0.0714375]
    bit_inertia_kg_m2: 25.0             # estimate: 12 1/4 in bit (~1-3 kg m^2), near-bit stabiliser
                                        # (~3-5) and subs (~1.3 per metre of 8 in body); the key's
                                        # default, chosen large enough for dt = 1 ms (max_dt_s)
    # --- well path (the issue's well: vertical, build, hold) ---
    survey_measured_depths_m: [0.0, 500.0, 1600.0]
    survey_inclinations_deg: [0.0, 0.0, 60.0]   # 60 deg held below 1600 m to the bit
    # --- mud and wall friction ---
    mud_density_kg_m3: 1200.0           # typical 10.0 ppg water-based mud
    wall_static_friction_coefficient: 0.25    # typical: Johancsik et al. (SPE 11380) give
    wall_coulomb_friction_coefficient: 0.20   # 0.25-0.40 in water-based mud for sliding; the
                                              # static/sliding split is our estimate
    # viscous damping along the string: laminar Couette flow of the mud between the pipe
    # (r 63.5 mm) and the hole (r 155.6 mm), 4 pi mu r^2 R^2 / (R^2 - r^2) with a plastic
    # viscosity mu = 0.02 Pa s (20 cP, typical for this mud): 1.2e-3 N m s/rad per m. It
    # gives the first pipe mode a quality factor of about 100; field-calibrated damping is
    # often several times larger (non-Newtonian mud, eccentric pipe): calibrate for a real well.
    string_damping_nm_s_rad_m: 0.0012
    # --- surface drive (paper: the same rig as cases 1-3) ---
    gear_ratio: 7.2                     # n [-]
    motor_inertia_kg_m2: 23.0           # J_m [kg m^2]
    rotary_table_inertia_kg_m2: 930.0   # J_rt [kg m^2]
    max_motor_torque_nm: 7000.0         # typical: ~50 kN m at the string, the continuous rating of a
                                        # modern top drive, / n; the paper's 2500 N m (18 kN m at
                                        # the table) cannot turn this string against the wall
    # --- lumped damping (paper models; multi_section keeps C_ms at the drive, C_eb at the bit) ---
    drive_damping_nm_s_rad: 425.0       # C_ms (paper)
    pipe_damping_nm_s_rad: 61.5         # C_dp, linear in pipe length between the paper's cases 2
                                        # (23 at 2000 m) and 3 (85 at 5700 m); no physical source
    bha_damping_nm_s_rad: 81.1          # C_eb, the same interpolation (50 and 100)
    # --- bit-rock interaction (paper; Eqs 6-8) ---
    weight_on_bit_n: 80000.0            # W_ob (paper); typical for a 12 1/4 in PDC bit
    bit_radius_m: 0.155575              # R_b: a 12 1/4 in bit (paper)
    static_friction_coefficient: 0.8    # mu_sb (paper)
    coulomb_friction_coefficient: 0.5   # mu_cb (paper)
    friction_decay_s_rad: 0.9           # gamma_b (paper)
    # friction_node_spacing_m: left at its default (100 m); see docs/multi_section.md
    bit_rock_law: "rgd"
    axial_dynamics: 1.0
    youngs_modulus_pa: 207.0e+9                 # E of the string steel
    block_speed_m_s: 8.333333333333333e-03     # 30 m/h
    rgd_intrinsic_specific_energy_pa: 60.0e+6   # eps
    rgd_force_ratio: 0.6                        # zeta
    rgd_contact_strength_pa: 60.0e+6            # sigma
    rgd_wear_flat_length_m: 0.011               # l
    rgd_contact_friction_coefficient: 0.6       # mu
    rgd_bit_constant: 2.0                       # gamma (= 1 in codes writing gamma mu a W_f)
    bit_blade_count: 4.0                        # N
