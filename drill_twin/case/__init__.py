"""Case parameters: the YAML schema, the strict loader and the derived constants."""

from drill_twin.case.derived import Case, load_case
from drill_twin.case.errors import CaseError
from drill_twin.case.loader import case_path, shipped_cases
from drill_twin.case.schema import case_keys

__all__ = ["Case", "CaseError", "case_keys", "case_path", "load_case", "shipped_cases"]
