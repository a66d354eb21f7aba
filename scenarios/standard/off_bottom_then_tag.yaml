# The bit is picked up off bottom at 40 s (no bit-rock friction) and tags bottom again at
# 70 s with the weight it had (case 2, 60 rpm): the string must take the load back.
name: off_bottom_then_tag
description: off bottom at 40 s, tagging bottom at 70 s, 60 rpm, case 2
case: case2
model: distributed
duration_s: 130.0
speed_setpoint_rpm: 60.0
score_from_s: 20.0
controller:
  law: pi
  control_period_s: 0.01
events:
  - at_s: 40.0
    bit: off_bottom
    label: off bottom
  - at_s: 70.0
    bit: on_bottom
    label: tag bottom
