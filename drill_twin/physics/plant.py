"""One plant object over every model: the single step the live node and ``simulate()`` share.

:func:`~drill_twin.physics.dispatch.plant_step` is the one compiled step; it dispatches on the
model id to the model's own compiled step (:mod:`drill_twin.physics.models`). :class:`Plant`
holds the state vectors for one run and calls it; the compiled loops in
:mod:`drill_twin.physics.loop` call the very same function. Nothing here knows a model by
name: each model answers through its contract (:mod:`drill_twin.physics.models.contract`).
"""

from __future__ import annotations

import copy
import math
from typing import NamedTuple

import numpy as np

from drill_twin.case import CaseError
import drill_twin.physics.dispatch as dispatch
from drill_twin.physics.budget import MemoryNeed, check_memory, check_run_memory, run_memory
from drill_twin.physics.drive import TABLE_TORQUE, drive_code
from drill_twin.physics.laws import law_of
from drill_twin.physics.models import model_id, model_named, model_names
from drill_twin.physics.models.contract import AXIAL_OUTPUTS, IU_HOIST, IU_TOP, StateLayout

DEFAULT_DT_S = 1e-3                # the default physics step [s] of every run
MODELS = model_names()             # the model names (CLI choices, node parameter, scenarios)

__all__ = ["DEFAULT_DT_S", "DtError", "KernelArgs", "MODELS", "Plant", "check_dt",
           "has_axial_dynamics", "max_dt_s", "model_names", "parameters"]


class DtError(ValueError):
    """The time step is invalid or too large for the case and model."""


def max_dt_s(case, model: str) -> float:
    """Largest time step [s] this case and model accept (the model's own limit: half the
    inverse of its fastest rate, the bit's with the bit-rock law's steepest negative slope,
    and for the wave models the travel time of the shortest line)."""
    return model_named(model).max_dt_s(case)


def check_dt(case, model: str, dt_s: float) -> float:
    """Return ``dt_s`` as float, or raise :class:`DtError` saying what is allowed."""
    try:
        dt = float(dt_s)
    except (TypeError, ValueError):
        raise DtError(f"dt_s must be a number of seconds, got {dt_s!r}") from None
    if not math.isfinite(dt) or dt <= 0.0:
        raise DtError(f"dt_s must be a positive number of seconds, got {dt_s!r}")
    spec = model_named(model)
    try:
        law_of(case)
    except ValueError as exc:
        raise CaseError(f"{case.case_name}: {exc}") from None
    limit = spec.max_dt_s(case)
    if dt > limit and spec.dt_advice is not None:
        advice = spec.dt_advice(case, dt)
        if advice:
            raise DtError(advice)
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


def has_axial_dynamics(case, model: str) -> bool:
    """A run of ``case`` with ``model`` has axial dynamics (:attr:`Plant.axial`, known before
    a plant is built): the model computes the axial outputs and the case switches them on."""
    return case.axial_dynamics != 0.0 and \
        set(AXIAL_OUTPUTS) <= set(model_named(model).extra_outputs)


def parameters(case, model: str, dt_s: float, drive: str = "table_torque") -> np.ndarray:
    """``model``'s parameter vector for ``case`` at ``dt_s`` (its drive mode last)."""
    return model_named(model).parameters(case, dt_s, drive_code(drive))


