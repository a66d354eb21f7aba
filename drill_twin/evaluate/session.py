"""An evaluation from start to end: check everything, run the jobs, write the scorecard.

:func:`prepare` loads the scenarios, builds and checks every run's
:class:`~drill_twin.rig.RigConfig` and the output folder before anything runs
(:class:`~drill_twin.evaluate.plan.PlanError` or the core's ValueErrors otherwise);
:func:`execute` runs the jobs (the built-in laws through the offline core,
:mod:`drill_twin.evaluate.offline`, on a process pool; the rig runs on the workers,
:mod:`drill_twin.evaluate.pool`; or all of them on a Dask cluster,
:mod:`drill_twin.evaluate.cluster`) and returns the outcomes; :func:`write_outputs` scores
them (:func:`board`: verdicts, places, PI ratios) and writes ``scorecard.csv``,
``scorecard.md``, ``figures/<scenario>.png`` and ``comparison.png``. The recordings are
``runs/<controller>__<scenario>.mcap``, the logs ``logs/``.

One evaluation at a time writes a folder: :func:`prepare` locks it (``flock`` on
``.drill_twin_evaluate.lock`` in it, which names the holder's pid and host; a second
evaluation is refused with that on one line). Everything is written to a staging folder
inside it (``.partial-<pid>/``) and :func:`publish` moves it into place once complete, over
the old outputs, so the folder holds one whole evaluation: the old one until the new one is
written (an interrupted or failed evaluation leaves the old one as it was), then the new.
"""

from __future__ import annotations

import os
import shutil
import socket
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

from drill_twin.evaluate.outcome import RunOutcome, score_outcome, trace
from drill_twin.evaluate.plan import PlanError, slug

SUBDIRS = ("runs", "figures", "logs")
OWN_FILES = {"runs": ".mcap", "figures": ".png", "logs": ".log"}
TOP_FILES = ("scorecard.csv", "figures", "comparison.png", "scorecard.md")   # in this order
LOCK_NAME = ".drill_twin_evaluate.lock"
STAGING_PREFIX = ".partial-"


@dataclass
class Evaluation:
    specs: list
    scenarios: list                 # loaded Scenario objects, in the order given
    out: Path
    workers: int
    command_timeout_s: float
    start_timeout_s: float
    dt_s: float
    jobs: list = field(default_factory=list)     # one dict per run (the worker's job line)
    final: Path | None = None       # the --out folder; ``out`` is its staging folder until
    lock_fd: int | None = None      # publish() moved the outputs there
    on_rig: bool = False            # the built-in laws on the rig too (else offline)
    scheduler: str | None = None    # a Dask scheduler's address: every run on its cluster
    offline_workers: int = 1        # processes for the offline runs
    reference_jobs: list = field(default_factory=list)   # the stiff PI, where not given
    reference_label: str = "pi"     # the controller every run is compared with

    @property
    def paths(self) -> set:
        """Where the runs go: {"offline", "rig"} or a part of it."""
        return {job["path"] for job in self.jobs}

    @property
    def labels(self) -> list[str]:
        return [s.label for s in self.specs]

    @property
    def names(self) -> list[str]:
        return [s.name for s in self.scenarios]


def check_out_dir(out, overwrite: bool) -> Path:
    """An empty (or, with ``overwrite``, any) writable folder, created if missing; our own
    old outputs in it are removed when overwriting."""
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise PlanError(f"--out {out}: exists and is not a folder")
    if p.is_dir() and any(f.name != LOCK_NAME for f in p.iterdir()) and not overwrite:
        raise PlanError(f"--out {out}: the folder is not empty; pass --overwrite to replace "
                        f"its scorecard")
    try:
        p.mkdir(parents=True, exist_ok=True)
        for sub in SUBDIRS:
            (p / sub).mkdir(exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=p / "runs", prefix=".write_probe_")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise PlanError(f"--out {out}: cannot write there ({exc.strerror or exc})") from None
    return p


