"""The compiled control-law kernel shared by the controller node and ``simulate()``.

Every law maps (set-point, measured table speed, measured surface pipe torque) to a motor
torque command [N m], limited to the motor's range with anti-windup. The Python classes in
:mod:`drill_twin.control.laws` wrap :func:`control_step`; the compiled closed-loop runner in
:mod:`drill_twin.physics.simulate` calls it directly, so the node and the offline loop run the
same arithmetic, bit for bit.

Gains are table-side (N m of table torque per rad/s of table-speed error, and per rad of
integrated error); the motor command is the table torque divided by the gear ratio n.

Laws (``kind``):

* ``OPEN_LOOP``: ``T_m = T_rt / n`` with a constant table torque ``T_rt`` (the paper's
  experiment);
* ``PI`` and ``SOFT_TORQUE``: ``T_rt = Kp e + Ki integral(e dt)``, ``e = w_set - w_rt``; the two
  differ only in their gains (:mod:`drill_twin.control.tuning`);
* ``ZTORQUE``: the same PI on ``e = w_set - w_rt - T_hp / xi``, where ``T_hp`` is the surface
  pipe torque with its slow part removed by a first-order high-pass of time constant
  ``G_FILTER_S`` (impedance matching, see :class:`drill_twin.control.laws.ZTorque`).
"""

from drill_twin.compiled import njit

# law ids
OPEN_LOOP, PI, SOFT_TORQUE, ZTORQUE = 0, 1, 2, 3
# gain vector layout
G_KP, G_KI, G_GEAR, G_MAX_MOTOR, G_TABLE_TORQUE, G_IMPEDANCE, G_FILTER_S = range(7)
N_GAINS = 7
# controller state layout
C_INTEGRAL, C_TORQUE_LP, C_INITIALISED = range(3)
N_CSTATE = 3


@njit
def _clamp(value, limit):
    if value > limit:
        return limit
    if value < -limit:
        return -limit
    return value


@njit
def _pi_law(c, g, error_rad_s, dt_s):
    """PI on a speed error with conditional-integration anti-windup; returns motor torque.

    The integral is committed only while the output is inside the limits, or while the
    error drives the output back out of saturation, so it never winds up against the limit.
    """
    table = g[G_KP] * error_rad_s + g[G_KI] * (c[C_INTEGRAL] + error_rad_s * dt_s)
    motor = table / g[G_GEAR]
    limited = _clamp(motor, g[G_MAX_MOTOR])
    if limited == motor or (motor > 0.0) != (error_rad_s > 0.0):
        c[C_INTEGRAL] += error_rad_s * dt_s
    return limited


@njit
def _dynamic_torque(c, g, surface_torque_nm, dt_s):
    """Surface torque minus its first-order low-pass [N m] (a high-pass, backward Euler).

    The low-pass starts at the first measured value, so switching the law on mid-run gives
    no kick.
    """
    if c[C_INITIALISED] == 0.0:
        c[C_TORQUE_LP] = surface_torque_nm
        c[C_INITIALISED] = 1.0
    else:
        c[C_TORQUE_LP] += dt_s / (g[G_FILTER_S] + dt_s) * (surface_torque_nm - c[C_TORQUE_LP])
    return surface_torque_nm - c[C_TORQUE_LP]


@njit
def control_step(kind, c, g, setpoint_rad_s, table_speed_rad_s, surface_torque_nm, dt_s):
    """One controller update over ``dt_s`` [s]; returns the motor torque command [N m].

    ``c`` (state, ``N_CSTATE``) is updated in place; ``g`` is the gain vector (``N_GAINS``).
    """
    if kind == OPEN_LOOP:
        return _clamp(g[G_TABLE_TORQUE] / g[G_GEAR], g[G_MAX_MOTOR])
    error = setpoint_rad_s - table_speed_rad_s
    if kind == ZTORQUE:
        error -= _dynamic_torque(c, g, surface_torque_nm, dt_s) / g[G_IMPEDANCE]
    return _pi_law(c, g, error, dt_s)
