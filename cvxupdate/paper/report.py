"""Plain-text report of the paper reproduction (what ``cvxupdate paper`` prints)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .tables import BoundedCase, TableComparison, printed_decimals

__all__ = ["format_bounded", "format_report", "format_summary", "format_table"]

#: Column groups per printed block, so that every line fits a terminal.
COLUMNS_PER_BLOCK = 4


def format_table(table: TableComparison) -> str:
    """Every cell of one table: paper value, computed value, per column."""
    lines = [f"{table.name}: {table.title}", f"  tolerance: {table.rule}"]
    columns = table.columns()
    rows = list(dict.fromkeys(cell.row for cell in table.cells))
    lookup = {(cell.row, cell.column): cell for cell in table.cells}
    for start in range(0, len(columns), COLUMNS_PER_BLOCK):
        block = columns[start : start + COLUMNS_PER_BLOCK]
        lines.append("")
        lines.append(f"  {'':8}" + "".join(f"{name:>22}" for name in block))
        lines.append(f"  {'':8}" + "".join(f"{'paper':>11}{'computed':>11}" for _ in block))
        for row in rows:
            parts = []
            for column in block:
                cell = lookup.get((row, column))
                if cell is None:
                    parts.append(" " * 22)
                else:
                    flag = " " if cell.ok else "*"
                    parts.append(f"{cell.printed:>11}{cell.computed:>10.{printed_decimals(cell.printed) + 1}f}{flag}")
            lines.append(f"  {row:8}" + "".join(parts))
    worst = table.worst
    verdict = "all within tolerance" if table.ok else "* marks cells outside tolerance"
    lines.append("")
    lines.append(
        f"  largest deviation: {table.max_deviation:.4g} (relative {table.max_relative_deviation:.2%}); "
        f"closest to its tolerance: {worst.row} [{worst.column}] {worst.computed:.5g} vs {worst.printed} "
        f"(tolerance {worst.tolerance:.3g}); {verdict}"
    )
    return "\n".join(lines)


def format_summary(tables: Sequence[TableComparison]) -> str:
    """One line per table: cells, largest absolute and relative deviation, verdict."""
    lines = [
        "Agreement with the paper",
        f"  {'table':10}{'cells':>7}{'max |dev|':>12}{'max rel':>10}  within tolerance",
    ]
    for table in tables:
        lines.append(
            f"  {table.name:10}{len(table.cells):>7}{table.max_deviation:>12.4g}"
            f"{table.max_relative_deviation:>10.2%}  {'yes' if table.ok else 'NO'}"
        )
    return "\n".join(lines)


def format_bounded(cases: Sequence[BoundedCase]) -> str:
    """Unbounded (normal equations) against bounded (cvxpy, theta >= 0) fits."""
    first = cases[0]
    # Both fits of every case are submatrix updates (normal equations, cvxpy): they have a model and theta.
    assert first.unbounded.model is not None, "the unbounded fit has an updated model"
    names = first.unbounded.model.names
    lines = [
        f"Bounded vs unbounded: Kabe's {first.label} mode fit, theta >= 0 (cvxpy + Clarabel)",
        f"  {'group':6}{'exact':>10}{'unbounded':>12}{'bounded':>12}  active",
    ]
    first_unbounded, first_bounded = first.unbounded.theta, first.bounded.theta
    assert first_unbounded is not None and first_bounded is not None, "both fits have group values"
    for j, name in enumerate(names):
        active = {-1: "lower", 1: "upper"}.get(int(first.bounded.active_bounds[j]), "")
        lines.append(f"  {name:6}{first.exact[j]:>10.4g}{first_unbounded[j]:>12.4f}{first_bounded[j]:>12.4f}  {active}")
    lines += [
        "",
        f"  {'data':8}{'min theta (unb.)':>17}{'realizable':>12}{'active':>8}"
        f"{'||Ls-r|| unb.':>15}{'bounded':>10}{'err unb.':>10}{'err bnd.':>10}",
    ]
    for case in cases:
        unbounded, bounded = case.unbounded.theta, case.bounded.theta
        assert unbounded is not None and bounded is not None, "both fits have group values"
        realizable = bool(np.all(unbounded >= 0))
        lines.append(
            f"  {case.label:8}{unbounded.min():>17.4f}{'yes' if realizable else 'no':>12}"
            f"{int(np.count_nonzero(case.bounded.active_bounds)):>8}"
            f"{case.unbounded.residual_norm:>15.4g}{case.bounded.residual_norm:>10.4g}"
            f"{_error(unbounded, case.exact):>10.2%}{_error(bounded, case.exact):>10.2%}"
        )
    lines.append("  err: ||theta - theta_exact|| / ||theta_exact||")
    return "\n".join(lines)


def format_report(tables: Sequence[TableComparison], cases: Sequence[BoundedCase]) -> str:
    """The whole report: every table, the summary, then the bounded comparison."""
    rule = "=" * 100
    parts = [format_table(table) for table in tables]
    return f"\n{rule}\n".join([*parts, format_summary(tables), format_bounded(cases)]) + "\n"


def _error(theta: np.ndarray, exact: np.ndarray) -> float:
    return float(np.linalg.norm(theta - exact) / np.linalg.norm(exact))
