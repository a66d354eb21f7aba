name: autodriller_rop_case5
description: case 5 (the rgd bit on 2000 m of pipe) drilling ahead at 60 rpm, the autodriller
  lowering the block at 30 m/h (ROP mode) from the first touch of bottom, the weight on bit
  limited to the law's at 60 m/h (136 kN)
case: case5_axial_torsional_2000m
model: lumped_axial
duration_s: 120.0
speed_setpoint_rpm: 60.0
score_from_s: 60.0
controller:
  law: pi
  control_period_s: 0.01
autodriller:                # the hoist's loop (docs/control.md): the block at the ROP set-point
  rate_of_penetration_m_h: 30.0
objective:
  max_stick_fraction: 0.05
  max_speed_error_rms_rpm: 12.0      # a fifth of the set-point, as the standard battery
  max_torque_limit_fraction: 0.2
  min_rop_m_h: 10.0                  # drilling ahead: a third of the set-point
