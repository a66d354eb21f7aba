"""``drill-twin evaluate``: controllers scored over scenarios on the lockstep rig.

Plain Python (no rclpy): :mod:`~drill_twin.evaluate.plan` (controllers, scenario files),
:mod:`~drill_twin.evaluate.outcome` (a run's series and its scorecard),
:mod:`~drill_twin.evaluate.tables` (``scorecard.csv``/``.md``),
:mod:`~drill_twin.evaluate.figures`, :mod:`~drill_twin.evaluate.session` (check, run,
write), :mod:`~drill_twin.evaluate.pool` (worker processes) and
:mod:`~drill_twin.evaluate.external` (a user's controller process). In the worker processes
only: :mod:`~drill_twin.evaluate.worker` and :mod:`~drill_twin.evaluate.rig_run` (rclpy).
Metrics and ranking: docs/scorecard.md.
"""
