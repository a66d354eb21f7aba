"""The four rotary-drive control laws as small classes over the compiled kernel.

Each object is what ``simulate(controller=...)`` and the controller node both use:

* ``.name``, ``.kind`` (the kernel's law id) and ``.gain_names``;
* ``.inputs``: the channels it reads (rows of :mod:`drill_twin.sensors.channels`: table
  speed, surface torque; none reads the bit speed, so each can run on the surface sensors
  alone, :func:`check_surface_feedback`);
* ``.case``, settable for a live case change (the gain vector follows it);
* a settable ``.setpoint_rad_s`` (``.setpoint_rpm`` reads it in rpm);
* ``.gains()`` (named gains in use), ``.default_gains(case)``, ``.set_gains(**overrides)``
  (a live gain change) and ``.describe()`` (for results and logs);
* for a compiled loop, ``.gains_vector(case)`` and ``.new_state()``;
* ``.update(table_speed_rad_s, surface_torque_nm, dt_s)``, which advances ``.state`` with the
  same compiled :func:`~drill_twin.control.kernel.control_step` that the offline closed loop
  calls, so both run identical arithmetic.

Gains are table-side and derived from the case (:mod:`drill_twin.control.tuning`) unless
overridden; the motor torque limit is the case's ``max_motor_torque_nm``.
"""

from __future__ import annotations

import math

import numpy as np

from drill_twin.control import kernel as k
from drill_twin.control import tuning
from drill_twin.units import RAD_S_PER_RPM

GAIN_UNITS = {"kp_nm_s_rad": "N m s/rad", "ki_nm_rad": "N m/rad", "table_torque_nm": "N m",
              "impedance_nm_s_rad": "N m s/rad", "torque_filter_s": "s",
              "max_motor_torque_nm": "N m"}
_SLOTS = {"kp_nm_s_rad": k.G_KP, "ki_nm_rad": k.G_KI, "table_torque_nm": k.G_TABLE_TORQUE,
          "impedance_nm_s_rad": k.G_IMPEDANCE, "torque_filter_s": k.G_FILTER_S,
          "max_motor_torque_nm": k.G_MAX_MOTOR}
_POSITIVE = ("impedance_nm_s_rad", "torque_filter_s", "max_motor_torque_nm")


class ControlLaw:
    """Base: gains (defaults from the case plus overrides), controller state, one update.

    ``inputs``: the measurements the law reads (``table_speed``, ``surface_torque``,
    ``bit_speed``); :func:`check_surface_feedback` refuses a law that needs more than the
    surface channels on sensed feedback. None of the four built-in laws reads the bit."""

    name = "base"
    kind = -1
    gain_names: tuple[str, ...] = ()
    inputs: tuple[str, ...] = ()

    def __init__(self, case, setpoint_rpm: float = 0.0, **gain_overrides):
        self.case = case
        self._overrides: dict[str, float] = {}
        self._overrides_key: tuple = ()      # the overrides as a key, kept by set_gains
        self._cache_key = self._cache = None
        self.set_gains(**gain_overrides)
        self.setpoint_rad_s = float(setpoint_rpm) * RAD_S_PER_RPM
        self.state = self.new_state()

    # --- gains ---
    def default_gains(self, case) -> dict:
        """Gains derived from ``case`` (see :mod:`drill_twin.control.tuning`)."""
        raise NotImplementedError

    def gains(self, case=None) -> dict:
        """Named gains in use: the case's defaults with the overrides on top."""
        case = self.case if case is None else case
        out = {"max_motor_torque_nm": case.max_motor_torque_nm, **self.default_gains(case)}
        out.update(self._overrides)
        return out

    def set_gains(self, **overrides) -> None:
        """Override gains by name (live change); raises ValueError for unknown or bad ones."""
        allowed = self.gain_names + ("max_motor_torque_nm",)
        for name, value in overrides.items():
            if name not in allowed:
                raise ValueError(f"{self.name} has no gain {name!r}; its gains are "
                                 f"{', '.join(allowed)}")
            value = float(value)
            if not math.isfinite(value) or (name in _POSITIVE and value <= 0.0) \
                    or (name in ("kp_nm_s_rad", "ki_nm_rad") and value < 0.0):
                raise ValueError(f"gain {name} must be finite and "
                                 f"{'> 0' if name in _POSITIVE else '>= 0'}"
                                 f" [{GAIN_UNITS[name]}], got {value!r}")
        self._overrides.update({n: float(v) for n, v in overrides.items()})
        self._overrides_key = tuple(sorted(self._overrides.items()))

    def gains_vector(self, case=None) -> np.ndarray:
        """The kernel's gain vector (``kernel.N_GAINS``) for ``case`` (default: own case)."""
        case = self.case if case is None else case
        g = np.zeros(k.N_GAINS)
        g[k.G_GEAR] = case.gear_ratio
        g[k.G_IMPEDANCE] = case.pipe_impedance_nm_s_rad
        g[k.G_FILTER_S] = 1.0
        for name, value in self.gains(case).items():
            g[_SLOTS[name]] = value
        return g

    # --- state and stepping ---
    def new_state(self) -> np.ndarray:
        return np.zeros(k.N_CSTATE)

    @property
    def setpoint_rpm(self) -> float:
        return self.setpoint_rad_s / RAD_S_PER_RPM

    def update(self, table_speed_rad_s: float, surface_torque_nm: float, dt_s: float) -> float:
        """Advance the law by ``dt_s`` [s]; returns the motor torque command [N m]."""
        return float(k.control_step(self.kind, self.state, self._vector(),
                                    float(self.setpoint_rad_s), float(table_speed_rad_s),
                                    float(surface_torque_nm), float(dt_s)))

    def _vector(self) -> np.ndarray:
        """The gain vector for the current case, set-point and overrides, rebuilt on change.

        Keyed on the case object itself, not its ``id()``: CPython reuses the id of a freed
        case for a new one, and a frozen case compares by value, so an equal case may share
        the vector and a different one never does.
        """
        key = (self.setpoint_rad_s, self._overrides_key, self.case)
        if self._cache_key != key:
            self._cache_key, self._cache = key, self.gains_vector(self.case)
        return self._cache

    def describe(self) -> dict:
        """Law name, set-point and the gains in use (for results and logs)."""
        return {"law": self.name, "setpoint_rpm": self.setpoint_rpm, **self.gains()}


