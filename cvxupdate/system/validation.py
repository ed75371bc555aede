"""Plausibility checks on measured modes against the model they are to update.

The argument checks of every entry point live in :mod:`cvxupdate._linalg._checks`;
this module asks whether valid-looking data make sense for *this* model:

- two measured modes that are the same mode, or that the test DOFs cannot
  tell apart (:data:`COLLINEAR_MAC`), raise :class:`~cvxupdate.DataError`;
- eigenvalues that look like a unit mistake (frequencies in Hz where
  ``omega**2`` in (rad/s)**2 belongs, or frequencies that were not squared)
  give a warning in :attr:`cvxupdate.UpdateResult.warnings`.

Both use the measured shapes expanded to all DOFs by the reduction,
``psi = T phi`` (Eq. 10), and the analytical model itself: no eigensolution.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._defaults import COLLINEAR_MAC, UNIT_FAR, UNIT_NEAR
from .._linalg._checks import operand
from ..correlation._mac import mac
from ..correlation._orthogonality import orthogonality
from ..errors import DataError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel, require_model
from ..reduction._base import Reduction

__all__ = [
    "COLLINEAR_MAC",
    "UNIT_FAR",
    "UNIT_MISMATCH",
    "UNIT_NEAR",
    "check_modes",
    "collinear_warnings",
    "unit_warnings",
]


#: The unit mistakes looked for, as ``(description, eigenvalue the user meant)``
#: for a given ``lambda``. Every one makes the given eigenvalues too *small*.
UNIT_MISMATCH = (
    ("frequencies in Hz squared (f**2) were given as eigenvalues in (rad/s)**2", lambda x: (2 * math.pi) ** 2 * x),
    ("circular frequencies omega in rad/s were given as eigenvalues omega**2", lambda x: x**2),
    ("frequencies in Hz were given as eigenvalues omega**2", lambda x: (2 * math.pi * x) ** 2),
)


def check_modes(
    model: ParameterizedModel, data: ModalData, reduction: Reduction | None = None, *, expanded: Any = None
) -> tuple[str, ...]:
    """Check measured modes against the model; raise on collinear modes, return warnings.

    Parameters
    ----------
    model : ParameterizedModel
        The analytical model (nominal ``theta0``).
    data : ModalData
        Measured shapes at ``reduction.dofs`` (rows in that order) and eigenvalues.
    reduction : Reduction, optional
        The map ``T`` from the test DOFs to all DOFs (Eq. 10): ``psi = T phi``.
    expanded : (n, m) array_like, optional
        The measured shapes at every DOF, instead of ``reduction`` (e.g. the
        dynamic residual's expanded shapes).

    Returns
    -------
    tuple of str
        Warnings: an eigenvalue unit that looks wrong (see :func:`unit_warnings`),
        or two modes that look alike but that the model's mass separates.

    Raises
    ------
    DataError
        If two measured modes have a MAC above :data:`COLLINEAR_MAC` and are
        also collinear in the model's mass metric, ``psi_i^T M psi_j``: the same
        mode twice, or two modes that the test DOFs cannot tell apart (they
        cannot both be modes of any model with this mass matrix).
    """
    require_model(model)
    if not isinstance(data, ModalData):
        raise DataError(f"data must be a ModalData, got {type(data).__name__}")
    if (reduction is None) == (expanded is None):
        raise DataError("check_modes needs either a reduction or the expanded shapes")
    if reduction is not None:
        if not isinstance(reduction, Reduction) or reduction.n_dof != model.n_dof:
            raise DataError(f"reduction must be a Reduction of the model's {model.n_dof} DOFs")
        psi = reduction.expand(data.shapes)
    else:
        psi = operand(expanded, model.n_dof, "expanded", DataError)
        if psi.shape != (model.n_dof, data.n_modes):
            raise DataError(f"expanded has shape {psi.shape}; expected ({model.n_dof}, {data.n_modes})")
    peaks = np.abs(psi).max(axis=0) if psi.size else np.ones(psi.shape[1])
    psi = psi / np.where(peaks > 0, peaks, 1.0)  # both checks are free of each mode's scale: no overflow at 1e300
    return collinear_warnings(data, psi, model) + unit_warnings(data, psi, model)


def collinear_warnings(data: ModalData, psi: np.ndarray, model: ParameterizedModel) -> tuple[str, ...]:
    """Raise DataError on nearly collinear measured modes; warn where only the plain MAC is high.

    The MAC (Allemang and Brown) of the shapes at the test DOFs flags a pair;
    the mass-weighted correlation ``(psi_i^T M psi_j)^2 / (psi_i^T M psi_i psi_j^T M psi_j)``
    of the expanded shapes decides. Distinct modes of a model are M-orthogonal,
    so a high weighted value means the data cannot be two modes of the model.
    A high plain MAC alone happens legitimately with very uneven masses.
    """
    if data.n_modes < 2:
        return ()
    plain = np.triu(mac(data.shapes, data.shapes), k=1)
    pairs = np.argwhere(plain > COLLINEAR_MAC)
    if pairs.size == 0:
        return ()
    weighted = orthogonality(psi, model.mass).normalized ** 2
    notes = []
    for i, j in pairs:
        if weighted[i, j] > COLLINEAR_MAC:
            raise DataError(
                f"measured modes {i} and {j} are nearly collinear: MAC = {plain[i, j]:.6f} > {COLLINEAR_MAC} "
                f"(mass-weighted {weighted[i, j]:.6f}); they are the same mode twice, or the test DOFs cannot "
                "tell them apart. Drop one (data.select(...)) or measure DOFs where they differ"
            )
        notes.append(
            f"measured modes {i} and {j} look alike at the test DOFs (MAC = {plain[i, j]:.4f}) but the mass "
            f"matrix separates them (mass-weighted correlation {weighted[i, j]:.4f}); check that they are distinct"
        )
    return tuple(notes)


def unit_warnings(data: ModalData, psi: np.ndarray, model: ParameterizedModel) -> tuple[str, ...]:
    """Warn when the eigenvalues look like frequencies in the wrong unit.

    The model's own eigenvalue at each measured mode is estimated without an
    eigensolution by the Rayleigh quotient ``rho_i = psi_i^T K(theta0) psi_i /
    psi_i^T M psi_i`` of the expanded shape. A unit mistake shifts every
    eigenvalue by the same known law (:data:`UNIT_MISMATCH`); it is reported
    when the given eigenvalues are on the median more than :data:`UNIT_FAR`
    times below ``rho`` and a corrected set lies within :data:`UNIT_NEAR` of it.
    A model error large enough to do that by itself (all stiffnesses 8 times
    too high) gets a warning too, without the guess. Only too-small eigenvalues are looked
    for: measured modes above what a Guyan model can represent have eigenvalues
    legitimately far above its Rayleigh quotients (Problem 2, modes 6-8: 10-40 times).
    """
    stiffness = np.einsum("ij,ij->j", psi, np.asarray(model.stiffness() @ psi))
    mass = np.einsum("ij,ij->j", psi, np.asarray(model.mass @ psi))
    usable = (stiffness > 0) & (mass > 0)
    if not np.any(usable):
        return ()
    rayleigh = stiffness[usable] / mass[usable]
    given = data.eigenvalues[usable]
    with np.errstate(over="ignore", divide="ignore"):
        offset = float(np.median(np.log(given / rayleigh)))
        if offset > -math.log(UNIT_FAR):
            return ()
        below = f"{np.exp(-offset):.3g}"
        misfits = [abs(float(np.median(np.log(meant(given) / rayleigh)))) for _, meant in UNIT_MISMATCH]
    fits = sorted((misfit, k) for k, misfit in enumerate(misfits) if misfit <= math.log(UNIT_NEAR))
    if fits:  # best fit first; for some frequency ranges two mistakes give the same numbers
        guesses = " (or ".join(UNIT_MISMATCH[k][0] for _, k in fits) + ")" * (len(fits) - 1)
        return (
            f"the eigenvalues look like {guesses}: they are on the median {below} times below the model's "
            "Rayleigh quotients at the measured shapes. Eigenvalues are omega**2 in (rad/s)**2; use "
            "ModalData.from_hz or ModalData.from_omega",
        )
    return (
        f"the eigenvalues are on the median {below} times below the model's Rayleigh quotients at the "
        "measured shapes; check their unit (omega**2 in (rad/s)**2) and the model's units",
    )
