"""The contract every drill-string model implements, and where it keeps the common state.

To implement a new model, write one module in this folder that builds a :class:`Model`
(``MODEL = Model(...)``, :mod:`~drill_twin.physics.models.lumped` is the shortest example)
and add it to :data:`drill_twin.physics.models.MODELS` (one line), or call
:func:`~drill_twin.physics.models.register_model` before the first run of a process. It
provides:

* ``name``: the value of ``model`` that selects it (CLI choices, node parameter, scenarios);
* ``layout``: a :class:`StateLayout`, where its state vector keeps the quantities every model
  has (table and bit speed and angle, the bit's stuck flag; optional ones are -1);
* ``step(x, hist, p, u, dt_s)`` (compiled): advance the state ``x`` and the history ``hist``
  in place by one fixed step. ``u`` holds the drive inputs: ``u[0]`` the top boundary's
  input (the table torque [N m], or the table speed at the end of the step [rad/s] when it is
  prescribed: the drive mode is ``p[-1]``, :mod:`~drill_twin.physics.drive`); a model with a
  second drive, the hoist, reads ``u[1]`` (:data:`IU_HOIST`: the block speed [m/s], down
  positive, starting at the case's ``block_speed_m_s``) when ``u.size > 1`` and says so in
  ``n_inputs`` (2); given ``u[0]`` only, it uses the case's block speed;
* ``outputs(x, hist, p)`` (compiled): (surface pipe torque, torque on bit) [N m];
* ``parameters(case, dt_s, drive)``: the parameter vector (float64, drive code last); the
  bit-rock law's block (:func:`drill_twin.physics.laws.law_block`) goes in it, and the
  kernel calls the law through :mod:`drill_twin.physics.laws` (never a copy of it);
* ``initial(case, dt_s, p)``: (state, history) at rest, untwisted, bit stuck;
* ``steady(case, dt_s, p, speed_rad_s, surface_torque_nm)``: (state, history) turning
  steadily at that speed with that pipe torque at the surface (a prescribed-speed replay
  starts here);
* ``history_bytes(case, dt_s)``: what its history will allocate, as a float, before anything
  is (the memory budget refuses an absurd size; no array may be built for it);
* ``max_dt_s(case)``: the largest step it accepts (use
  :func:`drill_twin.physics.laws.steepest_slope_nm_s_rad` for the bit's friction);
  optional ``dt_advice(case, dt_s)``: a message of its own when ``dt_s`` is too large;
* ``remap(old_case, new_case, dt_s, x, hist, old_p, new_p)``: (state, history) carrying the
  motion over a live case change (a new WOB, drilling ahead), without a kick;
* optional ``grow(old_case, new_case, dt_s, x, hist, p)``: a shortcut for the live change of
  drilling ahead (a case that only lengthens the top section): (state, history, parameters)
  equal bit for bit to what ``parameters`` and ``remap`` give, for a change that passes
  ``Plant.check_case`` by construction (the memory and the step limit as before), or None to
  take the general path (multi_section: :mod:`.multi_section_drill`);
* optional ``law_offset(p)``: where the bit-rock law's block
  (:func:`drill_twin.physics.laws.law_block`) starts in the parameter vector ``p``, for code
  that sets the law's parameters step by step (a prediction driven by a measured weight on
  bit, :mod:`drill_twin.calibration.predict`), and for the model dispatch, which reads the
  law id there to step through the model's step compiled for that law (so it must be a
  plain function of ``p`` that Numba compiles, as ``lambda p: LAW``); None if the model does
  not say (its step then goes through the general law dispatch);
* optional ``n_inputs`` (default 1) and ``extra_outputs``: the names of outputs beyond the
  two torques (say WOB and hook load), which ``extra_outputs_fn(x, hist, p, out)``
  (compiled) writes into ``out``; :meth:`~drill_twin.physics.plant.Plant.extra_outputs`
  reads them (the offline result's columns hold the two torques); a model with the bit's
  axial motion names :data:`AXIAL_OUTPUTS` among them, in that order, all NaN in a run whose
  axial side is off (``Plant.axial`` is then False), and says in its ``layout`` where it
  keeps the bit's axial speed and depth (``Plant.bit_travel_m``, ``/drill/axial_states``),
  or, where that slot moves with the string (multi_section), gives it as
  ``bit_depth_at(params)`` (-1: none); optional ``grows_from_bit`` (default False): with
  the axial side on, a scenario lengthens its string by the bit's own advance (its
  ``remap`` carries the axial waves over a growth);
* optional ``structure(case, dt_s)``: its discretisation of the string, for the observer and
  for tests (multi_section: its sub-lines), None if it has none;
* optional ``from_waves(case, dt_s, table_speed, bit_speed, down, up, modes)`` (a wave model):
  (state, history) from the waves along its lines, ``down(j, ages_s)`` / ``up(j, ages_s)``
  the wave emitted at the top / bottom of line ``j`` that long ago [N m] (vectorised over
  ages), ``modes[j]`` the slide mode of the node at the top of line ``j`` (0 stuck, +1/-1;
  None: all stuck); the bit is stuck if its speed is zero. A reconstructed start (the
  observer's) writes a plant's state only through it.

The state and parameter vectors and the history are float64 arrays whose layout is the
model's own business; a compiled loop reads only ``layout``, ``step`` and ``outputs``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping, NamedTuple

import numpy as np

# positions in StateLayout (and in its as_array())
IX_W_RT, IX_W_B, IX_TH_RT, IX_TH_B, IX_STUCK = range(5)
IU_TOP, IU_HOIST = range(2)     # the drive inputs u: the top's (torque or speed), the hoist's
AXIAL_OUTPUTS = ("bit_axial_velocity_m_s", "weight_on_bit_n", "hook_load_n", "depth_of_cut_m")
INVERSIONS = (None, "pipe", "sub_lines")      # the observer's wave inversions


class StateLayout(NamedTuple):
    """Indices into a model's state vector of the quantities every model has (and, -1 where
    a model has none, of the bit's axial state a future model adds)."""

    table_speed_rad_s: int
    bit_speed_rad_s: int
    table_angle_rad: int
    bit_angle_rad: int
    bit_stuck: int
    bit_axial_speed_m_s: int = -1
    bit_depth_m: int = -1

    def as_array(self) -> np.ndarray:
        """The indices as an int64 array (order ``IX_*``), for compiled code."""
        return np.array(self, dtype=np.int64)


