"""The ``cvxupdate`` command."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .._version import __version__
from ..errors import CvxUpdateError
from ..paper.compare import compare_methods, format_comparison
from ..paper.incomplete import format_incomplete, incomplete_comparison
from ..paper.report import format_bounded, format_report, format_summary
from ..paper.tables import bounded_comparison, reproduce
from ..solvers._solve import METHODS
from ._runner import check_problem, run_problem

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
    compare = commands.add_parser(
        "compare",
        help="compare the submatrix method with its peers on a built-in problem",
        description=(
            "Run the submatrix method, White-Maytum, Kabe, Baruch, Berman-Nagy and iterative sensitivity "
            "updating on a built-in problem's data sets; print each one's parameter and stiffness error, "
            "consistency, new nonzeros, frequency errors and wall time."
        ),
    )
    compare.add_argument("--problem", default="kabe_8dof", help="built-in problem (default: kabe_8dof)")
    compare.add_argument("--repeats", type=int, default=3, help="runs per method; the best time is kept")
    run = commands.add_parser(
        "run",
        help="update a model from a TOML problem file; write result.json, report.md and plots",
        description=(
            "Read the problem file (matrices, modes, groups, method), update the model, print the "
            "frequencies, MAC and parameter tables, and write result.json, report.md and PNG plots."
        ),
    )
    run.add_argument("problem", help="the TOML problem file")
    run.add_argument(
        "--out",
        help="output folder, anywhere (default: [output] dir, a folder inside the problem's folder, "
        "else <problem>-results beside the file); files of an earlier run there are replaced, and said so",
    )
    run.add_argument("--no-plots", action="store_true", help="do not write the PNG plots")
    check = commands.add_parser(
        "check",
        help="validate a TOML problem file and diagnose identifiability without solving",
        description="Read and check every file the problem names and tell whether the data identify every group. "
        "Exits with status 1 if they do not.",
    )
    check.add_argument("problem", help="the TOML problem file")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "paper":
            return _paper(args)
        if args.command == "compare":
            return _compare(args.problem, args.repeats)
        if args.command == "run":
            return _run(args)
        if args.command == "check":
            return _check(args)
    except CvxUpdateError as exc:
        print(f"cvxupdate: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `cvxupdate paper | head`: the reader left; stop quietly
        sys.stderr.close()
        return 0
    except OSError as exc:  # an output that cannot be written (disk full, a file-size limit, permissions)
        print(f"cvxupdate: error: {exc.strerror or exc}", file=sys.stderr)
        return 2
    return 2  # pragma: no cover - argparse rejects unknown commands


def _paper(args: argparse.Namespace) -> int:
    tables = reproduce(method=args.method)
    cases = bounded_comparison()
    if args.summary:
        print(format_summary(tables) + "\n\n" + format_bounded(cases))
    else:
        print(format_report(tables, cases), end="")

    print("\n" + format_incomplete(incomplete_comparison(method=args.method)))
    print()
    _compare("kabe_8dof", 2)
    return 0 if all(table.ok for table in tables) else 1


def _compare(problem: str, repeats: int) -> int:
    print(format_comparison(compare_methods(problem, repeats=repeats), problem))
    return 0


def _run(args: argparse.Namespace) -> int:
    outcome = run_problem(args.problem, args.out, plots=False if args.no_plots else None)
    print(outcome.summary, end="")
    if outcome.plots_skipped:
        print(f"plots skipped: {outcome.plots_skipped}")
    print("wrote " + ", ".join(str(path) for path in outcome.files.values()))
    if outcome.replaced:
        print("replaced the previous run's " + ", ".join(path.name for path in outcome.replaced))
    if outcome.stale:
        print("left from an earlier run (not written by this one): " + ", ".join(path.name for path in outcome.stale))
    return 0


def _check(args: argparse.Namespace) -> int:
    outcome = check_problem(args.problem)
    print(outcome.text, end="")
    return 0 if outcome.identifiable else 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
