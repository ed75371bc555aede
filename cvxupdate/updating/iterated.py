"""Iterated test-analysis models: rebuild the reduction from the corrected stiffness, solve again.

A one-shot fit through a TAM inherits the reduction's error (the paper's
caveat under Table 10): the Guyan TAM is built from the analytical stiffness
and is static. Iterating ``T_k = T(theta_k)``, ``theta_{k+1} = argmin ||L(T_k) s - r(T_k)||``
removes the dependence on the analytical stiffness. With SEREP the exact
parameters are a fixed point: at ``theta_exact`` the retained modes span the
measured ones, so ``T Phi_a`` is the exact mode and the residual vanishes.
Iterated Guyan and IRS settle at parameters that carry what is left of their
reduction error (static, or first-order inertia).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from types import MappingProxyType

import numpy as np

from ..errors import DataError, IdentifiabilityError, ModelError, ReductionError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel, require_model
from ..reduction._base import Reduction, ReductionSpec
from ..reduction._lookup import resolve_reduction
from ..result import MAX_ITER, IterationRecord, UpdateResult, relative_change
from ._options import check_iteration

__all__ = ["IterationRecord", "check_iteration", "iterate_reduction"]


def iterate_reduction(
    fit: Callable[[Reduction], UpdateResult],
    model: ParameterizedModel,
    data: ModalData,
    reduction: ReductionSpec,
    *,
    tol: float = 1e-10,
    max_iter: int = 50,
    fallback: Callable[[], UpdateResult] | None = None,
) -> UpdateResult:
    """Iterate the TAM: rebuild ``reduction`` at the last corrected ``theta`` and fit again until theta settles.

    Every fit is the submatrix method (Eq. 14-22) through a reduction built
    from ``K(theta_k)`` (instead of the analytical ``K(theta0)`` of Eq. 11),
    so ``s`` stays relative to ``theta0`` and bounds apply to every fit.

    Parameters
    ----------
    fit : callable
        ``fit(reduction) -> UpdateResult``: one solve through a ready reduction.
    model : ParameterizedModel
    data : ModalData
    reduction : "guyan", "irs", "serep", (name, options) or callable
        How to build the reduction; a callable gets ``model.with_nominal(theta_k)``.
    tol : float, default 1e-10
        Stop when the relative change of theta falls to ``tol`` or below.
    max_iter : int, default 50
        At most this many fits.
    fallback : callable, optional
        ``fallback() -> UpdateResult``, run when the reduction cannot be
        rebuilt at an intermediate theta (the fixed-point iteration drove
        ``K_dd`` indefinite, say), or when the fit through a rebuilt one no
        longer determines every group (``IdentifiabilityError`` after the
        first fit: iterated IRS on the 9,600-DOF benchmark truss at p = 100
        lost a batten group so at its twelfth): :func:`cvxupdate.update` passes the exact
        path, which never needs ``K_dd`` definite. Its result comes back with
        a warning that says why; without it the failure is raised.

    Returns
    -------
    UpdateResult
        The last fit, with :attr:`~UpdateResult.history` (one
        :class:`IterationRecord` per fit), :attr:`~UpdateResult.converged`, and
        ``details["iterations"]`` and ``details["reduction"]``. When the change
        is still above ``tol`` after ``max_iter`` fits, ``status`` is
        ``"max_iter"``, ``converged`` is False and ``warnings`` says so.

    Raises
    ------
    DataError
        If ``reduction`` is a ready :class:`Reduction` (it cannot be rebuilt).
    ReductionError
        If the reduction cannot be rebuilt from a corrected stiffness (for
        example a spring driven negative: bound theta with method="cvxpy"),
        without ``fallback``.
    IdentifiabilityError
        If a fit does not determine every group: the first always (the data
        do not, through that TAM), a later one without ``fallback``.
    """
    tol, max_iter = check_iteration(tol, max_iter)
    require_model(model)
    if isinstance(reduction, Reduction):
        raise DataError(
            "iterate=True rebuilds the reduction from each corrected stiffness; pass its name "
            "('guyan', 'irs', 'serep'), (name, options) or a callable, not a ready Reduction"
        )
    if not isinstance(data, ModalData):
        raise DataError(f"data must be a ModalData, got {type(data).__name__}")
    dofs = data.model_dofs(model.n_dof)
    theta = model.nominal
    history: list[IterationRecord] = []
    converged = False
    for iteration in range(1, max_iter + 1):
        try:
            built = _rebuild(reduction, model, theta, dofs, iteration, data.n_modes)
        except ReductionError as exc:
            if fallback is None or iteration == 1:
                raise
            return _fall_back(fallback, str(exc))
        try:
            result = fit(built)
        except IdentifiabilityError as exc:
            # The TAM rebuilt at an intermediate theta can lose a group the first one kept (its columns of L
            # vanish there): the iteration, not the data, lost it.
            if fallback is None or iteration == 1:
                raise
            return _fall_back(
                fallback,
                f"iteration {iteration}: the {built.kind} TAM rebuilt from the corrected theta no longer "
                f"determines every group (the iteration lost it, not the data: {exc})",
            )
        if result.theta is None:
            raise DataError(
                f"fit(reduction) must return group values theta; method {result.method!r} returned theta=None"
            )
        change = relative_change(result.theta, theta)
        history.append(IterationRecord(iteration, result.theta, change, result.residual_norm))
        theta = result.theta
        if change <= tol or built.kind == "none":
            converged = True
            break
    details = {**result.details, "iterations": iteration, "reduction": built.kind}
    changes = dataclasses.replace(
        result,
        history=tuple(history),
        converged=converged,
        details=MappingProxyType(details),
        message=(
            f"{result.message}; modes at every DOF: no reduction to iterate, one fit"
            if built.kind == "none"
            else f"{result.message}; iterated {built.kind} TAM, {iteration} fit(s), last relative change {change:.3g}"
        ),
    )
    if converged:
        return changes
    warning = (
        f"the iterated {built.kind} TAM did not settle: the relative change of theta is {change:.3g} > tol = {tol:g} "
        f"after {max_iter} fits; raise max_iter, loosen tol, or look at res.history"
    )
    return dataclasses.replace(changes, status=MAX_ITER, warnings=(*result.warnings, warning))


def _fall_back(fallback: Callable[[], UpdateResult], why: str) -> UpdateResult:
    """The exact path's result, with a warning and a message that say why the iteration could not go on."""
    exact = fallback()
    note = f"{why}; fell back to the exact path (reduction='dynamic')"
    return dataclasses.replace(exact, warnings=(*exact.warnings, note), message=f"{exact.message}; {note}")


def _rebuild(
    reduction: ReductionSpec,
    model: ParameterizedModel,
    theta: np.ndarray,
    dofs: np.ndarray,
    iteration: int,
    n_measured: int,
) -> Reduction:
    if iteration == 1:
        return resolve_reduction(reduction, model, dofs, n_measured=n_measured)
    try:
        return resolve_reduction(reduction, model.with_nominal(theta), dofs, n_measured=n_measured)
    except (ReductionError, ModelError) as exc:
        values = ", ".join(f"{value:.6g}" for value in theta)
        raise ReductionError(
            f"iteration {iteration}: the reduction cannot be rebuilt from the corrected theta = [{values}]: {exc}; "
            "the fixed-point iteration is diverging: start from a closer model, "
            "bound theta (method='cvxpy', bounds=...), or use the exact path reduction='dynamic' (it never "
            "needs K_dd definite at an intermediate theta)"
        ) from None