class KernelArgs(NamedTuple):
    """The leading arguments of every compiled plant function (``plant_step``,
    ``plant_steps``, ``plant_outputs`` of :mod:`drill_twin.physics.dispatch`): the live
    arrays of a :class:`Plant`."""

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
    that table speed. ``plant.inputs`` holds the drive inputs the step reads (``[0]``: the
    table's; a model with a second drive reads ``[1]``).

    With axial dynamics (:attr:`axial`: a model with the bit's axial motion, lumped_axial,
    and ``axial_dynamics: true``) the hoist is the second drive: ``hoist_speed_m_s=`` of
    :meth:`step` / :meth:`step_table_speed` sets the block speed [m/s, down positive] and
    holds it (None: keep the last; it starts at the case's ``block_speed_m_s``), and the
    axial outputs are properties (:attr:`bit_axial_velocity_m_s`, :attr:`weight_on_bit_n`,
    :attr:`hook_load_n`, :attr:`depth_of_cut_m`; and the block's and the bit's travel since
    t = 0, :attr:`hook_travel_m` and :attr:`bit_travel_m`, what ``/drill/axial_states``
    publishes as positions). Without axial dynamics there is no hoist
    and no such output: reading one, or giving a hoist speed, raises a ValueError that says
    so (never a silent NaN; check :attr:`axial` first).
    """

    def __init__(self, case, model: str = "distributed", dt_s: float = DEFAULT_DT_S,
                 drive: str = "table_torque"):
        self.spec = model_named(model)
        self.model = model
        self.model_id = model_id(model)
        self.dt_s = check_dt(case, model, dt_s)
        check_run_memory(case, model, self.dt_s, what=f"the {model} model of {case.case_name}",
                         advice="use a larger dt_s")
        self.case = case
        self.layout: StateLayout = self.spec.layout
        lay = self.layout                   # what state_row reads, in its order
        self._row_at = np.array([lay.table_angle_rad, lay.bit_angle_rad, lay.table_speed_rad_s,
                                 lay.bit_speed_rad_s], dtype=np.int64)
        self.drive = drive
        self.params = parameters(case, model, self.dt_s, drive)
        self.state, self.history = self.spec.initial(case, self.dt_s, self.params)
        self.inputs = np.zeros(self.spec.n_inputs)
        self._hoist_to_case()
        self._steps = 0
        self._hook_m = 0.0
        self.axial = self._axial_outputs_on()

    # --- stepping ---
    def step(self, table_torque_nm: float, n_steps: int = 1,
             hoist_speed_m_s: float | None = None) -> None:
        """Advance ``n_steps`` steps with the rotary-table torque held [N m] (and the hoist's
        block speed [m/s, down positive], held from now on; None: the last one)."""
        if self.params[-1] != TABLE_TORQUE:      # the drive mode: last slot (drive.py)
            raise ValueError("this plant's table speed is prescribed: use step_table_speed()")
        self._set_hoist(hoist_speed_m_s)
        self.inputs[IU_TOP] = float(table_torque_nm)
        dispatch.plant_steps(self.model_id, self.state, self.history, self.params, self.inputs,
                             self.dt_s, int(n_steps))
        self._steps += n_steps
        self._hook_travel(n_steps)

    def kernel_args(self) -> KernelArgs:
        """(model id, state, history, params) for the compiled plant functions.

        The arrays are the plant's own (not copies), so a compiled loop advances this plant;
        it must then call :meth:`count_steps`. Valid until :meth:`set_case`, which may swap
        the history and parameters: take them again after a case change.
        """
        return KernelArgs(self.model_id, self.state, self.history, self.params)

    def count_steps(self, n_steps: int, hook_travel_m: float | None = None) -> None:
        """Account for ``n_steps`` steps a compiled loop ran on :meth:`kernel_args` (and
        the block's travel [m] over them: None, the hoist speed held now times their time)."""
        n = int(n_steps)
        if n < 0 or n != n_steps:
            raise ValueError(f"n_steps must be a whole number >= 0, got {n_steps!r}")
        self._steps += n
        self._hook_travel(n, hook_travel_m)

    def _hook_travel(self, n_steps: int, travel_m: float | None = None) -> None:
        if self.axial:
            self._hook_m += n_steps * self.dt_s * self.inputs[IU_HOIST] if travel_m is None \
                else travel_m

    def step_table_speed(self, table_speed_rad_s: float, n_steps: int = 1,
                         hoist_speed_m_s: float | None = None) -> None:
        """Advance ``n_steps`` steps, each ending at the table speed ``table_speed_rad_s``
        [rad/s] (a plant made with ``drive="table_speed"``), the hoist as in :meth:`step`."""
        if self.params[-1] == TABLE_TORQUE:
            raise ValueError("this plant is driven by the table torque: use step()")
        self._set_hoist(hoist_speed_m_s)
        self.inputs[IU_TOP] = float(table_speed_rad_s)
        dispatch.plant_steps(self.model_id, self.state, self.history, self.params, self.inputs,
                             self.dt_s, int(n_steps))
        self._steps += n_steps
        self._hook_travel(n_steps)

    def load_kernels(self) -> None:
        """Load (or compile) the compiled step and outputs now, on scratch copies of the
        state: their first call costs ~0.3 s, which a live node should not pay mid-run."""
        dispatch.plant_steps(self.model_id, self.state.copy(), self.history.copy(),
                             self.params, np.zeros_like(self.inputs), self.dt_s, 1)
        dispatch.plant_outputs(self.model_id, self.state, self.history, self.params)
        self.state_row()

    def start_steady(self, speed_rad_s: float, surface_torque_nm: float) -> None:
        """Put the plant in the model's steady state: table and bit turning at
        ``speed_rad_s``, the pipe carrying ``surface_torque_nm`` at the surface (with axial
        dynamics, drilling steadily at the case's block speed, which the hoist then holds)."""
        self.state, self.history = self.spec.steady(self.case, self.dt_s, self.params,
                                                    float(speed_rad_s),
                                                    float(surface_torque_nm))
        self._hoist_to_case()

    # --- the hoist (the second drive input) ---
    def _hoist_to_case(self) -> None:
        if self.inputs.size > IU_HOIST:
            self.inputs[IU_HOIST] = self.case.block_speed_m_s

    def set_hoist_speed(self, hoist_speed_m_s: float) -> None:
        """Set the hoist's block speed [m/s, down positive] held from the next step on."""
        self._set_hoist(float(hoist_speed_m_s))

    def _set_hoist(self, hoist_speed_m_s) -> None:
        if hoist_speed_m_s is None:
            return
        self.require_axial("a hoist speed")
        try:
            v = float(hoist_speed_m_s)
        except (TypeError, ValueError):
            v = math.nan
        if not math.isfinite(v):
            raise ValueError(f"hoist_speed_m_s must be a finite number of m/s, got "
                             f"{hoist_speed_m_s!r}")
        self.inputs[IU_HOIST] = v

    def require_axial(self, what: str) -> None:
        """ValueError saying why ``what`` is not there unless this run has axial dynamics."""
        if not self.axial:
            why = ("axial_dynamics is off in this case" if set(AXIAL_OUTPUTS)
                   <= set(self.spec.extra_outputs) else "it has no axial dynamics")
            raise ValueError(f"{what} needs axial dynamics: the {self.model} model of "
                             f"{self.case.case_name} has none ({why}; use --model "
                             f"lumped_axial with axial_dynamics: true)")

    def _axial_outputs_on(self) -> bool:
        """The model names the axial outputs, reads the hoist and computes them (not NaN)."""
        if self.inputs.size <= IU_HOIST or \
                not set(AXIAL_OUTPUTS) <= set(self.spec.extra_outputs):
            return False
        return not math.isnan(self.extra_outputs()[AXIAL_OUTPUTS[0]])

    @property
    def hook_travel_m(self) -> float:
        """How far the block has moved since t = 0 [m, down positive]."""
        self.require_axial("hook_travel_m")
        return float(self._hook_m)

    @property
    def bit_travel_m(self) -> float:
        """How far the bit has moved along the hole since t = 0 [m, down positive] (it
        starts just touching the bottom); NaN for a model whose state layout does not say
        where it keeps the bit's depth (``StateLayout.bit_depth_m`` -1)."""
        self.require_axial("bit_travel_m")
        at = self.layout.bit_depth_m
        if at < 0 and self.spec.bit_depth_at is not None:
            at = self.spec.bit_depth_at(self.params)
        return float(self.state[at]) if at >= 0 else math.nan

    @property
    def hoist_speed_m_s(self) -> float:
        """The hoist's block speed held now [m/s, down positive]."""
        self.require_axial("hoist_speed_m_s")
        return float(self.inputs[IU_HOIST])

    def _axial(self, name: str) -> float:
        self.require_axial(name)
        return self.extra_outputs()[name]

    @property
    def bit_axial_velocity_m_s(self) -> float:
        """The bit's axial velocity [m/s, down positive]."""
        return self._axial("bit_axial_velocity_m_s")

    @property
    def weight_on_bit_n(self) -> float:
        """The rock's axial force on the bit [N] (0 off bottom)."""
        return self._axial("weight_on_bit_n")

    @property
    def hook_load_n(self) -> float:
        """The hook load [N]."""
        return self._axial("hook_load_n")

    @property
    def depth_of_cut_m(self) -> float:
        """The depth of cut per revolution [m] (negative: the bit is off bottom)."""
        return self._axial("depth_of_cut_m")

    @property
    def law_offset(self) -> int:
        """Where the bit-rock law's block starts in :attr:`params` (its contract's
        ``law_offset``); ValueError for a model that does not say."""
        if self.spec.law_offset is None:
            raise ValueError(f"the {self.model} model does not say where its bit-rock law's "
                             f"parameters are")
        return int(self.spec.law_offset(self.params))

    def copy(self) -> "Plant":
        """An independent plant in the same state, at the same step (say to run ahead)."""
        twin = copy.copy(self)
        twin.state, twin.history = self.state.copy(), self.history.copy()
        twin.params, twin.inputs = self.params.copy(), self.inputs.copy()
        return twin

    @property
    def structure(self):
        """The model's discretisation of the string at this plant's case and step (its
        contract's ``structure``; multi_section: its sub-lines), None if it has none."""
        return None if self.spec.structure is None else self.spec.structure(self.case,
                                                                             self.dt_s)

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

    def state_row(self) -> tuple:
        """(table angle, bit angle [rad], table speed, bit speed [rad/s], surface pipe torque,
        torque on bit [N m]) in one compiled call: the same numbers as the four reads and
        :meth:`torques_nm` (what a state message carries)."""
        return dispatch.plant_row(self.model_id, self.state, self.history, self.params,
                                  self._row_at)

    def torques_nm(self) -> tuple[float, float]:
        """(surface pipe torque, torque on bit T_ab) [N m]."""
        surface, bit = dispatch.plant_outputs(self.model_id, self.state, self.history,
                                              self.params)
        return float(surface), float(bit)

    def extra_outputs(self) -> dict[str, float]:
        """The model's outputs beyond the two torques, by name (its contract's
        ``extra_outputs``; empty for a model that has none)."""
        names = self.spec.extra_outputs
        if not names:
            return {}
        out = np.zeros(len(names))
        self.spec.extra_outputs_fn(self.state, self.history, self.params, out)
        return dict(zip(names, (float(v) for v in out)))

    # --- live parameter change ---
    def check_case(self, case) -> None:
        """Raise DtError, CaseError or MemoryBudgetError (all ValueErrors) if :meth:`set_case`
        would refuse ``case``: for a parameter callback to reject a change before applying it."""
        check_dt(case, self.model, self.dt_s)
        if law_of(case) is not law_of(self.case):
            raise CaseError(f"bit_rock_law is fixed for a run ({law_of(self.case).NAME}), "
                          f"got {law_of(case).NAME}")
        need = run_memory(case, self.model, self.dt_s,
                          what=f"the live change to {case.case_name}")
        check_memory(MemoryNeed(need.what, need.parts + (
            ("the current history, held during the swap", float(self.history.nbytes)),)),
            advice="use a larger dt_s or a shorter pipe")

    def set_case(self, case) -> None:
        """Swap in new case constants (say a new WOB) and keep the motion going.

        Each model carries its motion over (its contract's ``remap``) so that a change of
        stiffness does not kick the string: the lumped model keeps its speeds and rescales
        its twist to hold K_dp * twist; the D-L model keeps the torque and speed profiles
        along the pipe, re-sampled to the new wave travel time and re-split into waves with
        the new impedance; the multi_section model keeps every wave and node mode when its
        sub-lines stay (WOB, damping, wall friction), and otherwise (drilling ahead, new
        sections) the torque and speed profiles along the string. A period's drilling ahead
        (only a longer top section) goes through the model's shortcut where its contract has
        one (``grow``; multi_section), to the same numbers at half the cost.
        """
        grown = None if self.spec.grow is None else self.spec.grow(
            self.case, case, self.dt_s, self.state, self.history, self.params)
        if grown is not None:           # drilling ahead: the model's shortcut, same numbers
            self.state, self.history, self.params = grown
            self.case = case
            return
        self.check_case(case)
        new = parameters(case, self.model, self.dt_s, self.drive)
        self.state, self.history = self.spec.remap(self.case, case, self.dt_s, self.state,
                                                   self.history, self.params, new)
        self.params = new
        old, self.case = self.case, case
        if case.block_speed_m_s != old.block_speed_m_s:
            self._hoist_to_case()       # a new block_speed_m_s is a new hoist speed, held
        self.axial = self._axial_outputs_on()