def lock_out_dir(p: Path) -> int:
    """Hold ``p`` for this evaluation (the file descriptor of its lock; released when the
    process ends); PlanError naming the other evaluation if one holds it."""
    import fcntl

    fd = os.open(p / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 200, 0).decode(errors="replace").split()
        os.close(fd)
        who = f"pid {holder[0]} on {holder[1]}" if len(holder) >= 2 else "another process"
        raise PlanError(f"--out {p}: another evaluation ({who}) is writing there; wait for it "
                        f"to end or choose another folder") from None
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()} {socket.gethostname()}\n".encode(), 0)
    return fd


def staging_dir(p: Path) -> Path:
    """A fresh staging folder in ``p`` (a left-over of a killed evaluation is removed: the
    lock says no one else is writing)."""
    for old in p.glob(STAGING_PREFIX + "*"):
        shutil.rmtree(old, ignore_errors=True)
    stage = p / f"{STAGING_PREFIX}{os.getpid()}"
    for sub in SUBDIRS:
        (stage / sub).mkdir(parents=True, exist_ok=True)
    return stage


def publish(ev: "Evaluation") -> None:
    """Move the staged evaluation into ``ev.final``: each file over the old one, the old
    outputs the new one has not replaced removed, the scorecard last; then ``ev.out`` is the
    folder itself."""
    stage, final = ev.out, ev.final
    fresh = {sub: {f.name for f in (stage / sub).iterdir()} for sub in SUBDIRS}
    for sub in ("runs", "logs", "figures"):
        (final / sub).mkdir(exist_ok=True)
        for f in sorted((stage / sub).iterdir()):
            os.replace(f, final / sub / f.name)
        for f in (final / sub).iterdir():
            if f.is_file() and f.suffix == OWN_FILES[sub] and f.name not in fresh[sub]:
                f.unlink()
    for name in TOP_FILES:
        if name != "figures" and (stage / name).exists():
            os.replace(stage / name, final / name)
    shutil.rmtree(stage, ignore_errors=True)
    ev.out = final


def discard(ev: "Evaluation") -> None:
    """An evaluation that did not finish: its staging folder goes, the old outputs stay."""
    if ev.final is not None and ev.out != ev.final:
        shutil.rmtree(ev.out, ignore_errors=True)
        ev.out = ev.final


def prepare(specs, scenario_files, out, overwrite: bool, workers: int,
            command_timeout_s: float, start_timeout_s: float, on_rig: bool = False,
            scheduler: str | None = None, offline_workers: int | None = None) -> Evaluation:
    """Everything checked before any run (one-line errors: PlanError, ScenarioError,
    ParamError, CaseError, DtError). A built-in law runs through the offline core unless
    ``on_rig``; a user's command always on the rig."""
    from drill_twin.evaluate.plan import job_config
    from drill_twin.scenario import load_scenario

    if workers < 1:
        raise PlanError(f"--workers must be >= 1, got {workers}")
    scenarios = [load_scenario(f) for f in scenario_files]
    if not scenarios:
        raise PlanError("--scenarios: no scenario files given")
    seen = {}
    for f, sc in zip(scenario_files, scenarios):
        if slug(sc.name) in seen:
            raise PlanError(f"two scenarios are named {sc.name!r} ({seen[slug(sc.name)]} and "
                            f"{f}); scenario names must be unique")
        seen[slug(sc.name)] = f
    ev = Evaluation(list(specs), scenarios, Path(out), workers, command_timeout_s,
                    start_timeout_s, 0.0, on_rig=on_rig, scheduler=scheduler,
                    offline_workers=workers if offline_workers is None else offline_workers)
    for spec in specs:
        for sc in scenarios:
            name = f"{spec.slug}__{slug(sc.name)}"
            job = {"index": len(ev.jobs), "controller": spec.to_dict(),
                   "scenario": str(Path(sc.source).resolve()), "scenario_name": sc.name,
                   "duration_s": float(sc.duration_s), "command_timeout_s": command_timeout_s,
                   "start_timeout_s": start_timeout_s, "name": name,
                   "path": "rig" if spec.external or on_rig else "offline",
                   "record": str((Path(out) / "runs" / f"{name}.mcap").resolve())
                   if spec.external or on_rig else None}
            if sc.autodriller is not None and spec.external:
                raise PlanError(f"{spec.label} on {sc.name}: the scenario's autodriller is "
                                f"run by the built-in controller node; a command of yours "
                                f"would have to answer the hoist itself: score the built-in "
                                f"laws on it")
            cfg = job_config(job)
            cfg.record = None          # the folder is checked below, as a whole
            try:
                cfg.check()
            except ValueError as exc:
                raise PlanError(f"{spec.label} on {sc.name}: {exc}") from None
            ev.dt_s = cfg.dt_s
            ev.jobs.append(job)
    _add_reference(ev)
    final = check_out_dir(out, overwrite)
    ev.lock_fd = lock_out_dir(final)
    ev.final, ev.out = final, staging_dir(final)
    for job in ev.jobs:
        if job["record"] is not None:         # a rig run's recording (offline runs: none)
            job["record"] = str((ev.out / "runs" / f"{job['name']}.mcap").resolve())
        job["log"] = str((ev.out / "logs" / f"{job['name']}.log").resolve())
        job["controller_log"] = str((ev.out / "logs" / f"{job['name']}.controller.log")
                                    .resolve())
    return ev


