"""The wall friction of a deviated string with the axial side on (compiled): one Coulomb
force per node, in the direction of the node's combined axial and tangential slip.

At a node with the normal force N (contact radius r), the axial wave difference
``f_a = d - u + G`` against the impedance sum ``m_a = Z1 + Z2 + c`` and the torsional one
``s_t`` against ``Z1 + Z2 + c_n`` are, with the tangential speed ``y = r w`` and
``m_t = (Z1 + Z2 + c_n) / r^2``, ``f_t = s_t / r``:

    m_a v = f_a - F_a,     m_t y = f_t - F_t,     F = mu N (v, y) / |(v, y)| while sliding

(one force of magnitude mu N against the combined slip, not two). A sliding node's slip
speed ``s = |(v, y)|`` solves ``(f_a / (m_a s + mu_c N))^2 + (f_t / (m_t s + mu_c N))^2 = 1``
(decreasing and convex in s: Newton from s = 0 converges monotonically), so it slides while
``|f| > mu_c N``. Static stick exactly as the torsional nodes (:mod:`.multi_section_kernel`):
a stuck node holds while ``|f| <= mu_s N`` and breaks away beyond it; a sliding node whose
new slip would turn back against its last one (or vanish) has passed through rest and sticks
if the static force holds it. In one dimension (no axial motion) this is the torsional
node's rule.

The torsional kernel then runs unchanged: for each node this writes the wall torque the
coupled solution gives (its Coulomb slot, mode the sign of w; or an unbreakable static slot at
rest) into the torsional parameter and state slots, so that its node solve returns that very
speed; the torsional wall slots of ``p`` are thus this step's, written every step.
"""

from __future__ import annotations

import math

from drill_twin.compiled import njit
from drill_twin.physics.models import multi_section_kernel as ms

NEWTON_STEPS = 60


@njit
def _slide(fa, ft, ma, mt, fric):
    """(v, y) sliding against the Coulomb force ``fric`` (|f| > fric)."""
    if fric == 0.0:
        return fa / ma, ft / mt
    s = 0.0
    for _ in range(NEWTON_STEPS):
        pa, pt = ma * s + fric, mt * s + fric
        h = (fa / pa) ** 2 + (ft / pt) ** 2 - 1.0
        dh = -2.0 * (fa * fa * ma / pa ** 3 + ft * ft * mt / pt ** 3)
        step = -h / dh
        s += step
        if step <= 1e-15 * s:
            break
    return fa * s / (ma * s + fric), ft * s / (mt * s + fric)


@njit
def node_solve(fa, st, inv_a, inv_t, normal, r, mu_s, mu_c, x, k):
    """(v, w) of a wall node; its stuck flag and last slip direction in ``x[k:k + 3]``."""
    ma, mt = 1.0 / inv_a, 1.0 / (inv_t * r * r)
    ft = st / r
    size = math.sqrt(fa * fa + ft * ft)
    if normal == 0.0:
        return fa * inv_a, st * inv_t
    if x[k] == 0.0 and size > mu_c * normal:          # sliding on
        v, y = _slide(fa, ft, ma, mt, mu_c * normal)
        if v * x[k + 1] + y * x[k + 2] > 0.0:
            s = math.sqrt(v * v + y * y)
            x[k + 1], x[k + 2] = v / s, y / s
            return v, y / r
    if size <= mu_s * normal:                         # at rest, or stopped and held
        x[k] = 1.0
        return 0.0, 0.0
    v, y = _slide(fa, ft, ma, mt, mu_c * normal)      # breaks away
    s = math.sqrt(v * v + y * y)
    x[k], x[k + 1], x[k + 2] = 0.0, v / s, y / s
    return v, y / r


@njit
def hand_to_torsional(p, x, n, j, s_t, w):
    """Set node ``j``'s torsional wall slots so that the kernel's node solve gives ``w``."""
    bts, btc = ms.block(ms.B_TS, n), ms.block(ms.B_TC, n)
    inv = p[ms.block(ms.B_INV, n) + j]
    if w == 0.0:
        p[bts + j] = math.inf
        p[btc + j] = 0.0
        x[ms.MODES + j] = 0.0
        return
    mode = 1.0 if w > 0.0 else -1.0
    torque = max(mode * (s_t - w / inv), 0.0)  # s - T_wall mode = w / inv
    p[btc + j] = torque
    p[bts + j] = max(torque, 1e-300)
    x[ms.MODES + j] = mode
