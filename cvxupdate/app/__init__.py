"""The command line and what it writes: the only stage that prints or writes report files.

Workflow:

1. :func:`main` parses ``cvxupdate paper|compare|run|check``;
2. :func:`run_problem` loads a problem file, updates, and writes
   ``result.json``, a report and, with matplotlib, :mod:`.plots`;
3. :func:`check_problem` loads and diagnoses a problem file without updating.
"""

from .._progress import progress
from . import plots
from ._cli import main
from ._report import Report, format_run_markdown, format_run_summary, make_report, result_json
from ._runner import Check, Run, check_problem, output_folder, run_problem

__all__ = [
    "Check",
    "Report",
    "Run",
    "check_problem",
    "format_run_markdown",
    "format_run_summary",
    "main",
    "make_report",
    "output_folder",
    "plots",
    "progress",
    "result_json",
    "run_problem",
]
