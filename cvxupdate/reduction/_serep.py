"""SEREP: the system equivalent reduction-expansion process (modal TAM).

With ``Phi`` the ``k`` lowest modes of the model at every DOF and ``Phi_a``
their rows at the ``r`` test DOFs (``k <= r``),

    T_SEREP = Phi Phi_a^+,

so that ``T Phi_a = Phi``: the TAM ``T^T M T``, ``T^T K T`` (Eq. 12-13)
reproduces the retained modes and their eigenvalues exactly, whatever DOFs are
measured. This is Kammer's modal TAM, the paper's Ref. 15.

References: D. C. Kammer, "Test-analysis model development using an exact
modal reduction", International Journal of Analytical and Experimental Modal
Analysis 2 (4), 1987, pp. 174-179; J. O'Callahan, P. Avitabile and R. Riemer,
"System equivalent reduction expansion process (SEREP)", Proceedings of the
7th International Modal Analysis Conference, 1989, pp. 29-37.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._defaults import SEREP_RCOND
from .._linalg._checks import index_scalar, index_vector
from ..errors import DataError, ModelError, ReductionError
from ..modal._normal_modes import normal_modes
from ..model._parameterized import ParameterizedModel, require_model
from ._base import Reduction, identity

__all__ = ["serep"]


def serep(model: ParameterizedModel, dofs: Any, theta: Any = None, *, n_modes: int | None = None) -> Reduction:
    """SEREP reduction to the test DOFs from the model's lowest modes (Kammer's modal TAM).

    Parameters
    ----------
    model : ParameterizedModel
    dofs : (r,) array_like of int
        The test (active) DOFs, 0-based.
    theta : (p,) array_like, optional
        Group values of the model whose modes are used; nominal when None.
    n_modes : int, optional
        How many of the lowest modes to retain, ``1 <= k <= r``; ``r`` (as
        many as test DOFs) when None. :func:`cvxupdate.update` and the other
        callers that name ``reduction="serep"`` retain
        ``min(r, max(4 m, ceil(p / m) + 1))`` for ``m`` measured modes and ``p``
        groups, unless ``("serep", {"n_modes": k})`` says otherwise. With
        ``k < r`` the reduced matrices have rank ``k`` and each measured mode
        supplies only ``k`` independent equations to ``L s = r``.

    Returns
    -------
    Reduction
        ``kind="serep"``. Its rows at ``dofs`` are the identity when ``k = r``
        and the projector ``Phi_a Phi_a^+`` (which smooths the measured shapes
        onto the retained modes) when ``k < r``.

    Raises
    ------
    DataError
        If ``dofs`` is empty, repeated or out of range, or ``n_modes`` is not in ``1..r``.
    ReductionError
        If the model's modes cannot be computed (singular mass, rigid-body
        modes) or the test DOFs cannot tell the retained modes apart.
    """
    n = require_model(model).n_dof
    active = index_vector(dofs, "dofs", DataError, upper=n)
    r = active.size
    if r == 0:
        raise DataError("dofs is empty; give the test DOFs")
    if r == n:
        return identity(model, active)
    k = r if n_modes is None else index_scalar(n_modes, "n_modes", DataError)
    if not 1 <= k <= r:
        raise DataError(f"n_modes {k} is not valid: SEREP retains at least 1 and at most {r} modes (the test DOFs)")
    try:
        shapes = normal_modes(model, theta, n_modes=k).shapes
    except ModelError as exc:
        raise ReductionError(f"SEREP needs the model's {k} lowest modes: {exc}") from None
    left, values, right = np.linalg.svd(shapes[active], full_matrices=False)
    if values[-1] <= SEREP_RCOND * values[0]:
        condition = values[0] / values[-1] if values[-1] > 0 else np.inf
        raise ReductionError(
            f"the {r} test DOFs cannot tell the {k} retained modes apart (Phi_a has condition number "
            f"{condition:.3g}); retain fewer modes (n_modes) or measure DOFs where these modes differ"
        )
    transform = shapes @ ((right.T / values) @ left.T)
    if k == r:
        transform[active] = np.eye(r)  # Phi_a Phi_a^{-1}, without its round-off
    return Reduction("serep", active, transform)
