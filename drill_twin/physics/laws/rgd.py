"""The Richard-Germay-Detournay bit-rock law: cutting plus frictional contact.

For a bit of radius ``a`` cutting a depth ``d`` per revolution (all blades together) and
pressing its wear flats (total length ``l``) on the rock with the contact force ``W_f``:

    W = a zeta eps d + W_f                    W_f = a sigma l while the bit moves down
    T = a^2 eps d / 2 + a mu gamma W_f / 2    (T = a^2 eps d / 2 + a^2 mu gamma sigma l / 2)

with ``gamma`` in this convention (gamma = 2 is the gamma = 1 of codes that write the contact
torque gamma mu a W_f). Both parts are rate independent: at zero bit speed the torque is
set-valued, within ``[-T_f, T_c + T_f]`` (no cutting backwards). The depth of cut from one
blade passage, the axial contact and bit bounce are the axial model's (docs/model.md,
Bit-rock law rgd).

The law reads the depth of cut and the contact force from its two state slots in the model's
state vector (``D, WF``), which an axial model writes each step from the bit's axial and
angular history. In a model without axial state (its layout has no ``bit_depth_m``) the
weight on bit is the case's ``weight_on_bit_n``, shared as the law says: the contact takes
up to ``a sigma l``, the cutting the rest, so the torque is the constant
``a (W - W_f) / (2 zeta) + a mu gamma W_f / 2``.

The law's block in a model's parameter vector: ``A, EPS, ZETA, SIGMA_L, MU_GAMMA, AXIAL,
D_FIXED, WF_FIXED``.
"""

from __future__ import annotations

import numpy as np

from drill_twin.case.key import option
from drill_twin.compiled import njit

NAME = "rgd"
# The law's own case keys, all optional (so every other case file loads unchanged). The
# ranges: the rock and bit values of Richard, Germay & Detournay (J. Sound Vib. 2007),
# Detournay & Defourny (Int. J. Rock Mech. 1992: eps 10-300 MPa for sandstones to granites,
# zeta 0.5-0.8) and Aarsnes & van de Wouw (J. Sound Vib. 2019). It also reads the schema's
# bit_radius_m and weight_on_bit_n.
CASE_KEYS = (
    option("rgd_intrinsic_specific_energy_pa", "Pa", "eps, the rock's intrinsic specific "
           "energy (default 60 MPa)", 1.0e6, 1.0e9,
           "10-300 MPa for sandstones to granites (Detournay & Defourny 1992)", 6.0e7),
    option("rgd_force_ratio", "-", "zeta, ratio of the cutting forces' axial to tangential "
           "part (default 0.6)", 0.1, 2.0, "0.5-0.8 measured (Detournay & Defourny 1992)", 0.6),
    option("rgd_contact_strength_pa", "Pa", "sigma, the contact stress under the wear flats "
           "(default 60 MPa)", 0.0, 1.0e9, "of the order of eps (Richard et al. 2007)", 6.0e7),
    option("rgd_wear_flat_length_m", "m", "l, total length of the cutters' wear flats "
           "(default 11 mm)", 0.0, 0.1, "a sharp bit 0, a worn PDC bit ~1-20 mm", 0.011),
    option("rgd_contact_friction_coefficient", "-", "mu, friction coefficient of the wear-flat "
           "contact (default 0.6)", 0.0, 2.0, "rock-steel friction is ~0.4-0.9", 0.6),
    option("rgd_bit_constant", "-", "gamma, the bit's geometry constant in the contact torque "
           "a^2 mu gamma sigma l / 2 (default 2: gamma = 1 in codes writing gamma mu a W_f)",
           0.0, 10.0, "of order 1-2 for drag bits (Richard et al. 2007)", 2.0),
    option("bit_blade_count", "-", "N, blades (cutter rows) of the bit: the depth of cut comes "
           "from one blade passage, 2 pi / N (default 4.0; a whole number)", 1.0, 20.0,
           "drag bits have 1 to ~12 blades", 4.0),
)
LIVE_KEYS = ("weight_on_bit_n",)    # those a running simulation may change
N_STATE = 2                         # the depth of cut per revolution [m], the contact force [N]
D, WF = 0, 1                        # offsets of those within the law's state
A, EPS, ZETA, SIGMA_L, MU_GAMMA, AXIAL, D_FIXED, WF_FIXED = range(2, 10)
N_PARAMS = 8


def contact_limit_n(case) -> float:
    """a sigma l: the contact force of the wear flats while the bit moves down [N]."""
    return case.bit_radius_m * case.rgd_contact_strength_pa * case.rgd_wear_flat_length_m


