"""Unit conversions people need at the edges (SI inside, rpm for people): one definition each.

``RAD_S_PER_RPM`` is the one factor from a set-point in rpm to rad/s: the control laws, the
controller node's live set-point change and the paper checks all multiply by it, so the same
rpm gives the same rad/s bit for bit everywhere.
"""

import math

RAD_S_PER_RPM = 2.0 * math.pi / 60.0
RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
