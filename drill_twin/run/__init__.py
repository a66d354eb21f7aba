"""How a run is set up and how it ends, in plain Python (no ROS).

* :mod:`~drill_twin.run.schema`: the one table of run and node parameters (``dt_s``,
  ``publish_rate_hz``, ``clock_mode``, ...) and the rules between them; the nodes declare
  from it, :class:`~drill_twin.rig.RigConfig` checks against it, the CLI builds its options
  from it.
* :mod:`~drill_twin.run.exits`: the exit codes of every command and node script.
"""