def _add_reference(ev: Evaluation) -> None:
    """The driller's stiff PI on every scenario, the runs' reference: the controller ``pi``
    when it is given with its default gains, else a run of it offline that is scored for the
    ratios only (not ranked, not listed)."""
    from drill_twin.evaluate.board import REFERENCE_LAW
    from drill_twin.evaluate.plan import ControllerSpec

    given = [s for s in ev.specs if s.law == REFERENCE_LAW and not s.gains]
    if given:
        ev.reference_label = given[0].label
        return
    spec = ControllerSpec(f"{REFERENCE_LAW} (reference)", REFERENCE_LAW)
    ev.reference_label = spec.label
    for sc in ev.scenarios:
        ev.reference_jobs.append(
            {"index": len(ev.jobs) + len(ev.reference_jobs), "controller": spec.to_dict(),
             "scenario": str(Path(sc.source).resolve()), "scenario_name": sc.name,
             "duration_s": float(sc.duration_s), "command_timeout_s": ev.command_timeout_s,
             "start_timeout_s": ev.start_timeout_s, "name": f"reference__{slug(sc.name)}",
             "path": "offline", "record": None})


def figure_path(ev: Evaluation, scenario) -> Path:
    return ev.out / "figures" / f"{slug(scenario.name)}.png"


def draw_figure(ev: Evaluation, scenario, outcomes: dict) -> Path:
    """The scenario's figure, every controller's run overlaid."""
    from drill_twin.evaluate import figures

    path = figure_path(ev, scenario)
    figures.scenario_figure(path, scenario, trace(scenario, ev.dt_s),
                            [(label, outcomes[(label, scenario.name)]) for label in ev.labels])
    return path


def execute(ev: Evaluation, report=None, figures: bool = True) -> dict:
    """Run every job; ``{(controller, scenario): RunOutcome}``. ``report(i, n, outcome)``
    after each run. With ``figures``, a scenario's figure is drawn as soon as its last run
    is in, while the other runs go on. Without rig runs, the offline runs (the built-in
    laws', the reference's) go to the offline pool; with rig runs, all go to the rig's
    workers, the offline ones after the rig's (they then fill the cores as the rig runs
    end, where a phase of their own before the rig's left a core idle behind its longest
    run); with a scheduler all go to the Dask cluster."""
    outcomes: dict = {}
    by_name = {sc.name: sc for sc in ev.scenarios}

    def keep(outcome):
        if outcome.recording and not Path(outcome.recording).exists():
            outcome = replace(outcome, recording=None)
        outcomes[(outcome.controller, outcome.scenario)] = outcome
        if outcome.controller not in ev.labels:         # a reference run: scored only
            return
        if report is not None:
            report(sum(c in ev.labels for c, _ in outcomes), len(ev.jobs), outcome)
        if figures and all((label, outcome.scenario) in outcomes for label in ev.labels):
            draw_figure(ev, by_name[outcome.scenario], outcomes)

    if ev.scheduler is not None:
        from drill_twin.evaluate.cluster import run_on_cluster

        run_on_cluster(ev, keep)
        return outcomes
    offline = [job for job in ev.jobs if job["path"] == "offline"] + ev.reference_jobs
    rig = [job for job in ev.jobs if job["path"] == "rig"]
    if rig:
        _run_rig(ev, rig + offline, keep)       # in the workers' order (pool.run_order)
    elif offline:
        from drill_twin.evaluate.offline import run_offline
        from drill_twin.sweep.executor import run_tasks

        run_tasks(run_offline, sorted(offline, key=lambda job: -job["duration_s"]),
                  lambda _i, outcome: keep(outcome), workers=ev.offline_workers)
    return outcomes


