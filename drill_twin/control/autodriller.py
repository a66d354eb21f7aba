"""The autodriller: the hoist's block-speed loop, beside any torque law (no ROS).

    from drill_twin.control import Autodriller
    ad = Autodriller(case, mode="wob", setpoint=100e3, speed_setpoint_rpm=60)   # 100 kN
    ad = Autodriller(case, mode="rop", setpoint=30 / 3600, speed_setpoint_rpm=60)  # 30 m/h
    block_speed_m_s = ad.update(hook_load_n, weight_on_bit_n, dt_s)      # one update

The law is :func:`~drill_twin.control.autodriller_kernel.autodriller_step` (compiled, the
same arithmetic wherever it runs); the gains and limits default to
:func:`~drill_twin.control.autodriller_tuning.autodriller_gains` and each can be overridden.
``feedback`` says which weight it regulates: ``surface`` (default) the driller's weight
indicator, the off-bottom hook load minus the hook load (all a rig measures at the top);
``downhole`` the weight a downhole sub measures at the bit. The torque laws are untouched:
the two loops share nothing but the string (docs/control.md, Autodriller).
"""

from __future__ import annotations

import math

import numpy as np

from drill_twin.control import autodriller_kernel as k
from drill_twin.control import autodriller_tuning as tuning
from drill_twin.units import RAD_S_PER_RPM

MODES = {"wob": k.MODE_WOB, "rop": k.MODE_ROP}
FEEDBACKS = ("surface", "downhole")
GAIN_UNITS = {"kp_m_s_n": "m/s per N", "ki_m_s2_n": "m/s^2 per N",
              "max_block_speed_m_s": "m/s", "max_pickup_speed_m_s": "m/s",
              "max_block_acceleration_m_s2": "m/s^2", "max_weight_on_bit_n": "N",
              "max_hook_load_n": "N", "off_bottom_hook_load_n": "N", "weight_filter_s": "s"}
_SLOTS = {"kp_m_s_n": k.A_KP, "ki_m_s2_n": k.A_KI, "max_block_speed_m_s": k.A_MAX_SPEED,
          "max_pickup_speed_m_s": k.A_MAX_PICKUP,
          "max_block_acceleration_m_s2": k.A_MAX_ACCEL, "max_weight_on_bit_n": k.A_MAX_WOB,
          "max_hook_load_n": k.A_MAX_HOOK, "weight_filter_s": k.A_FILTER_S}
_POSITIVE = ("max_block_speed_m_s", "max_block_acceleration_m_s2", "max_hook_load_n",
             "off_bottom_hook_load_n")
_MAY_BE_INF = ("max_weight_on_bit_n", "max_hook_load_n")


