"""Control laws: each reduces to its formula, limits and anti-windup hold, defaults follow the case."""

import math

import numpy as np
import pytest
from scipy.linalg import eigh

from drill_twin.case import load_case
from drill_twin.control import LAWS, make_controller
from drill_twin.control.tuning import first_torsional_frequency_rad_s

CASE = load_case("case2")
RPM = 2 * math.pi / 60
N = CASE.gear_ratio
MAX = CASE.max_motor_torque_nm


def test_open_loop_is_table_torque_over_gear_ratio():
    ctl = make_controller("open_loop", CASE, table_torque_nm=9000.0)
    assert ctl.update(3.0, 5000.0, 0.01) == pytest.approx(9000.0 / 7.2, rel=1e-15)
    assert make_controller("open_loop", CASE, table_torque_nm=-30000.0).update(0, 0, 0.01) == -MAX


def test_open_loop_default_torque_holds_the_setpoint_in_smooth_rotation():
    w = 100 * RPM
    # (C_ms + C_eb) w + R_b W_ob (mu_cb + (mu_sb - mu_cb) exp(-gamma w)), by hand from case 2
    expected = (425.0 + 50.0) * w + 0.155575 * 80000.0 * (0.5 + 0.3 * math.exp(-0.9 * w))
    ctl = make_controller("open_loop", CASE, setpoint_rpm=100.0)
    assert ctl.gains()["table_torque_nm"] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("law", ["pi", "soft_torque"])
def test_pi_laws_reduce_to_kp_e_plus_ki_integral(law):
    kp, ki, dt = 1000.0, 500.0, 0.01
    ctl = make_controller(law, CASE, setpoint_rpm=10.0, kp_nm_s_rad=kp, ki_nm_rad=ki)
    w_set = 10 * RPM
    e1, e2 = w_set - 0.2, w_set - 0.5
    assert ctl.update(0.2, 1234.0, dt) == pytest.approx((kp * e1 + ki * e1 * dt) / N, rel=1e-14)
    assert ctl.update(0.5, -99.0, dt) == pytest.approx((kp * e2 + ki * (e1 + e2) * dt) / N,
                                                      rel=1e-14)


def test_ztorque_subtracts_high_passed_surface_torque_over_xi():
    kp, ki, xi, tf, dt = 800.0, 300.0, 250.0, 2.0, 0.01
    ctl = make_controller("ztorque", CASE, setpoint_rpm=20.0, kp_nm_s_rad=kp, ki_nm_rad=ki,
                          impedance_nm_s_rad=xi, torque_filter_s=tf)
    w_set = 20 * RPM
    # first sample: the low-pass starts at the measured torque, so no correction
    e1 = w_set - 1.0
    assert ctl.update(1.0, 6000.0, dt) == pytest.approx((kp * e1 + ki * e1 * dt) / N, rel=1e-14)
    lp = 6000.0 + dt / (tf + dt) * (7000.0 - 6000.0)
    e2 = w_set - 1.1 - (7000.0 - lp) / xi
    assert ctl.update(1.1, 7000.0, dt) == pytest.approx((kp * e2 + ki * (e1 + e2) * dt) / N,
                                                       rel=1e-13)


def test_ztorque_ignores_a_constant_surface_torque_in_the_long_run():
    ctl = make_controller("ztorque", CASE, setpoint_rpm=50.0, ki_nm_rad=0.0)
    ref = make_controller("pi", CASE, setpoint_rpm=50.0, ki_nm_rad=0.0)
    ctl.update(0.0, 0.0, 0.01)
    for _ in range(20000):      # 200 s, ~35 filter time constants
        out = ctl.update(5.0, 8000.0, 0.01)
    assert out == pytest.approx(ref.update(5.0, 8000.0, 0.01), rel=1e-6)


@pytest.mark.parametrize("law", ["pi", "soft_torque", "ztorque"])
def test_anti_windup_leaves_saturation_as_soon_as_the_error_reverses(law):
    ctl = make_controller(law, CASE, setpoint_rpm=100.0)
    out = [ctl.update(0.0, 0.0, 0.01) for _ in range(2000)]    # 20 s far below the set-point
    first = out.index(MAX)
    assert all(v == MAX for v in out[first:])
    integral_at_saturation = make_controller(law, CASE, setpoint_rpm=100.0)
    for _ in range(first + 1):
        integral_at_saturation.update(0.0, 0.0, 0.01)
    # the integral froze once the output saturated (it stays within one step's increment)
    assert ctl.state[0] <= integral_at_saturation.state[0]
    assert first < 1000          # so at least 10 s were spent saturated
    # one step just above the set-point: a wound-up integrator would still be saturated
    assert ctl.update(100 * RPM + 0.5, 0.0, 0.01) < MAX


@pytest.mark.parametrize("law", sorted(LAWS))
def test_output_never_exceeds_the_motor_limit(law):
    rng = np.random.default_rng(7)
    ctl = make_controller(law, CASE, setpoint_rpm=60.0,
                          **({"table_torque_nm": 1e5} if law == "open_loop" else {}))
    out = [ctl.update(w, t, 0.01) for w, t in zip(rng.normal(0, 30, 5000),
                                                     rng.normal(0, 3e4, 5000))]
    assert max(abs(v) for v in out) <= MAX
    assert max(abs(v) for v in out) == MAX      # the inputs were large enough to reach it


def test_max_motor_torque_override_is_the_limit():
    ctl = make_controller("pi", CASE, setpoint_rpm=100.0, max_motor_torque_nm=100.0)
    assert ctl.update(0.0, 0.0, 0.01) == 100.0


