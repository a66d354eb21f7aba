"""The numeric tables of the paper report, as Markdown (every figure computed, none typed in)."""

from __future__ import annotations

from drill_twin.paper import balance
from drill_twin.paper.experiment import PAPER_MODELS
from drill_twin.paper.reference import CRITICAL, DEPTH_M, MINIMUM
from drill_twin.sweep.plots import MODEL_LABELS


def table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def rel(ours, paper) -> str:
    if ours is None or paper is None:
        return "-"
    return f"{100 * (ours / paper - 1):+.1f} %"


def at(speed, torque) -> str:
    return "not in range" if speed is None else f"{speed:.1f} rpm at {torque:.0f} N·m"


def _label(name, model):
    return f"{name} ({DEPTH_M[name]} m)", MODEL_LABELS[model]


def boundary_table(studies, what: str, long_label: str) -> str:
    """Paper against ours for ``what`` in {"critical", "minimum"}."""
    ref = CRITICAL if what == "critical" else MINIMUM
    rows = []
    for name, s in studies.items():
        for m in PAPER_MODELS:
            p = ref[(name, m)]
            b = getattr(s.sweep, what)(m)
            lb = getattr(s.long_sweep, what)(m) if s.long_sweep is not None else None
            rows.append([*_label(name, m), at(p.speed_rpm, p.torque_nm) + f" ({p.where})",
                         at(b.speed_rpm, b.torque_nm), rel(b.speed_rpm, p.speed_rpm),
                         rel(b.torque_nm, p.torque_nm),
                         "-" if lb is None else at(lb.speed_rpm, lb.torque_nm)])
    return table(["case", "model", "paper", "ours", "Δ speed", "Δ torque", long_label], rows)


def fifty_table(studies) -> str:
    rows = []
    for name, s in studies.items():
        for m in PAPER_MODELS:
            p, x = s.fifty[m], s.cross50[m]
            peaks = s.cycle_peaks(m)
            span = f"{peaks.min():.0f}-{peaks.max():.0f} rpm ({peaks.size})" if peaks.size \
                else "no cycles"
            rows.append([*_label(name, m), f"{p.torque_nm:.0f} N·m",
                         f"{p.mean_table_speed_rpm:.2f} rpm", p.regime.replace("_", "-"),
                         f"{p.ssi:.2f}", span,
                         f"{x.mean_table_speed_rpm:.1f} rpm, {x.regime.replace('_', '-')}"])
    return table(["case", "model", "torque for 50 rpm", "mean table speed", "regime", "severity",
                  "cycle peaks of the bit (cycles)",
                  "this model at the other model's 50 rpm torque"], rows)


def balance_table(studies) -> str:
    rows = []
    for name, s in studies.items():
        for m in PAPER_MODELS:
            p = CRITICAL[(name, m)]
            c = balance.check(s.case, p)
            rows.append([*_label(name, m), f"{p.speed_rpm:.0f} rpm", f"{p.torque_nm:.0f}",
                         f"{c.balance_torque_nm:.0f}", f"{100 * c.torque_gap:+.1f} %",
                         f"{c.implied_wob_n / 1e3:.1f} kN", f"{c.implied_drive_damping:.0f}"])
    return table(["case", "model", "paper's critical speed", "paper's torque [N·m]",
                  "T_rt(ω) with Table A-1 [N·m]", "paper above balance",
                  "W_ob that balances", "C_ms that balances [N·m·s/rad]"], rows)


def whatif_table(studies) -> str | None:
    rows = []
    for name, s in studies.items():
        if s.whatif is None:
            continue
        for m in PAPER_MODELS:
            pc, pm = CRITICAL[(name, m)], MINIMUM[(name, m)]
            c, n = s.whatif.critical(m), s.whatif.minimum(m)
            rows.append([*_label(name, m), f"{s.whatif_wob_n / 1e3:.0f} kN",
                         at(pc.speed_rpm, pc.torque_nm), at(c.speed_rpm, c.torque_nm),
                         rel(c.speed_rpm, pc.speed_rpm), f"{pm.torque_nm:.0f} N·m",
                         "-" if not n.found else f"{n.torque_nm:.0f} N·m",
                         rel(n.torque_nm, pm.torque_nm)])
    if not rows:
        return None
    return table(["case", "model", "W_ob", "paper critical", "ours critical at this W_ob",
                  "Δ speed", "paper minimum torque", "ours minimum torque", "Δ torque"], rows)


def lifetime_table(studies, head_label, long_label) -> str | None:
    rows = []
    for name, s in studies.items():
        for m in PAPER_MODELS:
            n_diff = sum(a["regime"] != b["regime"] for a, b in
                         zip(s.sweep.rows[m], s.long_sweep.rows[m])) if s.long_sweep else 0
            lives = s.lifetimes.get(m, [])
            text = "; ".join(f"{v.torque_nm:.0f} N·m ({_regime(v.regime)} → "
                             f"{_regime(v.long_regime)}): {v.fate()}" for v in lives) or "-"
            rows.append([*_label(name, m), f"{n_diff} of {len(s.sweep.rows[m])}", text])
    if not any(r[2] != "-" for r in rows):
        return None
    return table(["case", "model", f"levels judged differently, {head_label} vs {long_label}",
                  "a very long run from rest at some of them"], rows)


def _regime(r: str) -> str:
    return r.replace("_", "-")

