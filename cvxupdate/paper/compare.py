"""The submatrix method against its peers on one problem: accuracy, consistency, cost.

``cvxupdate compare`` prints :func:`format_comparison` of :func:`compare_methods`;
``cvxupdate paper`` appends it for Problem 1.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .. import methods, problems
from .._defaults import CONSISTENCY_RTOL, WHITE_MAYTUM_ENERGY_CUTOFF
from ..correlation._consistency import consistency
from ..correlation._energy import strain_energy_distribution
from ..correlation._orthogonality import orthogonalize
from ..correlation._pairing import pair_modes
from ..errors import CvxUpdateError, DataError
from ..modal._modal_data import ModalData
from ..modal._normal_modes import normal_modes
from ..result import UpdateResult
from ..updating._update import update

__all__ = ["PROBLEMS", "MethodRun", "compare_methods", "format_comparison"]

#: The built-in problems ``cvxupdate compare --problem`` accepts.
PROBLEMS: dict[str, Callable[[], problems.PaperProblem]] = {
    "kabe_8dof": problems.kabe_8dof,
    "kabe_tam": problems.kabe_tam,
}


@dataclass(frozen=True)
class MethodRun:
    """One method on one data set.

    Attributes
    ----------
    data, method : str
        Labels.
    result : UpdateResult or None
        None when the method cannot run on these data (see ``note``).
    seconds : float
        Best wall time of the repeats (nan when not run).
    parameter_error : float or None
        ``||theta - theta_exact|| / ||theta_exact||``; None without ``theta``.
    stiffness_error : float
        ``||K - K_exact||_F / ||K_exact||_F``.
    consistency_defect : float
        :func:`cvxupdate.consistency` defect: 0 when K is some ``K(theta)``.
    new_nonzeros : int
        Coefficients that are zero in the analytical K and not in the result.
    measured_frequency_error, frequency_error : float
        Largest ``|f - f_exact| / f_exact`` in %, over the measured modes and
        over every mode of the updated model (nan if K is indefinite).
    note : str
    """

    data: str
    method: str
    result: UpdateResult | None
    seconds: float
    parameter_error: float | None
    stiffness_error: float
    consistency_defect: float
    new_nonzeros: int
    measured_frequency_error: float
    frequency_error: float
    note: str = ""


def compare_methods(problem: str = "kabe_8dof", *, repeats: int = 3) -> tuple[MethodRun, ...]:
    """Run every method on the problem's data sets and measure each result.

    Problem 1 (``"kabe_8dof"``): exact modes 1-2, all eight exact modes,
    Kabe's simulated modes 1-2, the same made mass-orthonormal by Eq. (25),
    and Kabe's orthogonalized modes 1-2. Other problems: their exact modes
    (three, at their test DOFs).

    Methods: the submatrix method (Eq. 22) unbounded and with ``theta >= 0``
    (cvxpy), White and Maytum (measured eigenvalues paired by MAC with the
    analytical modes, groups with under 1 % strain energy left out), Kabe,
    Baruch, Berman-Nagy and iterative sensitivity updating.

    Parameters
    ----------
    problem : str, default "kabe_8dof"
        A key of :data:`PROBLEMS`.
    repeats : int, default 3
        Each method runs this many times; the best wall time is kept.

    Returns
    -------
    tuple of MethodRun

    Raises
    ------
    DataError
        On an unknown problem.
    """
    if problem not in PROBLEMS:
        raise DataError(f"unknown problem {problem!r}; choose one of {sorted(PROBLEMS)}")
    if not isinstance(repeats, int) or isinstance(repeats, bool) or repeats < 1:
        raise DataError(f"repeats must be a positive integer, got {repeats!r}")
    case = PROBLEMS[problem]()
    runs = []
    for label, data in _data_sets(case):
        for name, run in _methods(case, data):
            runs.append(_measure(case, label, name, run, data, repeats))
    return tuple(runs)


def _data_sets(case: problems.PaperProblem) -> list[tuple[str, ModalData]]:
    if case.simulated is None:
        return [("exact modes 1-3", case.exact_modes(3))]
    assert case.orthogonalized is not None, "a problem with simulated modes has Kabe's orthogonalized ones too"
    mass = case.model.mass
    symmetric = ModalData(orthogonalize(case.simulated, mass), case.simulated.eigenvalues)
    return [
        ("exact modes 1-2", case.exact_modes(2)),
        ("exact modes 1-8", case.exact_modes()),
        ("simulated modes 1-2 (Table 4)", case.simulated),
        ("simulated 1-2, Eq. 25 orthogonalized", symmetric),
        ("Kabe's orthogonalized modes 1-2 (Table 4)", case.orthogonalized),
    ]


def _methods(case: problems.PaperProblem, data: ModalData) -> list[tuple[str, Callable[[], UpdateResult]]]:
    model = case.model
    return [
        ("submatrix (Eq. 22)", lambda: update(model, data)),
        ("submatrix, theta >= 0", lambda: update(model, data, method="cvxpy", bounds=(0.0, None))),
        ("White-Maytum", lambda: _white_maytum(case, data)),
        ("Kabe", lambda: methods.kabe(model, data)),
        ("Baruch", lambda: methods.baruch(model, data)),
        ("Berman-Nagy", lambda: methods.berman_nagy(model, data)),
        ("sensitivity (LM)", lambda: methods.sensitivity(model, data)),
    ]


def _white_maytum(case: problems.PaperProblem, data: ModalData) -> UpdateResult:
    model = case.model
    analytical = normal_modes(model)
    partners = pair_modes(data, analytical, threshold=0.0).analytical
    energy = strain_energy_distribution(model)[partners]
    exclude = [j for j in range(model.n_groups) if energy[:, j].max() < WHITE_MAYTUM_ENERGY_CUTOFF]
    return methods.white_maytum(model, data.eigenvalues, partners, exclude=exclude)


def _measure(case, label, name, run, data, repeats) -> MethodRun:
    best = np.inf
    try:
        for _ in range(repeats):
            start = time.perf_counter()
            result = run()
            best = min(best, time.perf_counter() - start)
    except CvxUpdateError as exc:
        nan = float("nan")
        return MethodRun(label, name, None, nan, None, nan, nan, 0, nan, nan, f"{type(exc).__name__}: {exc}")
    exact_k = case.exact_model.stiffness().toarray()
    stiffness = result.stiffness.toarray()
    mass = result.details.get("mass", case.model.mass.toarray())
    mass = mass.toarray() if hasattr(mass, "toarray") else np.asarray(mass)
    exact_omega = normal_modes(case.exact_model).omega
    omega = _omega(stiffness, mass)
    measured = np.sqrt(data.eigenvalues)
    if omega is None:
        all_error = measured_error = float("nan")
    else:
        all_error = float(100 * np.max(np.abs(omega - exact_omega) / exact_omega))
        paired = pair_modes(data, ModalData(_modes(stiffness, mass), omega**2), threshold=0.0).pairs
        measured_error = float(
            100 * np.max(np.abs(omega[paired[:, 1]] - measured[paired[:, 0]]) / measured[paired[:, 0]])
        )
    theta_error = None
    if result.theta is not None:
        theta_error = float(np.linalg.norm(result.theta - case.exact_theta) / np.linalg.norm(case.exact_theta))
    note = ""
    if result.converged is False:
        note = f"{result.status} after {len(result.history)} iterations"
    elif result.converged:
        note = f"{len(result.history)} iterations"
    if result.theta is not None and np.any(result.theta < 0):
        note = (note + "; " if note else "") + "theta < 0 (unrealizable)"
    return MethodRun(
        data=label,
        method=name,
        result=result,
        seconds=float(best),
        parameter_error=theta_error,
        stiffness_error=float(np.linalg.norm(stiffness - exact_k) / np.linalg.norm(exact_k)),
        consistency_defect=consistency(case.model, result.stiffness).defect,
        new_nonzeros=methods.count_new_nonzeros(case.model.stiffness(), stiffness),
        measured_frequency_error=measured_error,
        frequency_error=all_error,
        note=note,
    )


def _omega(stiffness: np.ndarray, mass: np.ndarray) -> np.ndarray | None:
    values = scipy.linalg.eigh(stiffness, mass, eigvals_only=True)
    if values[0] <= 0:
        return None
    return np.sqrt(values)


def _modes(stiffness: np.ndarray, mass: np.ndarray) -> np.ndarray:
    return scipy.linalg.eigh(stiffness, mass)[1]


def format_comparison(runs: tuple[MethodRun, ...], problem: str = "kabe_8dof") -> str:
    """The comparison as plain text: one block per data set, one line per method."""
    lines = [
        f"Methods comparison on {problem}: errors against the exact model",
        "  theta err = ||theta - theta_exact|| / ||theta_exact||; K err = ||K - K_exact||_F / ||K_exact||_F;",
        "  consistent: K is K_fixed + sum theta_j K_j (Table 1's conditions); new nnz: zero coefficients filled;",
        "  f err: largest |f - f_exact| / f_exact over the measured modes / over all modes; time: best of repeats",
    ]
    for label in dict.fromkeys(run.data for run in runs):
        lines += [
            "",
            f"  {label}",
            f"    {'method':24}{'theta err':>10}{'K err':>9}{'consistent':>11}{'new nnz':>8}"
            f"{'f err meas %':>13}{'f err all %':>12}{'time ms':>9}  note",
        ]
        for run in (r for r in runs if r.data == label):
            if run.result is None:
                reason = run.note.split(";")[0].split(". ")[0]
                lines.append(f"    {run.method:24}{'-':>10}  not applicable: {reason}")
                continue
            theta = "-" if run.parameter_error is None else f"{run.parameter_error:.2%}"
            lines.append(
                f"    {run.method:24}{theta:>10}{run.stiffness_error:>9.2%}"
                f"{'yes' if run.consistency_defect <= CONSISTENCY_RTOL else 'no':>11}{run.new_nonzeros:>8}"
                f"{_percent(run.measured_frequency_error):>13}{_percent(run.frequency_error):>12}"
                f"{1e3 * run.seconds:>9.2f}  {run.note}"
            )
    return "\n".join(lines)


def _percent(value: float) -> str:
    return "indef." if np.isnan(value) else f"{value:.3f}"
