"""The ``cvxupdate`` command."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from . import __version__
from .errors import CvxUpdateError
from .solvers import METHODS

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="cvxupdate",
        description="Stiffness matrix correction from modal test data (the submatrix method).",
    )
    parser.add_argument("--version", action="version", version=f"cvxupdate {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)
    paper = commands.add_parser(
        "paper",
        help="reproduce the paper's Tables 1, 2, 6-11 and compare bounded with unbounded fits",
        description=(
            "Recompute the paper's tables, print every printed cell beside the computed value and "
            "the largest deviation per table, then compare the unbounded fit with the bounded one. "
            "Exits with status 1 if a cell is outside its tolerance."
        ),
    )
    paper.add_argument(
        "--method", choices=METHODS, default="normal", help="solve method for the tables (default: normal)"
    )
    paper.add_argument(
        "--summary", action="store_true", help="print only the per-table summary and the bounded comparison"
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "paper":
            return _paper(args)
    except CvxUpdateError as exc:
        print(f"cvxupdate: error: {exc}", file=sys.stderr)
        return 2
    return 2  # pragma: no cover - argparse rejects unknown commands


def _paper(args: argparse.Namespace) -> int:
    from .paper import bounded_comparison, format_report, reproduce
    from .paper.report import format_bounded, format_summary

    tables = reproduce(method=args.method)
    cases = bounded_comparison()
    if args.summary:
        print(format_summary(tables) + "\n\n" + format_bounded(cases))
    else:
        print(format_report(tables, cases), end="")
    from .paper.incomplete import format_incomplete, incomplete_comparison

    print("\n" + format_incomplete(incomplete_comparison(method=args.method)))
    return 0 if all(table.ok for table in tables) else 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
