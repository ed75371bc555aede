"""Pairing of measured with analytical modes by MAC."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize

from .._defaults import DENSE_EIGEN_LIMIT, PAIRING_THRESHOLD
from .._linalg._checks import readonly, real_scalar
from ..errors import DataError
from ..modal._normal_modes import normal_modes
from ..model._parameterized import ParameterizedModel
from ._mac import at_dofs, mac, modes_of

__all__ = ["ModePairing", "pair_modes"]


@dataclass(frozen=True, eq=False)
class ModePairing:
    """Measured modes paired one-to-one with analytical modes by MAC.

    Attributes
    ----------
    pairs : (k, 2) numpy.ndarray of int
        ``(measured, analytical)`` mode indices (0-based), in measured order.
    mac : (k,) numpy.ndarray
        The MAC of each pair.
    frequency_error : (k,) numpy.ndarray or None
        ``100 (f_analytical - f_measured) / f_measured`` per pair, in percent,
        when both sets carry eigenvalues.
    matrix : (m_measured, m_analytical) numpy.ndarray
        The full MAC matrix.
    unpaired_measured, unpaired_analytical : tuple of int
        Modes left without a partner (below the threshold, or none left).
    warnings : tuple of str
        Unpaired modes, and measured modes whose best analytical match is also
        the best match of another measured mode ("doubly claimed").
    threshold : float
    """

    pairs: np.ndarray
    mac: np.ndarray
    frequency_error: np.ndarray | None
    matrix: np.ndarray
    unpaired_measured: tuple[int, ...]
    unpaired_analytical: tuple[int, ...]
    warnings: tuple[str, ...]
    threshold: float

    @property
    def measured(self) -> np.ndarray:
        """The paired measured modes."""
        return self.pairs[:, 0]

    @property
    def analytical(self) -> np.ndarray:
        """The analytical partner of each paired measured mode."""
        return self.pairs[:, 1]

    def __repr__(self) -> str:
        return (
            f"ModePairing(pairs={self.pairs.tolist()}, mac={np.array2string(self.mac, precision=3)}, "
            f"unpaired_measured={list(self.unpaired_measured)}, warnings={len(self.warnings)})"
        )


def pair_modes(measured: Any, analytical: Any, *, threshold: float = PAIRING_THRESHOLD) -> ModePairing:
    """Pair measured with analytical modes, one-to-one, by largest total MAC.

    The assignment maximizes the sum of the paired MAC values (the Hungarian
    algorithm, ``scipy.optimize.linear_sum_assignment``); pairs whose MAC is
    below ``threshold`` are dropped. Nothing is printed: problems are reported
    in :attr:`ModePairing.warnings`.

    Parameters
    ----------
    measured : ModalData or (r, m) array_like
        The measured modes (at test DOFs when a ModalData has ``dofs``).
    analytical : ModalData, ParameterizedModel or (n, k) array_like
        The analytical modes. A ModalData with every DOF is compared at the
        measured DOFs; a model is solved for its modes (all of them, or twice
        the measured number plus four for large models).
    threshold : float, default 0.7
        Minimum MAC of a pair, in [0, 1].

    Returns
    -------
    ModePairing

    Raises
    ------
    DataError
        If the threshold is not in [0, 1] or the two sets cannot be compared at
        the same DOFs.

    Examples
    --------
    >>> import cvxupdate as cu
    >>> problem = cu.problems.kabe_8dof()
    >>> exact = problem.exact_modes(3)
    >>> shuffled = exact.select([2, 0, 1])
    >>> cu.pair_modes(shuffled, exact).pairs.tolist()
    [[0, 2], [1, 0], [2, 1]]
    """
    threshold = real_scalar(threshold, "threshold", DataError, low=0.0, high=1.0, hint="a MAC value")
    measured_shapes, measured_values, dofs = modes_of(measured, "measured")
    if isinstance(analytical, ParameterizedModel):
        count = (
            None
            if analytical.n_dof <= DENSE_EIGEN_LIMIT
            else min(analytical.n_dof - 1, 2 * measured_shapes.shape[1] + 4)
        )
        analytical = normal_modes(analytical, n_modes=count)
    analytical_shapes, analytical_values, analytical_dofs = modes_of(analytical, "analytical")
    analytical_shapes = at_dofs(analytical_shapes, analytical_dofs, dofs, measured_shapes.shape[0])
    matrix = mac(measured_shapes, analytical_shapes)
    rows, cols = scipy.optimize.linear_sum_assignment(matrix, maximize=True)
    keep = matrix[rows, cols] >= threshold
    rows, cols = rows[keep], cols[keep]
    order = np.argsort(rows)
    pairs = np.column_stack([rows[order], cols[order]]).astype(np.int64).reshape(-1, 2)
    values = matrix[pairs[:, 0], pairs[:, 1]]
    error = None
    if measured_values is not None and analytical_values is not None:
        f_measured = np.sqrt(measured_values[pairs[:, 0]])
        f_analytical = np.sqrt(analytical_values[pairs[:, 1]])
        error = readonly(100.0 * (f_analytical - f_measured) / f_measured)
    unpaired_measured = tuple(int(i) for i in sorted(set(range(matrix.shape[0])) - set(pairs[:, 0].tolist())))
    unpaired_analytical = tuple(int(j) for j in sorted(set(range(matrix.shape[1])) - set(pairs[:, 1].tolist())))
    notes = []
    if unpaired_measured:
        notes.append(f"measured modes {list(unpaired_measured)} have no analytical partner with MAC >= {threshold:g}")
    best = np.argmax(matrix, axis=1)
    for j in np.unique(best):
        claimants = np.flatnonzero(best == j)
        if claimants.size > 1:
            notes.append(
                f"measured modes {claimants.tolist()} all match analytical mode {int(j)} best "
                f"(MAC {np.array2string(matrix[claimants, j], precision=3)}); the pairing is ambiguous"
            )
    return ModePairing(
        pairs=readonly(pairs),
        mac=readonly(values),
        frequency_error=error,
        matrix=readonly(matrix),
        unpaired_measured=unpaired_measured,
        unpaired_analytical=unpaired_analytical,
        warnings=tuple(notes),
        threshold=float(threshold),
    )
