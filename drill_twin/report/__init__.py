"""Figures and reports (matplotlib is imported lazily inside each function).

``write_report(mcap_path, out_dir, topic="/drill/joint_states", progress=None, ...)`` writes
the run report of a recording (see :mod:`drill_twin.report.run_report`).
"""


def write_report(mcap_path, out_dir, topic: str = "/drill/joint_states", progress=None,
                 **options):
    """PNG figures and ``report.md`` of an MCAP recording; returns the Markdown path."""
    from drill_twin.report.run_report import write_report as _write

    return _write(mcap_path, out_dir, topic=topic, progress=progress, **options)