class OpenLoop(ControlLaw):
    """Constant table torque ``T_rt`` (the paper's experiment): ``T_m = T_rt / n``, limited.

    ``table_torque_nm`` defaults to the torque that holds smooth rotation at the set-point,
    ``(C_ms + C_eb) w_set + T_cb(w_set)`` (:func:`~drill_twin.control.tuning.steady_table_torque_nm`).
    """

    name, kind, gain_names = "open_loop", k.OPEN_LOOP, ("table_torque_nm",)

    def default_gains(self, case) -> dict:
        return {"table_torque_nm": tuning.steady_table_torque_nm(case, self.setpoint_rad_s)}


class SpeedPI(ControlLaw):
    """The driller's stiff speed PI: ``T_rt = Kp e + Ki integral(e)``, ``e = w_set - w_rt``.

    Defaults ``Kp = 10 xi``, ``Ki = Kp / (1 s)`` (:func:`~drill_twin.control.tuning.stiff_pi_gains`).
    """

    name, kind, gain_names = "pi", k.PI, ("kp_nm_s_rad", "ki_nm_rad")
    inputs = ("table_speed",)

    def default_gains(self, case) -> dict:
        return tuning.stiff_pi_gains(case)


class SoftTorque(ControlLaw):
    """SoftTorque/SoftSpeed-style tuned PI (Kyllingstad & Nessjøen 2009).

    Same law as :class:`SpeedPI` with ``Kp = xi`` and ``Ki = J_ms w0^2`` (w0 the first
    torsional frequency): the drive looks like a damper matched to the pipe at w0
    (:func:`~drill_twin.control.tuning.soft_torque_gains`).
    """

    name, kind, gain_names = "soft_torque", k.SOFT_TORQUE, ("kp_nm_s_rad", "ki_nm_rad")
    inputs = ("table_speed",)

    def default_gains(self, case) -> dict:
        return tuning.soft_torque_gains(case)


class ZTorque(ControlLaw):
    """Impedance matching in the Z-Torque style: a stiff PI on a torque-corrected speed error.

    ``e = w_set - w_rt - T_hp / xi``, with ``T_hp`` the surface pipe torque minus its
    first-order low-pass (time constant ``torque_filter_s``). Tracking ``w_rt = w_set - T_hp/xi``
    makes the top end obey ``dT_1 = -xi dw_rt``, which is exactly the condition for the
    up-going wave ``T_1 - xi w_rt`` to be absorbed with no down-going reflection (the
    Riemann invariants of docs/model.md, Distributed-lumped model; Kyllingstad & Nessjøen 2009). Only the dynamic part
    of the torque is fed back: the mean surface torque is the bit load (thousands of N m, i.e.
    tens of rad/s once divided by xi) and would otherwise shift the mean speed far below the
    set-point. Z-Torque itself is Shell's system (Dwars et al. 2015, SPE/IADC 173037); this is
    the textbook form of the idea, not their implementation.
    """

    name, kind = "ztorque", k.ZTORQUE
    gain_names = ("kp_nm_s_rad", "ki_nm_rad", "impedance_nm_s_rad", "torque_filter_s")
    inputs = ("table_speed", "surface_torque")

    def default_gains(self, case) -> dict:
        return tuning.ztorque_gains(case)


LAWS = {cls.name: cls for cls in (OpenLoop, SpeedPI, SoftTorque, ZTorque)}


def check_surface_feedback(law: str, laws=None, location: str = "surface") -> None:
    """ValueError (one line) if ``law`` needs a measurement the sensors of ``location`` do
    not give (on the surface: the bit speed, which no rig measures there; downhole: the
    surface torque), so it cannot run on their topic. On the downhole topic a law's speed is
    the bit speed (:func:`drill_twin.sensors.channels.check_feedback`)."""
    from drill_twin.sensors.channels import check_feedback, measurement_topic

    cls = (LAWS if laws is None else laws)[law]
    check_feedback(law, cls.inputs, location, measurement_topic(location))
