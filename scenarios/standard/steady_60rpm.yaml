# Steady drilling at 60 rpm on case 2 (2000 m of pipe, Table A-1): no event, the controller
# holds the set-point from rest. Under the driller's stiff PI the bit sticks and slips.
name: steady_60rpm
description: steady drilling at 60 rpm, case 2
case: case2
model: distributed
duration_s: 100.0
speed_setpoint_rpm: 60.0
score_from_s: 20.0            # spin-up from rest is not scored (suppression time still is)
controller:
  law: pi
  control_period_s: 0.01