@dataclass(frozen=True)
class Model:
    """One drill-string model: the module-level object its module exports as ``MODEL``."""

    name: str
    layout: StateLayout
    step: Callable
    outputs: Callable
    parameters: Callable
    initial: Callable
    steady: Callable
    history_bytes: Callable
    max_dt_s: Callable
    remap: Callable
    grow: Callable | None = None
    dt_advice: Callable | None = None
    law_offset: Callable | None = None
    bit_depth_at: Callable | None = None
    grows_from_bit: bool = False
    n_inputs: int = 1
    extra_outputs: tuple[str, ...] = ()
    extra_outputs_fn: Callable | None = None
    structure: Callable | None = None
    from_waves: Callable | None = None
    inversion: str | None = None
    no_inversion: str = ""
    measured_bit_start: Callable | None = None
    overrides_used: tuple[str, ...] = ()
    key_notes: Mapping[str, str] = field(default_factory=dict)
    description: str = ""

    def __post_init__(self):
        if self.inversion not in INVERSIONS:
            raise ValueError(f"model {self.name}: inversion must be one of "
                             f"{', '.join(map(str, INVERSIONS))}, got {self.inversion!r}")
        if self.inversion == "sub_lines" and self.structure is None:
            raise ValueError(f"model {self.name}: the sub_lines inversion needs structure()")
