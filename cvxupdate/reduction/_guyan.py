"""Guyan's static condensation (Eq. 7-11), the paper's test-analysis model."""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from .._linalg._checks import index_vector, readonly
from .._linalg.factorization import factorize
from ..errors import DataError
from ..model._parameterized import ParameterizedModel, require_model
from ._base import Reduction, StaticCondensation, identity

__all__ = ["guyan", "static_condensation"]


def guyan(model: ParameterizedModel, dofs: Any, theta: Any = None, *, backend: str = "auto") -> Reduction:
    """Guyan (static) reduction to the test DOFs (Eq. 7-11).

    ``T = [I; -K_dd^{-1} K_da]`` in the partition of Eq. (9), built from the
    analytical stiffness ``K(theta0)`` as the paper prescribes, with one sparse
    factorization of the dependent block ``K_dd`` (see
    :func:`cvxupdate.factorization.factorize`) and ``r`` solves.

    Parameters
    ----------
    model : ParameterizedModel
    dofs : (r,) array_like of int
        The test (active) DOFs, 0-based.
    theta : (p,) array_like, optional
        Group values of the stiffness the reduction is built from; nominal when None.
    backend : {"auto", "cholmod", "pardiso", "superlu"}, default "auto"
        The sparse factorization of ``K_dd``.

    Returns
    -------
    Reduction
        With a dense ``(n, r)`` transform.

    Raises
    ------
    DataError
        If ``dofs`` is empty, repeated or out of range.
    ReductionError
        If ``K_dd`` is singular: the dependent DOFs named in the message form a
        mechanism once the test DOFs are held; measure one of them or add a support.
    """
    condensation = static_condensation(model, dofs, theta, backend=backend)
    if condensation is None:
        return identity(model, dofs)
    return Reduction("guyan", condensation.active, condensation.transform())


def static_condensation(
    model: ParameterizedModel, dofs: Any, theta: Any = None, *, backend: str = "auto"
) -> StaticCondensation | None:
    """Factor ``K_dd`` of Guyan's partition (Eq. 9) once; None when every DOF is a test DOF.

    See :func:`guyan` for the parameters and errors.
    """
    n = require_model(model).n_dof
    active = index_vector(dofs, "dofs", DataError, upper=n)
    if active.size == 0:
        raise DataError("dofs is empty; give the test DOFs")
    if active.size == n:
        return None
    dependent = np.setdiff1d(np.arange(n), active)
    stiffness = sp.csr_array(model.stiffness(theta))
    rows = stiffness[dependent]
    k_dd = sp.csc_array(rows[:, dependent])
    k_da = sp.csc_array(rows[:, active])
    factor = factorize(k_dd, backend, labels=dependent, name="the dependent-DOF stiffness block K_dd")
    return StaticCondensation(active, readonly(dependent), factor, k_da)