class Autodriller:
    """WOB or ROP set-point on the hoist (module docstring). ``setpoint``: the weight on bit
    [N] (``mode="wob"``) or the rate of penetration [m/s] (``mode="rop"``);
    ``speed_setpoint_rpm``: the table speed the torque law holds (for the default integral
    gain); ``time_constant_s``: the closed loop's (default 20 s); ``gain_overrides``: any of
    :data:`GAIN_UNITS`. ValueError (one line) for a bad mode, set-point or gain."""

    name = "autodriller"
    gain_names = tuple(GAIN_UNITS)

    def __init__(self, case, mode: str = "wob", setpoint: float = 0.0,
                 speed_setpoint_rpm: float = 60.0, feedback: str = "surface",
                 time_constant_s: float = tuning.DEFAULT_TIME_CONSTANT_S,
                 initial_block_speed_m_s: float = 0.0, **gain_overrides):
        if mode not in MODES:
            raise ValueError(f"autodriller mode must be one of {', '.join(MODES)}, got {mode!r}")
        if feedback not in FEEDBACKS:
            raise ValueError(f"autodriller feedback must be one of {', '.join(FEEDBACKS)}, "
                             f"got {feedback!r}")
        if case.axial_dynamics == 0.0:
            raise ValueError(f"the autodriller drives the hoist, which needs axial dynamics "
                             f"(axial_dynamics: 1.0 with the rgd law); {case.case_name} has "
                             f"none")
        self.case, self.mode, self.feedback = case, mode, feedback
        self.speed_setpoint_rad_s = float(speed_setpoint_rpm) * RAD_S_PER_RPM
        self.time_constant_s = float(time_constant_s)
        self._overrides: dict[str, float] = {}
        self.set_gains(**gain_overrides)
        self.setpoint = setpoint
        self.initial_block_speed_m_s = _finite(initial_block_speed_m_s,
                                               "initial_block_speed_m_s", "m/s")
        self._refresh()
        self.state = self.new_state()

    # --- set-point and gains ---
    @property
    def setpoint(self) -> float:
        """The WOB [N] or ROP [m/s] set-point (by mode)."""
        return self._setpoint

    @setpoint.setter
    def setpoint(self, value: float) -> None:
        unit = "N" if self.mode == "wob" else "m/s"
        value = _finite(value, f"the {self.mode.upper()} set-point", unit)
        if value < 0.0 or (self.mode == "rop" and value == 0.0):
            raise ValueError(f"the {self.mode.upper()} set-point must be "
                             f"{'> 0' if self.mode == 'rop' else '>= 0'} [{unit}], got {value!r}")
        self._setpoint = value
        self._vector = None

    def default_gains(self) -> dict:
        rop = self._setpoint if self.mode == "rop" else 0.0
        return tuning.autodriller_gains(self.case, self.mode, self.speed_setpoint_rad_s,
                                        rop, self.time_constant_s)

    def gains(self) -> dict:
        """Named gains and limits in use: the case's defaults with the overrides on top."""
        out = self.default_gains()
        out.update(self._overrides)
        return out

    def set_gains(self, **overrides) -> None:
        """Override gains or limits by name; ValueError for unknown or bad ones."""
        for name, value in overrides.items():
            if name not in GAIN_UNITS:
                raise ValueError(f"the autodriller has no gain {name!r}; its gains are "
                                 f"{', '.join(GAIN_UNITS)}")
            value = float(value)
            ok = (math.isfinite(value) or (name in _MAY_BE_INF and value == math.inf)) \
                and (value > 0.0 if name in _POSITIVE else value >= 0.0)
            if not ok:
                raise ValueError(f"autodriller gain {name} must be "
                                 f"{'> 0' if name in _POSITIVE else '>= 0'} and finite "
                                 f"[{GAIN_UNITS[name]}], got {value!r}")
        self._overrides.update({n: float(v) for n, v in overrides.items()})
        self._vector = None

    def gains_vector(self) -> np.ndarray:
        """The kernel's gain vector (``autodriller_kernel.N_AGAINS``)."""
        g = np.zeros(k.N_AGAINS)
        g[k.A_MODE] = MODES[self.mode]
        for name, value in self.gains().items():
            if name in _SLOTS:
                g[_SLOTS[name]] = value
        if self.mode == "wob":
            g[k.A_WOB_SET] = self._setpoint
        else:
            g[k.A_ROP_SET] = self._setpoint
        return g

    def new_state(self) -> np.ndarray:
        s = np.zeros(k.N_ASTATE)
        s[k.S_SPEED] = s[k.S_TARGET] = self.initial_block_speed_m_s
        return s

    # --- stepping ---
    def _refresh(self) -> None:
        gains = self.gains()
        self._vector, self._hang_n = self.gains_vector(), gains["off_bottom_hook_load_n"]

    def measured_weight_n(self, hook_load_n: float, weight_on_bit_n: float | None) -> float:
        """The weight the law regulates: the weight indicator, off-bottom hook load minus
        hook load (surface), or the bit's (downhole)."""
        if self.feedback == "downhole":
            if weight_on_bit_n is None:
                raise ValueError("downhole feedback needs the weight on bit")
            return float(weight_on_bit_n)
        if self._vector is None:
            self._refresh()
        return self._hang_n - float(hook_load_n)

    def update(self, hook_load_n: float, weight_on_bit_n: float | None,
               dt_s: float) -> float:
        """Advance the law by ``dt_s`` [s]; returns the block-speed command [m/s, down +]."""
        weight = self.measured_weight_n(hook_load_n, weight_on_bit_n)
        if self._vector is None:
            self._refresh()
        return float(k.autodriller_step(self.state, self._vector, weight, float(hook_load_n),
                                        float(dt_s)))

    def describe(self) -> dict:
        """Mode, set-point (SI), feedback and the gains in use (for results and logs)."""
        return {"law": self.name, "mode": self.mode, "setpoint": self._setpoint,
                "feedback": self.feedback, "time_constant_s": self.time_constant_s,
                **self.gains()}


def _finite(value, what: str, unit: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a number [{unit}], got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{what} must be finite [{unit}], got {value!r}")
    return v

