# Steady drilling at 120 rpm on case 2: above the critical speed the string can rotate
# smoothly once it is spun up; a controller should get there and stay there.
name: steady_120rpm
description: steady drilling at 120 rpm, case 2
case: case2
model: distributed
duration_s: 100.0
speed_setpoint_rpm: 120.0
score_from_s: 20.0
controller:
  law: pi
  control_period_s: 0.01