def _run_rig(ev: Evaluation, jobs: list, keep) -> None:
    from drill_twin.evaluate.pool import run_jobs

    with tempfile.TemporaryDirectory(prefix="drill_twin_evaluate_") as tmp:
        for job in jobs:
            job["outcome"] = str(Path(tmp) / f"{job['index']}.npz")
            job.setdefault("log", str((ev.out / "logs" / f"{job['name']}.log").resolve()))

        def done(job):
            keep(RunOutcome.load(job["outcome"]))

        def lost(job, reason):
            keep(RunOutcome.failed(job["controller"]["label"], job["scenario_name"], reason))

        run_jobs(jobs, ev.workers, done, lost, ev.out / "logs")


def scorecards(ev: Evaluation, outcomes: dict) -> dict:
    """``{controller: {scenario: Scorecard or None (failed)}}``."""
    return {label: {sc.name: score_outcome(outcomes[(label, sc.name)], sc, ev.dt_s)
                    for sc in ev.scenarios} for label in ev.labels}


def board(ev: Evaluation, outcomes: dict, cards: dict):
    """The verdicts, places and PI ratios of the runs
    (:class:`~drill_twin.evaluate.board.Board`)."""
    from drill_twin.evaluate.board import make_board

    ref = ev.reference_label
    reference = {sc.name: score_outcome(outcomes[(ref, sc.name)], sc, ev.dt_s)
                 if (ref, sc.name) in outcomes else None for sc in ev.scenarios}
    return make_board(ev.labels, ev.scenarios, cards, reference)


def write_outputs(ev: Evaluation, outcomes: dict, cards: dict) -> list[Path]:
    """Write the scorecard files (and the scenario figures :func:`execute` did not draw)
    of the scored runs; the paths written."""
    from drill_twin.evaluate import figures, tables
    from drill_twin.files.atomic import write_text

    b = board(ev, outcomes, cards)
    written = []
    csv_path = ev.out / "scorecard.csv"
    write_text(csv_path, tables.csv_text(b, outcomes))
    written.append(csv_path)
    fig_paths = {}
    for sc in ev.scenarios:
        path = figure_path(ev, sc)
        if not path.exists():
            draw_figure(ev, sc, outcomes)
        fig_paths[sc.name] = f"figures/{path.name}"
        written.append(path)
    comparison = ev.out / "comparison.png"
    figures.comparison_figure(comparison, b)
    written.append(comparison)
    md = ev.out / "scorecard.md"
    write_text(md, tables.markdown_text(ev.specs, ev.scenarios, outcomes, b, fig_paths,
                                        "comparison.png", ev.paths))
    written.insert(0, md)
    return written


def ranking_lines(ev: Evaluation, outcomes: dict, cards: dict) -> list[str]:
    return [f"{r.position}. {r.controller}: drilled {r.drilled} of {r.runs} scenario(s), "
            f"mean place {r.mean_position:.2f}"
            + (f", {r.failed_runs} failed run(s)" if r.failed_runs else "")
            for r in board(ev, outcomes, cards).ranking]
