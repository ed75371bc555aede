"""Recompute the paper's tables and set every printed cell beside its computed value."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .. import problems
from ..modal._modal_data import ModalData
from ..modal._normal_modes import normal_modes
from ..reduction._guyan import guyan
from ..result import UpdateResult
from ..updating._update import update
from . import reference

__all__ = [
    "BoundedCase",
    "Cell",
    "TableComparison",
    "bounded_comparison",
    "printed_decimals",
    "printed_tolerance",
    "reproduce",
]

#: Relative tolerances NOTES.md gives for Problem 2: the paper's corrupted
#: Guyan TAM differs from a recomputation from the stated inputs, and with it
#: the adjusted coefficients (Table 10, about 3 %) and frequencies (Table 11, about 1 %).
TABLE_10_RTOL = 0.03
TABLE_11_RTOL = 0.01

GROUPS = problems.GROUP_NAMES
COEFFICIENT_LABELS = tuple(f"({i},{j})" for i, j in reference.COEFFICIENTS)


@dataclass(frozen=True)
class Cell:
    """One printed value of a table and the value computed for it."""

    row: str
    column: str
    printed: str
    computed: float
    tolerance: float

    @property
    def paper(self) -> float:
        """The printed value as a number."""
        return float(self.printed)

    @property
    def deviation(self) -> float:
        """``computed - paper``."""
        return self.computed - self.paper

    @property
    def ok(self) -> bool:
        """True when ``|computed - paper| <= tolerance``."""
        return abs(self.deviation) <= self.tolerance


@dataclass(frozen=True)
class TableComparison:
    """All the cells of one table, with the rule their tolerance follows."""

    name: str
    title: str
    cells: tuple[Cell, ...]
    rule: str

    @property
    def worst(self) -> Cell:
        """The cell with the largest deviation relative to its tolerance."""
        return max(self.cells, key=lambda cell: abs(cell.deviation) / cell.tolerance)

    @property
    def max_deviation(self) -> float:
        """The largest ``|computed - paper|`` over the table."""
        return max(abs(cell.deviation) for cell in self.cells)

    @property
    def max_relative_deviation(self) -> float:
        """The largest ``|computed - paper| / |paper|`` over the nonzero printed cells."""
        return max(abs(cell.deviation) / abs(cell.paper) for cell in self.cells if cell.paper != 0)

    @property
    def ok(self) -> bool:
        """True when every cell is within its tolerance."""
        return all(cell.ok for cell in self.cells)

    def columns(self) -> list[str]:
        """Column names in order of appearance."""
        return list(dict.fromkeys(cell.column for cell in self.cells))


@dataclass(frozen=True)
class BoundedCase:
    """The same data solved without bounds (Eq. 22) and with ``theta >= 0`` (cvxpy)."""

    label: str
    unbounded: UpdateResult
    bounded: UpdateResult
    exact: np.ndarray


def printed_tolerance(printed: str) -> float:
    """Half a unit in the last printed digit: the tolerance a printed value holds.

    ``"-2.5"`` holds 0.05, ``"-1.77"`` 0.005, ``"45"`` 0.5. A tiny slack covers
    binary round-off in the computed value.
    """
    return 0.5 * 10.0 ** -printed_decimals(printed) * (1 + 1e-9)


def printed_decimals(printed: str) -> int:
    """How many decimals a printed value shows: ``"-1.77"`` shows 2."""
    return len(printed.split(".")[1]) if "." in printed else 0


def reproduce(method: str = "normal") -> tuple[TableComparison, ...]:
    """Recompute Tables 1, 2, 6, 7, 8, 9, 10 and 11 with the given solve method.

    Returns
    -------
    tuple of TableComparison
        One per table, every printed cell of the present method beside the
        computed value. Tables 1-9 hold the printed digits; Tables 10 and 11
        hold the tolerances of ``TABLE_10_RTOL`` / ``TABLE_11_RTOL`` where the
        paper's inputs cannot be recovered exactly (see ``rule``).
    """
    kabe = problems.kabe_8dof()
    return (*_problem_1_tables(kabe, method), *_problem_2_tables(problems.kabe_tam(), method))


def bounded_comparison() -> tuple[BoundedCase, ...]:
    """Solve each of Kabe's imperfect data sets unbounded and with ``theta >= 0``.

    The one-simulated-mode fit is the paper's example of a physically
    unrealizable result (k6 = -2.5, Table 8); with the bound, k6 stays at 0.
    """
    kabe = problems.kabe_8dof()
    cases = []
    for label, data in _imperfect_data(kabe):
        cases.append(
            BoundedCase(
                label=label,
                unbounded=update(kabe.model, data, method="normal"),
                bounded=update(kabe.model, data, method="cvxpy", bounds=(0.0, None)),
                exact=kabe.exact_theta,
            )
        )
    return tuple(cases)


def _imperfect_data(kabe: problems.PaperProblem) -> list[tuple[str, ModalData]]:
    sets = []
    for kind, data in (("sim", kabe.simulated), ("orth", kabe.orthogonalized)):
        assert data is not None, "Problem 1 has simulated and orthogonalized modes"
        sets += [(f"{kind} {m}", data.select(list(range(m)))) for m in (1, 2)]
    return sets


def _theta(fit: UpdateResult) -> np.ndarray:
    """The group values of a fit: every fit here is a submatrix update, which has them."""
    assert fit.theta is not None, f"{fit.method} gave no group values"
    return fit.theta


def _s(fit: UpdateResult) -> np.ndarray:
    """The scaling factors of a fit: every fit here is a submatrix update, which has them."""
    assert fit.s is not None, f"{fit.method} gave no scaling factors"
    return fit.s


def _coefficients(stiffness) -> np.ndarray:
    dense = stiffness.toarray()
    return np.array([dense[i - 1, j - 1] for i, j in reference.COEFFICIENTS])


def _cells(
    printed_column: str,
    computed: Sequence[float] | np.ndarray,
    row_labels: Sequence[str],
    column: str | None = None,
    tolerance: Callable[[str], float] = printed_tolerance,
) -> list[Cell]:
    printed = printed_column.split()
    if len(printed) != len(computed):
        raise AssertionError(f"{len(printed)} printed values for {len(computed)} computed ones")
    return [
        Cell(row, column or "", text, float(value), tolerance(text))
        for row, text, value in zip(row_labels, printed, computed, strict=True)
    ]


def _relative(rtol: float) -> Callable[[str], float]:
    return lambda text: max(rtol * abs(float(text)), printed_tolerance(text))


def _problem_1_tables(kabe: problems.PaperProblem, method: str) -> list[TableComparison]:
    exact_fits = {m: update(kabe.model, kabe.exact_modes(m), method=method) for m in (1, 2, 3)}
    analytical_k = _coefficients(kabe.model.stiffness())
    exact_k = _coefficients(kabe.exact_model.stiffness())
    rule = "printed digits (half a unit in the last place)"

    table_1: list[Cell] = []
    table_1 += _cells(reference.TABLE_1["analytical"], analytical_k, COEFFICIENT_LABELS, "analytical")
    for m, fit in exact_fits.items():
        table_1 += _cells(
            reference.TABLE_1["corrected"],
            _coefficients(fit.stiffness),
            COEFFICIENT_LABELS,
            f"{m} exact mode(s)",
        )
    table_1 += _cells(reference.TABLE_1["exact"], exact_k, COEFFICIENT_LABELS, "exact")

    table_2: list[Cell] = _cells(reference.TABLE_2["analytical"], kabe.model.nominal, GROUPS, "analytical")
    for m, fit in exact_fits.items():
        table_2 += _cells(reference.TABLE_2["corrected"], _theta(fit), GROUPS, f"{m} exact mode(s)")
    table_2 += _cells(reference.TABLE_2["exact"], kabe.exact_theta, GROUPS, "exact")

    scaling_labels = tuple(f"s{j + 1}" for j in range(len(GROUPS)))
    table_6: list[Cell] = []
    for m, fit in exact_fits.items():
        table_6 += _cells(reference.TABLE_6["present"], _s(fit), scaling_labels, f"present, {m} exact mode(s)")

    fits = {label: update(kabe.model, data, method=method) for label, data in _imperfect_data(kabe)}
    table_7 = _cells(reference.TABLE_7["analytical"], analytical_k, COEFFICIENT_LABELS, "analytical")
    for label, fit in fits.items():
        table_7 += _cells(reference.TABLE_7[label], _coefficients(fit.stiffness), COEFFICIENT_LABELS, label)
    table_7 += _cells(reference.TABLE_7["exact"], exact_k, COEFFICIENT_LABELS, "exact")
    table_8 = [c for label, fit in fits.items() for c in _cells(reference.TABLE_8[label], _theta(fit), GROUPS, label)]
    table_9 = [
        c for label, fit in fits.items() for c in _cells(reference.TABLE_9[label], _s(fit), scaling_labels, label)
    ]
    return [
        TableComparison("Table 1", "Stiffness coefficients from exact normal modes", tuple(table_1), rule),
        TableComparison("Table 2", "Spring constants from exact normal modes", tuple(table_2), rule),
        TableComparison("Table 6", "Scaling factors, present method, exact normal modes", tuple(table_6), rule),
        TableComparison(
            "Table 7",
            "Coefficients from simulated / orthogonalized modes (present method)",
            tuple(table_7),
            rule,
        ),
        TableComparison("Table 8", "Spring constants from simulated / orthogonalized modes", tuple(table_8), rule),
        TableComparison("Table 9", "Scaling factors from simulated / orthogonalized modes", tuple(table_9), rule),
    ]


def _problem_2_tables(tam: problems.PaperProblem, method: str) -> list[TableComparison]:
    mode_sets = {"modes 1,2": [0, 1], "modes 2,3": [1, 2], "modes 1,2,3": [0, 1, 2]}
    measured = tam.exact_modes(3)
    fits = {label: update(tam.model, measured.select(modes), method=method) for label, modes in mode_sets.items()}
    dofs = tam.test_dofs

    table_10 = _cells(
        reference.TABLE_10["analytical"],
        _coefficients(tam.model.stiffness()),
        COEFFICIENT_LABELS,
        "analytical",
    )
    for label, fit in fits.items():
        table_10 += _cells(
            reference.TABLE_10[label],
            _coefficients(fit.stiffness),
            COEFFICIENT_LABELS,
            label,
            _relative(TABLE_10_RTOL),
        )
    table_10 += _cells(
        reference.TABLE_10["exact"], _coefficients(tam.exact_model.stiffness()), COEFFICIENT_LABELS, "exact"
    )

    def omega_full(model) -> np.ndarray:
        return normal_modes(model).omega

    # The TAM of the analytical model (Eq. 12-13); the corrected TAMs change only theta.
    analytical_tam = guyan(tam.model, dofs).reduced_model(tam.model)
    computed = {
        "exact, full": (omega_full(tam.exact_model), None),
        "exact, Guyan": (omega_full(guyan(tam.exact_model, dofs).reduced_model(tam.exact_model)), None),
        "corrupted, full": (omega_full(tam.model), None),
        "corrupted, Guyan": (omega_full(analytical_tam), TABLE_11_RTOL),
    }
    for label, fit in fits.items():
        computed[f"TAM, {label}"] = (omega_full(analytical_tam.with_nominal(fit.theta)), TABLE_11_RTOL)
    for label, fit in fits.items():
        computed[f"FE, {label}"] = (omega_full(fit.model), TABLE_11_RTOL)
    table_11: list[Cell] = []
    for column, (values, rtol) in computed.items():
        labels = [f"mode {i + 1}" for i in range(len(values))]
        tolerance = printed_tolerance if rtol is None else _relative(rtol)
        table_11 += _cells(reference.TABLE_11[column], values, labels, column, tolerance)
    return [
        TableComparison(
            "Table 10",
            "FE coefficients corrected through the Guyan TAM (Problem 2)",
            tuple(table_10),
            f"analytical and exact to the printed digits; corrected within {TABLE_10_RTOL:.0%} "
            "(the paper's corrupted TAM differs from a recomputation from its stated inputs)",
        ),
        TableComparison(
            "Table 11",
            "Natural frequencies, rad/s (Problem 2)",
            tuple(table_11),
            "exact full, exact Guyan and corrupted full to the printed digits; corrupted Guyan and "
            f"adjusted within {TABLE_11_RTOL:.0%} (the paper's corrupted TAM differs from a recomputation)",
        ),
    ]
