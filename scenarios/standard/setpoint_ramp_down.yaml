# The set-point is ramped from 150 rpm down to 30 rpm over 60 s, through the critical speed
# of case 2 (where smooth rotation gives way to stick-slip), and held there.
name: setpoint_ramp_down
description: set-point ramp 150 to 30 rpm over 60 s through the critical speed, case 2
case: case2
model: distributed
duration_s: 130.0
speed_setpoint_rpm: 150.0
score_from_s: 20.0
controller:
  law: pi
  control_period_s: 0.01
events:
  - at_s: 40.0
    ramp: {speed_setpoint_rpm: 30.0}
    over_s: 60.0
    label: ramp to 30 rpm