def test_first_torsional_frequency_matches_a_segmented_string_with_a_held_top():
    """Independent check: eigenvalues of a 400-segment lumped chain, top fixed, BHA at the end."""
    n = 400
    k_seg = CASE.pipe_stiffness_nm_rad * n
    j_seg = CASE.pipe_inertia_kg_m2 / n
    masses = np.full(n, j_seg)
    masses[-1] = j_seg / 2 + CASE.bha_inertia_kg_m2
    stiff = np.zeros((n, n))
    for i in range(n):          # node i+1 of the chain; node 0 (the table) is held
        stiff[i, i] = 2 * k_seg if i < n - 1 else k_seg
        if i < n - 1:
            stiff[i, i + 1] = stiff[i + 1, i] = -k_seg
    w2 = eigh(stiff, np.diag(masses), eigvals_only=True, subset_by_index=[0, 0])[0]
    assert first_torsional_frequency_rad_s(CASE) == pytest.approx(math.sqrt(w2), rel=1e-4)


def test_soft_torque_defaults_follow_impedance_and_first_mode():
    ctl = make_controller("soft_torque", CASE)
    w0 = first_torsional_frequency_rad_s(CASE)
    assert ctl.gains()["kp_nm_s_rad"] == CASE.pipe_impedance_nm_s_rad
    assert ctl.gains()["ki_nm_rad"] == pytest.approx(CASE.drive_inertia_kg_m2 * w0 ** 2)
    deep = load_case("case3")        # the vector is derived from the case it is given
    g = ctl.gains_vector(deep)
    assert g[1] == pytest.approx(deep.drive_inertia_kg_m2
                                 * first_torsional_frequency_rad_s(deep) ** 2)


def test_pi_defaults_are_stiff():
    g = make_controller("pi", CASE).gains()
    assert g["kp_nm_s_rad"] == pytest.approx(10 * CASE.pipe_impedance_nm_s_rad)
    assert g["ki_nm_rad"] == pytest.approx(g["kp_nm_s_rad"] / 1.0)


def test_setpoint_is_settable_live():
    ctl = make_controller("pi", CASE, setpoint_rpm=0.0, kp_nm_s_rad=100.0, ki_nm_rad=0.0)
    assert ctl.update(0.0, 0.0, 0.01) == 0.0
    ctl.setpoint_rad_s = 2.0
    assert ctl.update(0.0, 0.0, 0.01) == pytest.approx(200.0 / N)
    assert ctl.describe()["setpoint_rpm"] == pytest.approx(2.0 / RPM)


@pytest.mark.parametrize("bad, match", [
    (dict(law="bang_bang"), "unknown controller"),
    (dict(law="pi", kp=1.0), "has no gain 'kp'"),
    (dict(law="pi", kp_nm_s_rad=float("nan")), "finite"),
    (dict(law="ztorque", torque_filter_s=0.0), "> 0"),
    (dict(law="pi", table_torque_nm=9000.0), "open_loop only"),
])
def test_bad_controller_arguments_are_named(bad, match):
    law = bad.pop("law")
    with pytest.raises(ValueError, match=match):
        make_controller(law, CASE, **bad)


# --- the gain-vector cache and the kernel's layouts ----------------------------------------

def _limited_command(law):
    """The first command of a law far below its set-point: the case's motor limit."""
    return law.update(0.0, 0.0, 0.01)


def test_gains_follow_a_new_case_that_reuses_a_freed_cases_id(monkeypatch):
    """A case built after another was freed may get its id; the vector must not go stale.

    CPython hands a freed object's address to the next object of its size, so two live case
    changes between updates (A -> B frees A, then C lands at A's address) used to give C the
    vector cached for A. Real reuse depends on the allocator's state, so ``id`` is patched
    to make it certain here."""
    import drill_twin.control.laws as laws

    monkeypatch.setattr(laws, "id", lambda obj: 4242, raising=False)
    law = make_controller("pi", CASE, setpoint_rpm=50.0)
    law.case = CASE.with_changes(max_motor_torque_nm=100.0)
    assert _limited_command(law) == 100.0
    law.case = CASE.with_changes(max_motor_torque_nm=200.0)
    assert _limited_command(law) == 200.0


def test_an_equal_case_keeps_the_cached_vector():
    law = make_controller("pi", CASE, setpoint_rpm=50.0)
    first = law._vector()
    law.case = CASE.with_changes()                       # a new object, equal by value
    assert law.case is not CASE and law._vector() is first


def test_every_gain_slot_is_set():
    """No spare slot in the kernel's gain vector: each one is written for some law."""
    from drill_twin.control import kernel

    written = set()
    for name in LAWS:
        law = make_controller(name, CASE, setpoint_rpm=40.0)
        g = law.gains_vector()
        written |= {i for i in range(kernel.N_GAINS) if g[i] != 0.0}
    assert written == set(range(kernel.N_GAINS))


def test_every_controller_state_slot_is_used():
    """No spare slot in the controller state: each one changes for some law."""
    from drill_twin.control import kernel

    used = set()
    for name in LAWS:
        law = make_controller(name, CASE, setpoint_rpm=40.0)
        for k in range(50):
            law.update(0.1 * k, 1000.0 + 50.0 * k, 0.01)
        used |= {i for i in range(kernel.N_CSTATE) if law.state[i] != 0.0}
    assert used == set(range(kernel.N_CSTATE))


def test_every_public_member_of_a_law_is_documented():
    """The law API is what the module doc lists (a member nobody documents is dead code)."""
    import drill_twin.control.laws as laws

    law = make_controller("ztorque", CASE, setpoint_rpm=40.0)
    public = {n for n in dir(law) if not n.startswith("_")}
    undocumented = sorted(n for n in public if f"``.{n}" not in laws.__doc__)
    assert not undocumented, f"ControlLaw members missing from the laws module doc: {undocumented}"
