"""One plant object over both models: the single step the live node and ``simulate()`` share.

:func:`plant_step` is the one compiled step; it dispatches on the model id to
:func:`~drill_twin.physics.lumped.lumped_step` or
:func:`~drill_twin.physics.distributed.distributed_step`. :class:`Plant` holds the state
vectors for one run and calls it; the compiled loops in :mod:`drill_twin.physics.simulate`
call the very same function.
"""

from __future__ import annotations

import copy
import math
from typing import NamedTuple

import numpy as np

from drill_twin.compiled import njit
from drill_twin.physics import distributed as dl
from drill_twin.physics import lumped as lm
from drill_twin.physics import multi_section as ms
from drill_twin.physics import string_layout as sl
from drill_twin.physics.budget import MemoryNeed, check_memory, check_run_memory, run_memory
from drill_twin.physics.drive import TABLE_TORQUE, drive_code
from drill_twin.physics.layout import StateLayout
from drill_twin.physics.remap import remap_waves

LUMPED, DISTRIBUTED, MULTI_SECTION = 0, 1, 2
MODEL_IDS = {"distributed": DISTRIBUTED, "lumped": LUMPED, "multi_section": MULTI_SECTION}
MODELS = tuple(MODEL_IDS)          # the one list of model names (CLI choices, node parameter)
DEFAULT_DT_S = 1e-3                # the default physics step [s] of every run
LAYOUTS: dict[int, StateLayout] = {LUMPED: lm.LAYOUT, DISTRIBUTED: dl.LAYOUT,
                                    MULTI_SECTION: ms.LAYOUT}


class DtError(ValueError):
    """The time step is invalid or too large for the case and model."""


@njit
def plant_step(model, x, hist, p, drive_input, dt_s):
    """Advance one fixed step of either model in place.

    ``drive_input`` is what the top boundary takes (:mod:`~drill_twin.physics.drive`, its
    mode is in ``p``): the table torque T_rt [N m], or the table speed at the end of the step
    [rad/s] when the table speed is prescribed.
    """
    if model == LUMPED:
        lm.lumped_step(x, p, drive_input, dt_s)
    elif model == DISTRIBUTED:
        dl.distributed_step(x, hist, p, drive_input, dt_s)
    else:
        ms.multi_section_step(x, hist, p, drive_input, dt_s)


@njit
def plant_steps(model, x, hist, p, drive_input, dt_s, n_steps):
    """``n_steps`` of :func:`plant_step` with the drive input held, in one compiled call."""
    for _ in range(n_steps):
        plant_step(model, x, hist, p, drive_input, dt_s)


@njit
def plant_outputs(model, x, hist, p):
    """(surface pipe torque, torque on bit T_ab) [N m]."""
    if model == LUMPED:
        return lm.lumped_outputs(x, p)
    if model == DISTRIBUTED:
        return dl.distributed_outputs(x, hist, p)
    return ms.multi_section_outputs(x, hist, p)


def history_bytes(case, model: str, dt_s: float) -> float:
    """Bytes of ``model``'s wave history for ``case`` at ``dt_s``: the hook through which each
    model tells the memory budget (:mod:`drill_twin.physics.budget`) what it will allocate.
    A new model adds its own ``history_bytes(case, dt_s)`` to :data:`HISTORY_BYTES`."""
    return HISTORY_BYTES[model_id(model)](case, dt_s)


HISTORY_BYTES = {LUMPED: lm.history_bytes, DISTRIBUTED: dl.history_bytes,
                 MULTI_SECTION: sl.history_bytes}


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
        return sl.max_dt_s(case, slope)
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
                      f"it must be at most {_below(limit, dt)} s ({DEFAULT_DT_S:g} s is a good "
                      f"default)")
    return dt


def _below(limit: float, dt: float) -> str:
    """``limit`` with as few digits as show it below ``dt`` (never "dt 0.001 s is too large:
    at most 0.001 s" for a limit of 0.00099998 s)."""
    for digits in range(4, 18):
        text = f"{limit:.{digits}g}"
        if float(text) < dt:
            return text
    return repr(limit)


