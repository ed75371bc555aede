"""The paper's tables recomputed: every printed cell beside the computed value.

``cvxupdate paper`` prints :func:`format_report`; tests and examples use
:func:`reproduce` and :func:`bounded_comparison` directly.
"""

from .report import format_report
from .tables import BoundedCase, Cell, TableComparison, bounded_comparison, printed_tolerance, reproduce

__all__ = [
    "BoundedCase",
    "Cell",
    "TableComparison",
    "bounded_comparison",
    "format_report",
    "printed_tolerance",
    "reproduce",
]
