"""The pure physics core: friction, the lumped and distributed-lumped models, simulate().

    from drill_twin.physics import load_case, simulate
    case = load_case("case2")
    res = simulate(case, model="distributed", table_torque_nm=9250.0, duration_s=60.0)
"""

from drill_twin.case import Case, CaseError, load_case
from drill_twin.physics.plant import DEFAULT_DT_S, MODELS, DtError, Plant, check_dt, max_dt_s
from drill_twin.physics.result import SimResult
from drill_twin.physics.simulate import simulate

__all__ = ["Case", "CaseError", "DEFAULT_DT_S", "DtError", "MODELS", "Plant", "SimResult", "check_dt",
           "load_case", "max_dt_s", "simulate"]
