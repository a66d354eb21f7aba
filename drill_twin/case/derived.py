"""The case object and every derived constant, computed from geometry in one place.

Polar second moment of a tube ``Jp = pi/32 (do^4 - di^4)`` [m^4]; mass moment of inertia of a
tube section ``rho * l * Jp`` [kg m^2] (docs/model.md, Derived constants).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass, replace


def polar_moment_m4(outer_m: float, inner_m: float) -> float:
    """Polar second moment of area of a tube, pi/32 (do^4 - di^4) [m^4]."""
    return math.pi / 32.0 * (outer_m ** 4 - inner_m ** 4)


@dataclass(frozen=True)
class Case:
    """A validated parameter set (one ``config/case*.yaml``). SI units throughout."""

    case_name: str
    shear_modulus_pa: float
    density_kg_m3: float
    pipe_length_m: float
    pipe_outer_diameter_m: float
    pipe_inner_diameter_m: float
    hwdp_length_m: float
    hwdp_outer_diameter_m: float
    hwdp_inner_diameter_m: float
    collar_length_m: float
    collar_outer_diameter_m: float
    collar_inner_diameter_m: float
    gear_ratio: float
    motor_inertia_kg_m2: float
    rotary_table_inertia_kg_m2: float
    max_motor_torque_nm: float
    drive_damping_nm_s_rad: float
    pipe_damping_nm_s_rad: float
    bha_damping_nm_s_rad: float
    weight_on_bit_n: float
    bit_radius_m: float
    static_friction_coefficient: float
    coulomb_friction_coefficient: float
    friction_decay_s_rad: float

    def to_dict(self) -> dict:
        return asdict(self)

    def with_changes(self, **changes) -> "Case":
        """A new validated case with some keys changed; raises CaseError if invalid.

        Python integers (``weight_on_bit_n=60000``) are taken as doubles here; only a YAML
        file must write doubles as ``1.0``, because ROS 2 types its parameters from the text.
        """
        from drill_twin.case.loader import range_error, validate_parameters
        from drill_twin.case.schema import KEYS_BY_NAME

        def as_double(name, value):
            key = KEYS_BY_NAME.get(name)
            if key is not None and key.kind is float and isinstance(value, numbers.Integral) \
                    and not isinstance(value, bool):
                try:
                    return float(value)
                except OverflowError:  # an integer beyond any double
                    raise range_error(name, value, self.case_name) from None
            return value

        changes = {k: as_double(k, v) for k, v in changes.items()}
        params = validate_parameters({**self.to_dict(), **changes}, source=self.case_name)
        return replace(self, **params)

    # --- geometry ---
    @property
    def pipe_polar_moment_m4(self) -> float:
        return polar_moment_m4(self.pipe_outer_diameter_m, self.pipe_inner_diameter_m)

    # --- Table A-1 (docs/model.md, Derived constants) ---
    @property
    def pipe_stiffness_nm_rad(self) -> float:
        """K_dp = G Jp_dp / l_dp (Eq 5 without its stray 3)."""
        return self.shear_modulus_pa * self.pipe_polar_moment_m4 / self.pipe_length_m

    @property
    def drive_inertia_kg_m2(self) -> float:
        """J_ms = J_rt + n^2 J_m (Eq 3)."""
        return self.rotary_table_inertia_kg_m2 + self.gear_ratio ** 2 * self.motor_inertia_kg_m2

    @property
    def pipe_inertia_kg_m2(self) -> float:
        """J_dp = rho l_dp Jp_dp."""
        return self.density_kg_m3 * self.pipe_length_m * self.pipe_polar_moment_m4

    @property
    def collar_inertia_kg_m2(self) -> float:
        return self.density_kg_m3 * self.collar_length_m * polar_moment_m4(
            self.collar_outer_diameter_m, self.collar_inner_diameter_m)

    @property
    def hwdp_inertia_kg_m2(self) -> float:
        return self.density_kg_m3 * self.hwdp_length_m * polar_moment_m4(
            self.hwdp_outer_diameter_m, self.hwdp_inner_diameter_m)

    @property
    def bha_inertia_kg_m2(self) -> float:
        """J_eb = J_dc + J_hdp, the D-L bit-side lump (Eq 27 without its stray G_s)."""
        return self.collar_inertia_kg_m2 + self.hwdp_inertia_kg_m2

    @property
    def lumped_bit_inertia_kg_m2(self) -> float:
        """J_ds = J_dc + J_dp/3 + J_hdp (Eq 4)."""
        return self.bha_inertia_kg_m2 + self.pipe_inertia_kg_m2 / 3.0

    @property
    def wave_speed_m_s(self) -> float:
        """c = sqrt(G / rho), torsional wave speed."""
        return math.sqrt(self.shear_modulus_pa / self.density_kg_m3)

    @property
    def pipe_impedance_nm_s_rad(self) -> float:
        """xi = Jp_dp sqrt(G rho), characteristic impedance of the pipe (Eq 18)."""
        return self.pipe_polar_moment_m4 * math.sqrt(self.shear_modulus_pa * self.density_kg_m3)

    @property
    def wave_travel_time_s(self) -> float:
        """tau = l_dp / c, one-way torsional wave travel time."""
        return self.pipe_length_m / self.wave_speed_m_s

    # --- bit-rock friction (Eqs 6-8) ---
    @property
    def static_friction_torque_nm(self) -> float:
        """T_sb = R_b W_ob mu_sb."""
        return self.bit_radius_m * self.weight_on_bit_n * self.static_friction_coefficient

    @property
    def coulomb_friction_torque_nm(self) -> float:
        """R_b W_ob mu_cb, the high-speed limit of the cutting torque T_cb."""
        return self.bit_radius_m * self.weight_on_bit_n * self.coulomb_friction_coefficient

    def derived(self) -> dict[str, float]:
        """All derived constants by name, for printing and for the README."""
        names = ("pipe_stiffness_nm_rad", "drive_inertia_kg_m2", "pipe_inertia_kg_m2",
                 "lumped_bit_inertia_kg_m2", "bha_inertia_kg_m2", "pipe_impedance_nm_s_rad",
                 "wave_speed_m_s", "wave_travel_time_s", "static_friction_torque_nm",
                 "coulomb_friction_torque_nm")
        return {n: getattr(self, n) for n in names}
