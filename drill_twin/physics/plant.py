"""One plant object over both models: the single step the live node and ``simulate()`` share.

:func:`plant_step` is the one compiled step; it dispatches on the model id to
:func:`~drill_twin.physics.lumped.lumped_step` or
:func:`~drill_twin.physics.distributed.distributed_step`. :class:`Plant` holds the state
vectors for one run and calls it; the compiled loops in :mod:`drill_twin.physics.simulate`
call the very same function.
"""

from __future__ import annotations

import math

import numpy as np

from drill_twin.physics import distributed as dl
from drill_twin.physics import lumped as lm
from drill_twin.physics import multi_section as ms
from drill_twin.physics import string_layout as sl
from drill_twin.physics._jit import njit

LUMPED, DISTRIBUTED, MULTI_SECTION = 0, 1, 2
MODEL_IDS = {"lumped": LUMPED, "distributed": DISTRIBUTED, "multi_section": MULTI_SECTION}
MODELS = tuple(MODEL_IDS)


class DtError(ValueError):
    """The time step is invalid or too large for the case and model."""


@njit
def plant_step(model, x, hist, p, table_torque_nm, dt_s):
    """Advance one fixed step of either model in place."""
    if model == LUMPED:
        lm.lumped_step(x, p, table_torque_nm, dt_s)
    elif model == DISTRIBUTED:
        dl.distributed_step(x, hist, p, table_torque_nm, dt_s)
    else:
        ms.multi_section_step(x, hist, p, table_torque_nm, dt_s)


@njit
def plant_steps(model, x, hist, p, table_torque_nm, dt_s, n_steps):
    """``n_steps`` of :func:`plant_step` with the table torque held, in one compiled call."""
    for _ in range(n_steps):
        plant_step(model, x, hist, p, table_torque_nm, dt_s)


@njit
def plant_outputs(model, x, hist, p):
    """(surface pipe torque, torque on bit T_ab) [N m]."""
    if model == LUMPED:
        return lm.lumped_outputs(x, p)
    if model == DISTRIBUTED:
        return dl.distributed_outputs(x, hist, p)
    return ms.multi_section_outputs(x, hist, p)


def model_id(model: str) -> int:
    if model not in MODEL_IDS:
        raise ValueError(f"model must be one of {', '.join(MODELS)}, got {model!r}")
    return MODEL_IDS[model]


def max_dt_s(case, model: str) -> float:
    """Largest time step [s] this case and model accept.

    Half the inverse of the fastest rate in the model: the lumped natural frequency, each
    inertia's damping rate including the steepest (negative) slope of the Stribeck law, and,
    for the D-L model, the wave travel time (both Heun stages must read known history); for
    the multi_section model the shortest section's travel time (every sub-line must be at
    least one step long) and the rates of its two ends.
    """
    slope = (case.static_friction_torque_nm - case.coulomb_friction_torque_nm) \
        * case.friction_decay_s_rad
    j_ms = case.drive_inertia_kg_m2
    if model_id(model) == MULTI_SECTION:
        top, bottom = case.sections[0], case.sections[-1]
        c = case.string_damping_nm_s_rad_m
        # the ends' damping shares are at most half of the end section's damping
        rates = [(case.drive_damping_nm_s_rad + top.impedance_nm_s_rad
                  + 0.5 * c * top.length_m) / j_ms,
                 (bottom.impedance_nm_s_rad + case.bha_damping_nm_s_rad
                  + 0.5 * c * bottom.length_m + slope) / case.bit_inertia_kg_m2]
        return min(0.5 / max(rates), min(s.wave_travel_time_s for s in case.sections))
    if model_id(model) == LUMPED:
        j_b, k = case.lumped_bit_inertia_kg_m2, case.pipe_stiffness_nm_rad
        rates = [math.sqrt(k * (1 / j_ms + 1 / j_b)),
                 case.pipe_damping_nm_s_rad * (1 / j_ms + 1 / j_b),
                 case.drive_damping_nm_s_rad / j_ms,
                 (case.bha_damping_nm_s_rad + slope) / j_b]
        return 0.5 / max(rates)
    xi, j_b = case.pipe_impedance_nm_s_rad, case.bha_inertia_kg_m2
    rates = [(case.drive_damping_nm_s_rad + xi) / j_ms,
             (xi + case.bha_damping_nm_s_rad + slope) / j_b]
    return min(0.5 / max(rates), case.wave_travel_time_s)


def check_dt(case, model: str, dt_s: float) -> float:
    """Return ``dt_s`` as float, or raise :class:`DtError` saying what is allowed."""
    try:
        dt = float(dt_s)
    except (TypeError, ValueError):
        raise DtError(f"dt_s must be a number of seconds, got {dt_s!r}") from None
    if not math.isfinite(dt) or dt <= 0.0:
        raise DtError(f"dt_s must be a positive number of seconds, got {dt_s!r}")
    limit = max_dt_s(case, model)
    if model_id(model) == MULTI_SECTION and dt > limit:
        short = min(case.sections, key=lambda s: s.wave_travel_time_s)
        if dt > short.wave_travel_time_s:
            raise DtError(f"dt_s={dt:g} s is too large for {case.case_name} with the "
                          f"multi_section model: section '{short.name}' ({short.length_m:g} m) "
                          f"is the shortest sub-line, its wave travel time is "
                          f"{short.wave_travel_time_s:.4g} s; dt_s must be at most "
                          f"{limit:.4g} s")
    if dt > limit:
        raise DtError(f"dt_s={dt:g} s is too large for {case.case_name} with the {model} model: "
                      f"it must be at most {limit:.4g} s (1e-3 s is a good default)")
    return dt


