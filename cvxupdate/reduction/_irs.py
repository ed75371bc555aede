"""The improved reduced system (IRS) of O'Callahan.

IRS corrects Guyan's static transformation for the inertia of the dependent
DOFs. With the Guyan transformation ``T_G`` (Eq. 11), the Guyan TAM matrices
``M_G = T_G^T M T_G``, ``K_G = T_G^T K T_G`` (Eq. 12-13) and
``S = [[0, 0], [0, K_dd^{-1}]]`` in the partition of Eq. (9),

    T_IRS = T_G + S M T_G M_G^{-1} K_G.

Reference: J. O'Callahan, "A procedure for an improved reduced system (IRS)
model", Proceedings of the 7th International Modal Analysis Conference, 1989,
pp. 17-21.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from ..errors import ReductionError
from ..model._parameterized import ParameterizedModel
from ._base import Reduction, identity
from ._guyan import static_condensation

__all__ = ["irs"]


def irs(model: ParameterizedModel, dofs: Any, theta: Any = None, *, backend: str = "auto") -> Reduction:
    """IRS reduction to the test DOFs (O'Callahan 1989), built on Guyan's (Eq. 11).

    Its TAM frequencies lie between Guyan's and the full model's for the
    lower modes, so a fit through it inherits less of the reduction error the
    paper warns about (Table 10). It costs the Guyan reduction plus ``r`` more
    solves with the same factorization of ``K_dd``; the transformation is a
    dense ``(n, r)`` array.

    Parameters
    ----------
    model : ParameterizedModel
    dofs : (r,) array_like of int
        The test (active) DOFs, 0-based.
    theta : (p,) array_like, optional
        Group values of the stiffness the reduction is built from; nominal when None.
    backend : {"auto", "cholmod", "pardiso", "superlu"}, default "auto"
        The sparse factorization of ``K_dd`` (:func:`cvxupdate.factorization.factorize`).

    Returns
    -------
    Reduction
        ``kind="irs"``; its rows at ``dofs`` form the identity.

    Raises
    ------
    DataError
        If ``dofs`` is empty, repeated or out of range.
    ReductionError
        If ``K_dd`` is singular (see :func:`cvxupdate.guyan`) or the Guyan
        mass matrix ``M_G`` on the test DOFs is singular (test DOFs without mass).
    """
    condensation = static_condensation(model, dofs, theta, backend=backend)
    if condensation is None:
        return identity(model, dofs)
    active, dependent = condensation.active, condensation.dependent
    static = Reduction("guyan", active, condensation.transform())
    stiffness = model.stiffness(theta)
    try:
        mass_factor = scipy.linalg.cho_factor(static.apply(model.mass))
    except np.linalg.LinAlgError:
        raise ReductionError(
            "the Guyan mass matrix M_G on the test DOFs is singular (the test DOFs and what they carry have no "
            "mass in some direction); IRS needs M_G invertible: use reduction='guyan' or measure DOFs with mass"
        ) from None
    dynamic = scipy.linalg.cho_solve(mass_factor, static.apply(stiffness))
    inertia = _dense(model.mass @ static.transform)[dependent] @ dynamic
    correction = condensation.factor.solve(inertia)  # K_dd^{-1}, factored once for Guyan and IRS
    transform = _dense(static.transform).copy()
    transform[dependent] += correction
    return Reduction("irs", active, transform)


def _dense(matrix: Any) -> np.ndarray:
    return matrix.toarray() if sp.issparse(matrix) else np.asarray(matrix)