def fixed_wob_split(case) -> tuple[float, float]:
    """(depth of cut per revolution [m], contact force [N]) that carry ``weight_on_bit_n``
    when the weight on bit is given (no axial state): the contact first, up to a sigma l."""
    w = case.weight_on_bit_n
    wf = min(w, contact_limit_n(case))
    cutting_n_m = case.bit_radius_m * case.rgd_force_ratio * case.rgd_intrinsic_specific_energy_pa
    d = (w - wf) / cutting_n_m
    return d, wf


def parameters(case, layout) -> np.ndarray:
    """The law's parameters; ``AXIAL`` is 1 when the model keeps the bit's axial state.
    A case with ``axial_dynamics`` on in a model without that state is a CaseError (the
    weight on bit would silently be the fixed ``weight_on_bit_n``)."""
    axial = layout is not None and layout.bit_depth_m >= 0
    if getattr(case, "axial_dynamics", 0.0) != 0.0 and not axial and layout is not None:
        from drill_twin.case.errors import CaseError

        raise CaseError(f"{case.case_name}: axial_dynamics 1.0 needs a model with the bit's "
                        "axial motion (--model lumped_axial), or axial_dynamics 0.0 for the "
                        "weight on bit weight_on_bit_n")
    d, wf = fixed_wob_split(case)
    return np.array([case.bit_radius_m, case.rgd_intrinsic_specific_energy_pa,
                     case.rgd_force_ratio, contact_limit_n(case),
                     case.rgd_contact_friction_coefficient * case.rgd_bit_constant,
                     1.0 if axial else 0.0, d, wf], dtype=np.float64)


def weight_on_bit_n(case, depth_of_cut_m: float, contact_n: float) -> float:
    """W = a zeta eps d + W_f."""
    return case.bit_radius_m * case.rgd_force_ratio * case.rgd_intrinsic_specific_energy_pa \
        * depth_of_cut_m + contact_n


def torque_on_bit_nm(case, depth_of_cut_m: float, contact_n: float) -> float:
    """T = a^2 eps d / 2 + a mu gamma W_f / 2 (bit turning forwards)."""
    a = case.bit_radius_m
    return 0.5 * a * a * case.rgd_intrinsic_specific_energy_pa * depth_of_cut_m \
        + 0.5 * a * case.rgd_contact_friction_coefficient * case.rgd_bit_constant * contact_n


def steepest_slope_nm_s_rad(case) -> float:
    """Rate independent: the torque does not fall with speed."""
    return 0.0


def steady_torque_nm(case, speed_rad_s: float) -> float:
    """The torque turning forwards at the case's weight on bit (no axial state)."""
    d, wf = fixed_wob_split(case)
    return torque_on_bit_nm(case, d, wf)


# --- the compiled law ---
@njit
def _parts(p, o, x):
    """(cutting torque, contact torque) [N m] for the current depth of cut and contact."""
    if p[o + AXIAL] != 0.0:
        s = int(p[o + 1])
        d, wf = x[s + D], x[s + WF]
    else:
        d, wf = p[o + D_FIXED], p[o + WF_FIXED]
    a = p[o + A]
    return 0.5 * a * a * p[o + EPS] * max(d, 0.0), 0.5 * a * p[o + MU_GAMMA] * wf


@njit
def torque(p, o, x, speed_rad_s):
    """Magnitude of the rock's torque on a bit turning at ``speed_rad_s``: cutting and
    contact forwards, contact only backwards."""
    cut, contact = _parts(p, o, x)
    if speed_rad_s < 0.0:
        return contact
    return cut + contact


@njit
def _holds(p, o, x, applied_nm, held_nm):
    cut, contact = _parts(p, o, x)
    return -(contact + held_nm) <= applied_nm <= cut + contact + held_nm


@njit
def slip_direction(p, o, x, stuck, speed_rad_s, applied_nm, held_nm):
    """0 stuck while the torque on the bit at rest is within [-T_f, T_c + T_f] (plus the
    model's ``held_nm``), else the direction of that torque; a moving bit: its direction."""
    if stuck or speed_rad_s == 0.0:
        if _holds(p, o, x, applied_nm, held_nm):
            return 0.0
        return 1.0 if applied_nm > 0.0 else -1.0
    return 1.0 if speed_rad_s > 0.0 else -1.0


@njit
def sticks(p, o, x, direction, new_speed_rad_s, applied_at_rest_nm, held_nm):
    """True if a bit turning in ``direction`` reached zero speed and the rock holds it."""
    if direction == 0.0 or new_speed_rad_s * direction > 0.0:
        return False
    return _holds(p, o, x, applied_at_rest_nm, held_nm)


@njit
def advance(p, o, x, speed_rad_s, dt_s):
    """The state (depth of cut, contact force) is the axial model's to write."""
    return None