def parameters(case, model: str, dt_s: float) -> np.ndarray:
    if model_id(model) == LUMPED:
        return lm.lumped_parameters(case)
    if model_id(model) == MULTI_SECTION:
        return sl.pack_parameters(case, sl.string_layout(case, dt_s))
    return dl.distributed_parameters(case, dt_s)


class Plant:
    """The drill string of one run: state, wave history and parameters, stepped in place.

    ``plant.step(table_torque_nm)`` advances one ``dt_s``; the reads are SI.
    """

    def __init__(self, case, model: str = "distributed", dt_s: float = 1e-3):
        self.model = model
        self.model_id = model_id(model)
        self.dt_s = check_dt(case, model, dt_s)
        self.case = case
        self.params = parameters(case, model, self.dt_s)
        if self.model_id == LUMPED:
            self.state = lm.lumped_initial_state()
            self.history = np.zeros((2, 1))
        elif self.model_id == MULTI_SECTION:
            self.layout = sl.string_layout(case, self.dt_s)
            self.state, self.history = sl.initial_state(self.layout)
        else:
            self.state, self.history = dl.distributed_initial_state(self.params[dl.DELAY_STEPS])
        self.steps = 0

    # --- stepping ---
    def step(self, table_torque_nm: float, n_steps: int = 1) -> None:
        """Advance ``n_steps`` steps with the rotary-table torque held [N m]."""
        plant_steps(self.model_id, self.state, self.history, self.params,
                    float(table_torque_nm), self.dt_s, int(n_steps))
        self.steps += n_steps

    def load_kernels(self) -> None:
        """Load (or compile) the compiled step and outputs now, on scratch copies of the
        state: their first call costs ~0.3 s, which a live node should not pay mid-run."""
        plant_steps(self.model_id, self.state.copy(), self.history.copy(), self.params, 0.0,
                    self.dt_s, 1)
        plant_outputs(self.model_id, self.state, self.history, self.params)

    # --- reads (SI) ---
    @property
    def time_s(self) -> float:
        return self.steps * self.dt_s

    def _index(self, name):
        mod = (lm, dl, ms)[self.model_id]
        return getattr(mod, name)

    @property
    def table_speed_rad_s(self) -> float:
        return float(self.state[self._index("W_RT")])

    @property
    def bit_speed_rad_s(self) -> float:
        return float(self.state[self._index("W_B")])

    @property
    def table_angle_rad(self) -> float:
        return float(self.state[self._index("TH_RT")])

    @property
    def bit_angle_rad(self) -> float:
        return float(self.state[self._index("TH_B")])

    @property
    def bit_stuck(self) -> bool:
        return bool(self.state[self._index("STUCK")])

    def torques_nm(self) -> tuple[float, float]:
        """(surface pipe torque, torque on bit T_ab) [N m]."""
        surface, bit = plant_outputs(self.model_id, self.state, self.history, self.params)
        return float(surface), float(bit)

    # --- live parameter change ---
    def set_case(self, case) -> None:
        """Swap in new case constants (say a new WOB) and keep the motion going.

        Both models keep the pipe torque, so a change of stiffness does not kick the string:
        the lumped model keeps its speeds and rescales its twist to hold K_dp * twist; the D-L
        model keeps the torque and speed profiles along the pipe, re-sampled to the new wave
        travel time and re-split into waves with the new impedance.
        """
        check_dt(case, self.model, self.dt_s)
        if self.model_id == MULTI_SECTION:
            from drill_twin.physics.string_remap import remap_string

            layout = sl.string_layout(case, self.dt_s)
            self.state, self.history = remap_string(self.case, self.layout, self.state,
                                                    self.history, case, layout)
            self.params, self.layout, self.case = sl.pack_parameters(case, layout), layout, case
            return
        new = parameters(case, self.model, self.dt_s)
        if self.model_id == LUMPED:
            self.state[lm.TWIST] *= self.params[lm.K_DP] / new[lm.K_DP]
        else:
            self.history, self.state[dl.HEAD] = _remap_waves(
                self.history, int(self.state[dl.HEAD]), self.params, new)
        self.params = new
        self.case = case


def _remap_waves(hist, head, old, new):
    """Wave history for new (xi, delay) that carries the same T(s), w(s) along the pipe."""
    a_old, a_new = old[dl.DELAY_STEPS], new[dl.DELAY_STEPS]
    if a_old == a_new and old[dl.XI] == new[dl.XI]:
        return hist, head
    m = hist.shape[1]
    ages = np.arange(m)
    ordered = hist[:, (head - ages) % m]           # column j = sample of age j

    def at(row, age):
        return np.interp(age, ages, ordered[row])

    n_new = dl.history_length(a_new)
    # down-wave of age j sits at s = j/A, up-wave of age j at 1 - j/A. The oldest sample is
    # just past the far end (s > 1); it only partners the interpolation at age A, so take
    # it from the old waves that already passed there rather than clamping it to s = 1,
    # which would make the arriving wave jump by O(dt) times its slope.
    s_down = np.arange(n_new) / a_new
    ordered_new = np.empty((2, n_new))
    for row, s in ((dl.DOWN, s_down), (dl.UP, 1.0 - s_down)):  # up-wave of age j at 1 - j/A
        down = at(dl.DOWN, s * a_old)
        up = at(dl.UP, (1.0 - s) * a_old)
        torque, speed = 0.5 * (down + up), 0.5 * (down - up) / old[dl.XI]
        sign = 1.0 if row == dl.DOWN else -1.0
        ordered_new[row] = torque + sign * new[dl.XI] * speed
    buf = np.empty_like(ordered_new)
    buf[:, (-np.arange(n_new)) % n_new] = ordered_new   # head 0 holds age 0
    return buf, 0
