"""The paper's two boundaries on a torque sweep: the critical and the minimum speed.

Both are read off the levels of one model's sweep, sorted by table torque (docs/model.md, The experiment):

* **critical speed**: the mean table speed of the level just above the highest torque that
  still stick-slips, i.e. the lowest speed without stick-slip at the upper edge of the
  stick-slip band (the paper: "above this critical velocity there is no stick-slip").
* **minimum speed**: the mean table speed of the level just above the highest torque at which
  the string stops (``stopped``: the bit never breaks free, or the table stands), i.e. the
  lowest mean speed of a run that still rotates, at the boundary to ``stopped`` (the paper's
  "minimum speed" figures 10, 15 and 21: below it "the velocity ... becomes zero").

Each is ``None`` when the range does not contain the boundary, with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Boundary:
    """A boundary level: its mean table speed [rpm] and table torque [N m], or why none."""

    speed_rpm: float | None
    torque_nm: float | None
    reason: str = ""

    @property
    def found(self) -> bool:
        return self.speed_rpm is not None

    def line(self, what: str) -> str:
        if self.found:
            return f"{what} speed: {self.speed_rpm:.2f} rpm at {self.torque_nm:.0f} N·m"
        return f"{what} speed: not found ({self.reason})"


@dataclass(frozen=True)
class Level:
    torque_nm: float
    mean_table_speed_rpm: float
    regime: str


def _just_above(levels: list[Level], regime: str) -> Boundary:
    levels = sorted(levels, key=lambda v: v.torque_nm)
    if not levels:
        return Boundary(None, None, "no levels")
    lo, hi = levels[0].torque_nm, levels[-1].torque_nm
    marked = [i for i, v in enumerate(levels) if v.regime == regime]
    if not marked:
        return Boundary(None, None, f"no level is {regime} in {lo:.0f}-{hi:.0f} N·m; "
                        "extend the range down")
    top = marked[-1]
    if top == len(levels) - 1:
        return Boundary(None, None, f"the top level of the range ({hi:.0f} N·m) is {regime}; "
                        f"extend the range up")
    above = levels[top + 1]
    return Boundary(above.mean_table_speed_rpm, above.torque_nm)


def critical_speed(levels: list[Level]) -> Boundary:
    """Lowest mean speed without stick-slip, just above the highest stick-slip torque."""
    return _just_above(levels, "stick_slip")


def minimum_speed(levels: list[Level]) -> Boundary:
    """Lowest mean speed that still rotates, just above the highest torque that stops."""
    return _just_above(levels, "stopped")
