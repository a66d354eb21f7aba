"""What an evaluation runs: the controllers, the scenarios and their jobs (plain Python).

A controller is a built-in law with optional gain overrides (``pi``, ``pi:kp=6000``) or a
command that starts the user's own node (``--controller-cmd "python3 my_ctl.py"``, optionally
named: ``"mine=python3 my_ctl.py"``). Every pair (controller, scenario) is one run on the lockstep
rig. Everything here is checked before any run starts; errors are :class:`PlanError`
(one line, the CLI's exit 2).
"""

from __future__ import annotations

import re
import shlex
import shutil
from dataclasses import dataclass
from pathlib import Path

from drill_twin.control import LAWS

# the short names of the rig's gain options (drill-twin rig --kp ...) and the gains they set
GAIN_FLAGS = {"kp": "kp_nm_s_rad", "ki": "ki_nm_rad", "impedance": "impedance_nm_s_rad",
              "torque-filter": "torque_filter_s", "table-torque": "table_torque_nm"}
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_.+-]*$")


class PlanError(ValueError):
    """A bad controller, scenario or job set (one line)."""


def slug(text: str) -> str:
    """``text`` as a file-name part (controllers' labels, scenarios' names)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_.") or "unnamed"


@dataclass(frozen=True)
class ControllerSpec:
    """One controller of the scorecard: ``law`` (built in) with ``gains`` (SI, by gain name),
    or ``command`` (argv of the user's node). ``label`` names it in the scorecard."""

    label: str
    law: str | None = None
    gains: tuple[tuple[str, float], ...] = ()
    command: tuple[str, ...] | None = None

    @property
    def external(self) -> bool:
        return self.command is not None

    @property
    def slug(self) -> str:
        """The label as a file-name part."""
        return slug(self.label)

    def describe(self) -> str:
        if self.external:
            return f"{self.label}: command `{shlex.join(self.command)}`"
        gains = ", ".join(f"{k} = {v:g}" for k, v in self.gains)
        return f"{self.label}: built-in {self.law}" + (f" ({gains})" if gains else "")

    def to_dict(self) -> dict:
        return {"label": self.label, "law": self.law, "gains": [list(g) for g in self.gains],
                "command": None if self.command is None else list(self.command)}

    @classmethod
    def from_dict(cls, d: dict) -> "ControllerSpec":
        return cls(d["label"], d["law"], tuple((k, float(v)) for k, v in d["gains"]),
                   None if d["command"] is None else tuple(d["command"]))


def _gain_name(key: str, law: str, where: str) -> str:
    name = GAIN_FLAGS.get(key, key)
    allowed = LAWS[law].gain_names
    if name not in allowed:
        known = ", ".join(k for k, v in GAIN_FLAGS.items() if v in allowed) or "none"
        raise PlanError(f"{where}: {law} has no gain {key!r} (its gains: {known})")
    return name


def _number(text: str, where: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise PlanError(f"{where}: {text!r} is not a number") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise PlanError(f"{where}: {text!r} is not a finite number")
    return value


def builtin(text: str, shared_gains: dict | None = None) -> ControllerSpec:
    """``LAW`` or ``LAW:GAIN=X[,GAIN=X...]`` (GAIN: kp, ki, impedance, torque-filter,
    table-torque, or the gain's full name). ``shared_gains`` ({gain name: value}, from the
    rig-style options ``--kp`` ...) apply where the law has the gain; the law's own list
    wins."""
    where = f"--controller {text}"
    law, _, rest = text.partition(":")
    if law not in LAWS:
        raise PlanError(f"{where}: unknown law {law!r}; choose one of {', '.join(LAWS)}")
    gains = {k: v for k, v in (shared_gains or {}).items() if k in LAWS[law].gain_names}
    if rest:
        for item in rest.split(","):
            key, eq, value = item.partition("=")
            if not eq:
                raise PlanError(f"{where}: write gains as GAIN=X, got {item!r}")
            gains[_gain_name(key.strip(), law, where)] = _number(value.strip(), where)
    label = law if not rest else f"{law}:{rest.replace(' ', '')}"
    return ControllerSpec(label, law, tuple(sorted(gains.items())))


def external(text: str) -> ControllerSpec:
    """``CMD`` or ``NAME=CMD``: the program must exist (on PATH or as a path). The label is
    NAME, else the stem of the first ``.py`` argument, else the program's name."""
    where = f"--controller-cmd {text!r}"
    name, eq, rest = text.partition("=")
    label = None
    if eq and _NAME.match(name.strip()) and " " not in name.strip():
        label, text = name.strip(), rest
    try:
        argv = tuple(shlex.split(text))
    except ValueError as exc:
        raise PlanError(f"{where}: {exc}") from None
    if not argv:
        raise PlanError(f"{where}: the command is empty")
    if shutil.which(argv[0]) is None:
        raise PlanError(f"{where}: program {argv[0]!r} not found (not on PATH, or not "
                        f"executable)")
    for arg in argv[1:]:
        if arg.endswith(".py") and not Path(arg).is_file():
            raise PlanError(f"{where}: no such file {arg!r}")
    if label is None:
        script = next((a for a in argv[1:] if a.endswith(".py")), None)
        label = Path(script).stem if script else Path(argv[0]).name
    return ControllerSpec(label, command=argv)


def controllers(laws: list[str], commands: list[str], shared_gains: dict) -> list:
    """The controllers in the order given (built-in first), with unique labels; each shared
    gain must belong to at least one of the built-in laws."""
    specs = [builtin(t, shared_gains) for t in laws] + [external(t) for t in commands]
    if not specs:
        raise PlanError("give at least one --controller LAW or --controller-cmd CMD")
    for gain in shared_gains:
        if not any(s.law and gain in LAWS[s.law].gain_names for s in specs):
            flag = next(k for k, v in GAIN_FLAGS.items() if v == gain)
            raise PlanError(f"--{flag} applies to no controller given (it is a gain of "
                            f"{', '.join(n for n, c in LAWS.items() if gain in c.gain_names)})")
    seen = {}
    for s in specs:
        if s.label in seen or s.slug in {p.slug for p in seen.values()}:
            raise PlanError(f"two controllers are named {s.label!r}; name a command "
                            f"NAME=CMD or give different gains")
        seen[s.label] = s
    return specs


def scenario_files(items: list[str]) -> list[Path]:
    """Scenario files from ``--scenarios`` (folders: their ``*.yaml``, sorted; files; shipped
    names such as ``standard/steady_60rpm``), each once."""
    from drill_twin.scenario import ScenarioError, scenario_path

    files: list[Path] = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            found = sorted(p.glob("*.yaml")) + sorted(p.glob("*.yml"))
            if not found:
                raise PlanError(f"--scenarios {item}: the folder has no .yaml files")
            files += found
        else:
            try:
                files.append(scenario_path(item))
            except ScenarioError as exc:
                raise PlanError(f"--scenarios: {exc}") from None
    unique: list[Path] = []
    for f in files:
        if f.resolve() not in {u.resolve() for u in unique}:
            unique.append(f)
    return unique


# --workers by default, from the cores this process may use (measured on a 2-core machine,
# docs/scorecard.md "Workers"): an offline run is one single-threaded compiled loop, so one per
# core; a lockstep rig run since the delivery cuts and the rig's Fast DDS profile keeps about
# one core busy, and two side by side on 2 cores beat one after another (the built-in pi on
# the rig 30.7 s against 52.8 s, an outside controller 94.7 s against 101.7 s), so one per
# core there too (before those cuts two side by side had been slower)
CORES_PER_RIG_RUN = 1


def default_workers(path: str, n_jobs: int, cores: int | None = None) -> int:
    """Parallel runs for ``n_jobs`` runs on ``path`` ("offline" or "rig") on ``cores`` cores
    (default: those this process may use)."""
    if cores is None:
        from drill_twin.sweep.executor import default_workers as usable_cores

        cores = usable_cores()
    per_run = 1 if path == "offline" else CORES_PER_RIG_RUN
    return max(1, min(cores // per_run, n_jobs))


def job_config(job: dict):
    """The :class:`~drill_twin.rig.RigConfig` of a job (the parent checked it already)."""
    from drill_twin.rig import RigConfig

    spec = ControllerSpec.from_dict(job["controller"])
    options = dict(record=job["record"], overwrite=True,
                   command_timeout_s=job["command_timeout_s"])
    if spec.external:      # no controller node runs; the config still names a law to check
        options.update(controller="pi")
    else:
        options.update(controller=spec.law, gains=dict(spec.gains))
    return RigConfig.from_scenario(job["scenario"], **options)
