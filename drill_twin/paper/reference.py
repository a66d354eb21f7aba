"""What the paper reports, as numbers, with where each one is stated (for comparison only).

Alkaragoolee, Ebrahimi & Whalley, "A Hybrid model for a Drilling Process for Hydrocarbon Well
Boring Operations", section 6 ("Results"), case studies 1-3 (also in docs/model.md, The
paper's results).
Nothing in the model reads these values: they are what our results are set beside.

Two printed torques are slips of the extracted text, read as follows:
* case 1, "by decreasing the torque to 900Nm": 9 000 N·m (the neighbouring level is 9 075 N·m);
* case 3, "torque of T_r = 92500 Nm" at 50 rpm: 9 250 N·m (the range is 7 850-10 700 N·m).
"""

from __future__ import annotations

from dataclasses import dataclass

SOURCE = ("Alkaragoolee, Ebrahimi & Whalley, \"A Hybrid model for a Drilling Process for "
          "Hydrocarbon Well Boring Operations\", section 6")


@dataclass(frozen=True)
class Reported:
    """A (mean table speed, table torque) pair the paper gives, and where."""

    speed_rpm: float | None
    torque_nm: float | None
    where: str
    note: str = ""


# critical speed: the lowest mean table speed without stick-slip
CRITICAL = {
    ("case1", "distributed"): Reported(133.0, 14125.0, "§6.1, Fig 9"),
    ("case1", "lumped"): Reported(125.0, 13725.0, "§6.1, Fig 9"),
    ("case2", "distributed"): Reported(123.0, 13900.0, "§6.2, Fig 14"),
    ("case2", "lumped"): Reported(100.0, 12775.0, "§6.2, Fig 14"),
    ("case3", "distributed"): Reported(81.0, 10700.0, "§6.3, Fig 20"),
    ("case3", "lumped"): Reported(50.0, 9050.0, "§6.3, Fig 20"),
}

# minimum speed: the lowest mean table speed that still rotates (below it the string stops)
MINIMUM = {
    ("case1", "distributed"): Reported(11.0, 9000.0, "§6.1, Fig 10",
                                       "D-L still stick-slips at ~11 rpm at '900 Nm' (9 000)"),
    ("case1", "lumped"): Reported(12.5, 9075.0, "§6.1, Fig 10",
                                  "lumped stick-slips at 12.5 rpm; no motion at 9 000 N·m"),
    ("case2", "distributed"): Reported(15.0, 9350.0, "§6.2, Fig 15",
                                       "D-L stick-slips at ~15 rpm where the lumped table stops"),
    ("case2", "lumped"): Reported(32.0, 9900.0, "§6.2, Fig 15",
                                  "32 rpm at 9 900 N·m; the table stops at 9 350 N·m"),
    ("case3", "distributed"): Reported(15.0, 7850.0, "§6.3, Fig 21"),
    ("case3", "lumped"): Reported(30.0, 8950.0, "§6.3, Fig 21",
                                  "'maximum average velocity ... around 30 rpm' at 8 950 N·m"),
}

# the 50 rpm comparison
CASE2_50RPM_DL_PEAKS_RPM = (120.0, 140.0)     # §6.2: "120, 130, 140 rpm, etc."
CASE2_50RPM_LUMPED_PEAK_RPM = 115.0           # §6.2: "fixed upper-value 115 rpm"
CASE2_50RPM_LUMPED_MEAN_RPM = 40.0            # §6.2: lumped mean 40 rpm where D-L's is 50
CASE3_50RPM_TORQUE_NM = 9250.0                # §6.3, Fig 22 (printed "92500 Nm")

# the qualitative claims, in the paper's words (section 6 and the conclusions)
CLAIMS = {
    "dl_above": "The D-L critical speed is above the lumped one in every case "
                "(conclusion 1: 'always higher than the critical speed of lumped model').",
    "gap_grows": "The gap between the two critical speeds grows with depth "
                 "(133/125, 123/100, 81/50 rpm).",
    "agree_500m": "At 500 m the models nearly agree (conclusion 5).",
    "peaks_2000m": "At 2000 m and a 50 rpm mean, D-L bit-speed peaks vary from cycle to cycle "
                   "(120-140 rpm) while lumped peaks repeat (about 115 rpm) (§6.2).",
    "case3_50rpm": "At 5700 m and 50 rpm the lumped model shows no stick-slip while the D-L "
                   "model does (§6.3, Fig 22).",
    "dl_lower_minimum": "With depth, the D-L model keeps stick-slipping down to lower mean "
                        "speeds than the lumped model (conclusion 2; §6.2-6.3: ~15 rpm against "
                        "32 and 30 rpm).",
}

CLAIM_NAMES = {
    "dl_above": "D-L critical above lumped",
    "gap_grows": "gap grows with depth",
    "agree_500m": "models agree at 500 m",
    "peaks_2000m": "D-L peaks vary at 2000 m",
    "case3_50rpm": "only D-L stick-slips at 50 rpm, 5700 m",
    "dl_lower_minimum": "D-L slips to lower speeds",
}

CASES = ("case1", "case2", "case3")
DEPTH_M = {"case1": 500, "case2": 2000, "case3": 5700}
