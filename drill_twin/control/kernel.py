"""The compiled control-law kernel shared by the controller node and ``simulate()``.

Every law maps (set-point, measured table speed, measured surface pipe torque) to a motor
torque command [N m], limited to the motor's range with anti-windup. The Python classes in
:mod:`drill_twin.control` wrap :func:`control_step`; the compiled closed-loop runner in
:mod:`drill_twin.physics.simulate` calls it directly, so the node and the offline loop run the
same arithmetic.

Gains are table-side (N m of table torque per rad/s of table speed); the motor command is the
table torque divided by the gear ratio.
"""

from drill_twin.physics._jit import njit

# law ids
OPEN_LOOP, PI, SOFT_TORQUE, ZTORQUE = 0, 1, 2, 3
# gain vector layout
G_KP, G_KI, G_GEAR, G_MAX_MOTOR, G_TABLE_TORQUE, G_IMPEDANCE, G_FILTER_S, G_SPARE = range(8)
N_GAINS = 8
# controller state layout
C_INTEGRAL, C_TORQUE_LP, C_INITIALISED, C_SPARE = range(4)
N_CSTATE = 4


@njit
def _clamp(value, limit):
    if value > limit:
        return limit
    if value < -limit:
        return -limit
    return value


@njit
def _pi_law(c, g, error_rad_s, dt_s):
    """PI on a speed error with conditional-integration anti-windup; returns motor torque."""
    table = g[G_KP] * error_rad_s + g[G_KI] * (c[C_INTEGRAL] + error_rad_s * dt_s)
    motor = table / g[G_GEAR]
    limited = _clamp(motor, g[G_MAX_MOTOR])
    # integrate only while unsaturated, or while the error drives out of saturation
    if limited == motor or (motor > 0.0) != (error_rad_s > 0.0):
        c[C_INTEGRAL] += error_rad_s * dt_s
    return limited


@njit
def control_step(kind, c, g, setpoint_rad_s, table_speed_rad_s, surface_torque_nm, dt_s):
    """One controller update over ``dt_s``; returns the motor torque command [N m]."""
    if kind == OPEN_LOOP:
        return _clamp(g[G_TABLE_TORQUE] / g[G_GEAR], g[G_MAX_MOTOR])
    error = setpoint_rad_s - table_speed_rad_s
    return _pi_law(c, g, error, dt_s)
