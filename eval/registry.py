"""Every evaluation suite, registered: ``datasets`` (eval.suites) and the model suites."""

from eval import dogcode_suite  # noqa: F401  (registers dogcode-table1)
from eval.suites import SUITES

__all__ = ["SUITES"]