def parameters(case, model: str, dt_s: float, drive: str = "table_torque") -> np.ndarray:
    code = drive_code(drive)
    if model_id(model) == LUMPED:
        return lm.lumped_parameters(case, code)
    if model_id(model) == MULTI_SECTION:
        return sl.pack_parameters(case, sl.string_layout(case, dt_s), code)
    return dl.distributed_parameters(case, dt_s, code)


class KernelArgs(NamedTuple):
    """The leading arguments of every compiled plant function (:func:`plant_step`,
    :func:`plant_steps`, :func:`plant_outputs`): the live arrays of a :class:`Plant`."""

    model_id: int
    state: np.ndarray
    history: np.ndarray
    params: np.ndarray


class Plant:
    """The drill string of one run: state, wave history and parameters, stepped in place.

    ``plant.step(table_torque_nm)`` advances one ``dt_s``; the reads are SI. A compiled loop
    of its own (``simulate()``) steps ``plant.kernel_args()`` in place and reports the steps
    it ran with ``plant.count_steps(n)``; ``plant.layout`` says where the state vector keeps
    the speeds, angles and stuck flag. ``drive="table_speed"`` prescribes the table speed
    instead (a field replay): ``plant.step_table_speed(w_rt)`` then advances one step to
    that table speed.
    """

    def __init__(self, case, model: str = "distributed", dt_s: float = DEFAULT_DT_S,
                 drive: str = "table_torque"):
        self.model = model
        self.model_id = model_id(model)
        self.dt_s = check_dt(case, model, dt_s)
        check_run_memory(case, model, self.dt_s, what=f"the {model} model of {case.case_name}",
                         advice="use a larger dt_s")
        self.case = case
        self.layout: StateLayout = LAYOUTS[self.model_id]
        self.drive = drive
        self.params = parameters(case, model, self.dt_s, drive)
        if self.model_id == LUMPED:
            self.state = lm.lumped_initial_state()
            self.history = np.zeros((2, 1))
        elif self.model_id == MULTI_SECTION:
            self.string_layout = sl.string_layout(case, self.dt_s)
            self.state, self.history = sl.initial_state(self.string_layout)
        else:
            self.state, self.history = dl.distributed_initial_state(self.params[dl.DELAY_STEPS])
        self._steps = 0

    # --- stepping ---
    def step(self, table_torque_nm: float, n_steps: int = 1) -> None:
        """Advance ``n_steps`` steps with the rotary-table torque held [N m]."""
        if self.params[-1] != TABLE_TORQUE:      # the drive mode: last slot (drive.py)
            raise ValueError("this plant's table speed is prescribed: use step_table_speed()")
        plant_steps(self.model_id, self.state, self.history, self.params,
                    float(table_torque_nm), self.dt_s, int(n_steps))
        self._steps += n_steps

    def kernel_args(self) -> KernelArgs:
        """(model id, state, history, params) for the compiled plant functions.

        The arrays are the plant's own (not copies), so a compiled loop advances this plant;
        it must then call :meth:`count_steps`. Valid until :meth:`set_case`, which may swap
        the history and parameters: take them again after a case change.
        """
        return KernelArgs(self.model_id, self.state, self.history, self.params)

    def count_steps(self, n_steps: int) -> None:
        """Account for ``n_steps`` steps a compiled loop ran on :meth:`kernel_args`."""
        n = int(n_steps)
        if n < 0 or n != n_steps:
            raise ValueError(f"n_steps must be a whole number >= 0, got {n_steps!r}")
        self._steps += n

    def step_table_speed(self, table_speed_rad_s: float, n_steps: int = 1) -> None:
        """Advance ``n_steps`` steps, each ending at the table speed ``table_speed_rad_s``
        [rad/s] (a plant made with ``drive="table_speed"``)."""
        if self.params[-1] == TABLE_TORQUE:
            raise ValueError("this plant is driven by the table torque: use step()")
        plant_steps(self.model_id, self.state, self.history, self.params,
                    float(table_speed_rad_s), self.dt_s, int(n_steps))
        self._steps += n_steps

    def load_kernels(self) -> None:
        """Load (or compile) the compiled step and outputs now, on scratch copies of the
        state: their first call costs ~0.3 s, which a live node should not pay mid-run."""
        plant_steps(self.model_id, self.state.copy(), self.history.copy(), self.params, 0.0,
                    self.dt_s, 1)
        plant_outputs(self.model_id, self.state, self.history, self.params)

    def copy(self) -> "Plant":
        """An independent plant in the same state, at the same step (say to run ahead)."""
        twin = copy.copy(self)
        twin.state, twin.history = self.state.copy(), self.history.copy()
        twin.params = self.params.copy()
        return twin

    # --- reads (SI) ---
    @property
    def steps(self) -> int:
        """Steps done since t = 0."""
        return self._steps

    @property
    def time_s(self) -> float:
        return self._steps * self.dt_s

    @property
    def table_speed_rad_s(self) -> float:
        return float(self.state[self.layout.table_speed_rad_s])

    @property
    def bit_speed_rad_s(self) -> float:
        return float(self.state[self.layout.bit_speed_rad_s])

    @property
    def table_angle_rad(self) -> float:
        return float(self.state[self.layout.table_angle_rad])

    @property
    def bit_angle_rad(self) -> float:
        return float(self.state[self.layout.bit_angle_rad])

    @property
    def bit_stuck(self) -> bool:
        return bool(self.state[self.layout.bit_stuck])

    def torques_nm(self) -> tuple[float, float]:
        """(surface pipe torque, torque on bit T_ab) [N m]."""
        surface, bit = plant_outputs(self.model_id, self.state, self.history, self.params)
        return float(surface), float(bit)

    # --- live parameter change ---
    def check_case(self, case) -> None:
        """Raise DtError or MemoryBudgetError (both ValueErrors) if :meth:`set_case` would
        refuse ``case``: for a parameter callback to reject a change before applying it."""
        check_dt(case, self.model, self.dt_s)
        need = run_memory(case, self.model, self.dt_s,
                          what=f"the live change to {case.case_name}")
        check_memory(MemoryNeed(need.what, need.parts + (
            ("the current history, held during the swap", float(self.history.nbytes)),)),
            advice="use a larger dt_s or a shorter pipe")

    def set_case(self, case) -> None:
        """Swap in new case constants (say a new WOB) and keep the motion going.

        The models keep the pipe torque, so a change of stiffness does not kick the string:
        the lumped model keeps its speeds and rescales its twist to hold K_dp * twist; the D-L
        model keeps the torque and speed profiles along the pipe, re-sampled to the new wave
        travel time and re-split into waves with the new impedance; the multi_section model
        keeps every wave and node mode when its sub-lines stay (WOB, damping, wall friction),
        and otherwise (drilling ahead, new sections) the torque and speed profiles along the
        string (:mod:`drill_twin.physics.string_remap`).
        """
        self.check_case(case)
        if self.model_id == MULTI_SECTION:
            self._set_string(case)
            return
        new = parameters(case, self.model, self.dt_s, self.drive)
        if self.model_id == LUMPED:
            self.state[lm.TWIST] *= self.params[lm.K_DP] / new[lm.K_DP]
        else:
            self.history, self.state[dl.HEAD] = _remap_waves(
                self.history, int(self.state[dl.HEAD]), self.params, new)
        self.params = new
        self.case = case


    def _set_string(self, case) -> None:
        from drill_twin.physics.string_remap import remap_string

        lines = sl.string_layout(case, self.dt_s)
        self.state, self.history = remap_string(self.case, self.string_layout, self.state,
                                                self.history, case, lines)
        self.params = sl.pack_parameters(case, lines, drive_code(self.drive))
        self.string_layout, self.case = lines, case


def _remap_waves(hist, head, old, new):
    """Wave history for new (xi, delay) that carries the same T(s), w(s) along the pipe
    (compiled: :func:`drill_twin.physics.remap.remap_waves`)."""
    return remap_waves(hist, head, old[dl.DELAY_STEPS], old[dl.XI], new[dl.DELAY_STEPS],
                       new[dl.XI])
