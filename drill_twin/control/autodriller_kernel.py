"""The compiled autodriller kernel: the hoist's block-speed command from the weight on bit.

The autodriller is a second loop beside the torque law (docs/control.md, Autodriller). It
reads the weight on bit (the driller's weight indicator, or the downhole sub) and the hook
load, and commands the block speed V_0 [m/s, down positive] that the hoist lowers the
string at. Three stages per update:

1. the weight through a first-order low-pass of time constant ``weight_filter_s``
   (backward Euler, started at the first sample; 0: none): W_f;
2. the PI in velocity (incremental) form on ``e = W_ref - W_f``,

       V*_k = V*_{k-1} + Kp (e_k - e_{k-1}) + Ki dt e_k

   limited to the range ``[-max_pickup, ceiling]`` (``ceiling`` = ``max_block_speed``, and
   in ROP mode also the ROP set-point: the slower of the two channels wins) and to ``>= 0``
   while the hook load is at or above ``max_hook_load`` (no pull above the limit).
   ``V*_{k-1}`` is the limited value, so the integral never runs beyond a limit (the
   incremental form's anti-windup) and a switch between the ROP and the WOB channel is
   bumpless;
3. the command follows V* at most ``max_block_acceleration dt`` per update (the hoist
   cannot jump). This stage has its own state: were the PI's own value clipped by it, the
   noise of each weight sample (through Kp) would hit the clip at every update and the
   integral action would be lost.

* WOB mode: ``W_ref`` = the WOB set-point;
* ROP mode: ``W_ref`` = the WOB limit ``max_weight_on_bit``: the block runs at the ROP
  set-point until the weight would pass the limit, then the WOB channel holds the limit.

The first update only primes ``e_{k-1}`` and the filter (no proportional kick); in ROP mode
it also opens the WOB channel (V* = the ceiling), so the block goes to the ROP set-point at
the acceleration limit. The incremental form's tracking has a price: a noisy weight at a
range limit is rectified there (the excursions beyond the limit are dropped), so near a
limit the mean command sits a little inside it.
"""

from drill_twin.compiled import njit

MODE_WOB, MODE_ROP = 0, 1
# gain vector layout
(A_MODE, A_KP, A_KI, A_WOB_SET, A_ROP_SET, A_MAX_WOB, A_MAX_SPEED, A_MAX_PICKUP, A_MAX_ACCEL,
 A_MAX_HOOK, A_FILTER_S) = range(11)
N_AGAINS = 11
# state layout: the command sent [m/s], the PI's limited value V* [m/s], the last WOB error
# [N], the filtered weight [N], primed (0/1)
S_SPEED, S_TARGET, S_ERROR, S_WEIGHT, S_PRIMED = range(5)
N_ASTATE = 5


@njit
def autodriller_step(s, g, weight_on_bit_n, hook_load_n, dt_s):
    """One update over ``dt_s`` [s]; returns the block-speed command [m/s, down positive].

    ``s`` (``N_ASTATE``) is updated in place; ``g`` is the gain vector (``N_AGAINS``).
    """
    rop_mode = g[A_MODE] == MODE_ROP
    reference = g[A_MAX_WOB] if rop_mode else g[A_WOB_SET]
    if s[S_PRIMED] == 0.0:
        s[S_WEIGHT] = weight_on_bit_n
    else:
        s[S_WEIGHT] += dt_s / (g[A_FILTER_S] + dt_s) * (weight_on_bit_n - s[S_WEIGHT])
    error = reference - s[S_WEIGHT]
    ceiling = g[A_MAX_SPEED]
    if rop_mode and g[A_ROP_SET] < ceiling:
        ceiling = g[A_ROP_SET]
    if s[S_PRIMED] == 0.0:
        s[S_ERROR] = error
        s[S_PRIMED] = 1.0
        if rop_mode:            # the WOB channel is a limit: it starts open
            s[S_TARGET] = ceiling
    v = s[S_TARGET] + g[A_KP] * (error - s[S_ERROR]) + g[A_KI] * dt_s * error
    floor = -g[A_MAX_PICKUP]
    if hook_load_n >= g[A_MAX_HOOK] and floor < 0.0:
        floor = 0.0
    if v > ceiling:
        v = ceiling
    if v < floor:
        v = floor
    s[S_TARGET] = v
    s[S_ERROR] = error
    last = s[S_SPEED]
    step = g[A_MAX_ACCEL] * dt_s
    if v > last + step:
        v = last + step
    if v < last - step:
        v = last - step
    s[S_SPEED] = v
    return v
