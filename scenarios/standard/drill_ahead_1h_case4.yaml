# An hour of drilling ahead on the deviated example well (case 4: 4700 m measured depth,
# 60 deg tangent, multi-section string with wall friction): 50 rpm, the bit on bottom, the
# hole deepened at 30 m/h from 60 s on, so the string grows by 29.5 m (4300 m -> 4329.5 m
# of drill pipe) and its wave travel time with it, once per control period. At 50 rpm the
# stiff PI and the soft-torque PI stick and slip on this string (a stick-slip period of about
# 10 s), the impedance-matching ztorque does not. The controller runs at 5 Hz
# (control_period_s 0.2 s, the live rig's publish rate): 50 samples per stick-slip cycle,
# and 18 000 control periods in the hour. Each period of drilling ahead hands the plant the
# longer string (Plant.set_case through the multi_section model's drilling-ahead shortcut:
# only the top section's tail re-sampled, about 0.1 ms, near the period's 200 steps of
# physics), a large part of the run's cost, so the rate is no higher than the control needs.
name: drill_ahead_1h_case4
description: an hour of drilling ahead at 30 m/h on the deviated case 4 well, 50 rpm, 5 Hz control
case: case4
model: multi_section
duration_s: 3600.0
speed_setpoint_rpm: 50.0
score_from_s: 60.0
controller:
  law: pi
  control_period_s: 0.2
events:
  - at_s: 60.0
    set: {rate_of_penetration_m_h: 30.0}
    label: drilling ahead at 30 m/h
# What counts as drilling (the scorecard's objective; the same rule in every standard
# scenario): the bit cuts rock at least 95 % of the scored time (stuck at most 5 %), it turns
# within 20 % of the set-point (RMS error; 20 % of 50 rpm), and the drive is at its torque limit at
# most a fifth of the time (a drive pinned at its limit has no authority left).
objective:
  max_stick_fraction: 0.05
  max_speed_error_rms_rpm: 10
  max_torque_limit_fraction: 0.2
