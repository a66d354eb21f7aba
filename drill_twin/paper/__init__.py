"""The paper report: our critical and minimum speeds beside the paper's, its claims judged.

``drill-twin paper --out docs/paper`` (``make paper``) runs :func:`run_case` for the three
case studies and writes ``comparison.md`` and its figures (:func:`write_report`).
"""

from drill_twin.paper.experiment import CaseStudy, PaperConfig, run_case

__all__ = ["CaseStudy", "PaperConfig", "run_case"]
