# Case study 2 of Alkaragoolee, Ebrahimi & Whalley, "A Hybrid model for a Drilling Process
# for Hydrocarbon Well Boring Operations", Table A-1: 2000 m of drill pipe.
# ROS 2 parameter-file format: the simulator and controller nodes read this file with
# --params-file, and drill_twin.physics.load_case reads the same file offline.
# All values are SI (m, kg, s, N, rad). Doubles are written as doubles (1.0, not 1).
# Derived constants (K_dp, J_ms, J_ds, J_eb, xi, tau) are computed from these in
# drill_twin/case/derived.py and are deliberately not repeated here.
/**:
  ros__parameters:
    case_name: "case2_2000m"
    # --- material (steel) ---
    shear_modulus_pa: 79.6e+9           # G, shear modulus of steel [Pa]
    density_kg_m3: 7850.0               # rho, density of steel [kg/m^3]
    # --- drill pipe (the distributed element) ---
    pipe_length_m: 2000.0               # l_dp [m]
    pipe_outer_diameter_m: 0.127        # d_o,dp = 127 mm
    pipe_inner_diameter_m: 0.1086       # d_i,dp = 108.6 mm
    # --- heavy-weight drill pipe (part of the bit-side lump) ---
    hwdp_length_m: 110.0                # l_hdp [m]
    hwdp_outer_diameter_m: 0.127        # d_o,hw = 127 mm
    hwdp_inner_diameter_m: 0.0762       # d_i,hw = 76.2 mm
    # --- drill collar / BHA (part of the bit-side lump) ---
    collar_length_m: 150.0              # l_dc [m]
    collar_outer_diameter_m: 0.2286     # d_o,dc = 228.6 mm
    collar_inner_diameter_m: 0.0762     # d_i,dc = 76.2 mm
    # --- surface drive: motor, gearbox, rotary table ---
    gear_ratio: 7.2                     # n, table torque = n * motor torque [-]
    motor_inertia_kg_m2: 23.0           # J_m [kg m^2] (Table A-1 "J_m, J_r = 23,930")
    rotary_table_inertia_kg_m2: 930.0   # J_rt [kg m^2]
    max_motor_torque_nm: 2500.0         # motor torque limit (not in the paper) [N m]
    # --- damping ---
    drive_damping_nm_s_rad: 425.0       # C_ms, drive system [N m s/rad]
    pipe_damping_nm_s_rad: 23.0         # C_dp, along the drill pipe (lumped model only) [N m s/rad]
    bha_damping_nm_s_rad: 50.0          # C_eb, BHA viscous damping [N m s/rad]
    # --- bit-rock interaction (Eqs 6-8) ---
    weight_on_bit_n: 80000.0            # W_ob, weight on bit [N]
    bit_radius_m: 0.155575              # R_b [m]
    static_friction_coefficient: 0.8    # mu_sb [-]
    coulomb_friction_coefficient: 0.5   # mu_cb [-]
    friction_decay_s_rad: 0.9           # gamma_b in mu_b = mu_cb + (mu_sb - mu_cb) exp(-gamma_b |w|) [s/rad]
