"""The exact path for incomplete DOFs: each mode's dynamic condensation, one factorization for all.

With the test DOFs ``a`` and the others ``d``, an exact mode satisfies
``(K(theta) - lambda_i M) psi_i = 0`` with ``psi_i = [phi_a,i; u_i]``. Its ``d``
rows fix the unmeasured part, ``u_i = -D_dd^{-1} D_da phi_a,i`` with
``D = K(theta) - lambda_i M`` (the dynamic, frequency-dependent expansion), and
its ``a`` rows leave the residual of the mode's own dynamic condensation

    e_i(theta) = (D_aa - D_ad D_dd^{-1} D_da) phi_a,i,

zero at the exact parameters: no reduction error. The method minimizes
``sum_i ||e_i(theta)||^2`` by bounded Gauss-Newton with the exact Jacobian of
``e_i``.

Forming ``D_dd^{-1}`` for every mode and every trial ``theta`` would need one
factorization each. Instead the unmeasured parts are sought in a subspace
``V`` of the ``d`` DOFs (Galerkin: ``V^T D (E_a phi_i + V c_i) = 0``), which
makes every evaluation a dense problem of the subspace's size, and the
subspace is grown until it holds the exact expansions: after each reduced
solve the full model's ``d`` rows leave the residuals ``rho_i``, and the
preconditioned residuals ``K_dd(theta_ref)^{-1} rho_i`` (one block solve with
the one factorization, at the nominal values moved into the bounds) join
``V`` (a block Davidson iteration). The subspace starts from the static and
inertia-loaded Guyan expansions of the measured modes, so the first reduced
fit already improves on Guyan's TAM; it holds the fixed-interface modes inside
or below the measured band after a few steps (their residual components grow
until they are taken in). The Gauss-Newton iteration is inexact: a step is
taken only where the subspace holds the expansions to a fraction of the last
step over the Jacobian's condition number (the factor by which their error
enters theta), and the subspace grows first where it does not, and after
each step (by the expansions' change along it) unless the expansions have
converged or the trust region is shrunk after an undone step. Where the model
with the test DOFs fixed resonates just above the band the subspace also grows
before each step, by the expansions' derivatives along the Jacobian's weakest
directions: there the residual in the subspace is right before its Jacobian
is, and a Jacobian wrong along a weak direction gives a wrong step. The iteration
stops when the steps fall to ``tol`` and the preconditioned residuals, the
error of the expansions, to round-off; where the residual there is not zero
(noisy modes) the subspace must also hold the gradient's duals
``D_dd^{-1} D_da e_i``, and grows by their preconditioned residuals until it
does (else the Galerkin Jacobian's gradient, not the exact one, vanishes
there). Only the nominal
``K_dd`` is ever factored: a trial ``theta`` needs no definiteness, only a
nonsingular reduced ``V^T D V`` (a trial at a pole is refused and the step
shortened).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from .._defaults import (
    CONDENSATION_CG_AUTO_ITER,
    CONDENSATION_CHORD_STATIONARY,
    CONDENSATION_DIRECT_MAX_DOFS,
    CONDENSATION_EXPANSION_RTOL,
    CONDENSATION_FALLBACK_MAX_DOFS,
    CONDENSATION_FALLBACK_RESIDUAL,
    CONDENSATION_FALLBACK_STEPS,
    CONDENSATION_FORCING,
    CONDENSATION_ITERATIVE_GROUPS_RATIO,
    CONDENSATION_ITERATIVE_MAX_DOFS,
    CONDENSATION_KRYLOV_STEPS,
    CONDENSATION_MEMORY_FRACTION,
    CONDENSATION_MIN_TRUST,
    CONDENSATION_NEAR_BAND,
    CONDENSATION_RESIDUAL_ROUNDOFF,
    CONDENSATION_RESTART_KEEP,
    CONDENSATION_ROUNDOFF,
    CONDENSATION_ROUNDOFF_SPREAD,
    CONDENSATION_STAGNATION,
    CONDENSATION_START_RTOL,
    CONDENSATION_START_STEPS,
    CONDENSATION_THETA_RTOL,
    CONDENSATION_TRUST,
    CONDENSATION_WEAK_BAND,
    CONDENSATION_WEAK_DIRECTIONS,
    DYNAMIC_RESIDUAL_ACTIVE_RTOL,
)
from .._linalg._gauss_newton import bounded_gauss_newton_step
from .._linalg._scaling import safe_column_norms
from ..errors import DataError, IdentifiabilityError, OptionError, SolverError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel, require_model
from ..reduction._base import Reduction
from ..result import (
    MAX_ITER,
    OPTIMAL,
    STALLED,
    IterationRecord,
    UpdateResult,
    frozen_details,
    group_result,
    relative_change,
)
from ..solvers._solve import solve
from ..solvers.bounds import Bounds, resolve_bounds, snap_to_bounds, value_tolerance
from ..system._build import build_system
from ..system._identifiability import diagnose_matrix
from ._condensation_warnings import fixed_interface_warnings, relative_residual, residual_warnings, stop_warnings
from ._direct_condensation import at_box_edge, direct_condensation
from ._dynamic_residual import bounded_descent, residual_cost
from ._iterative_condensation import IterativeCondensation, NotDefinite
from ._subspace import SubspaceCondensation
from .iterated import check_iteration

__all__ = [
    "DYNAMIC_CONDENSATION",
    "DYNAMIC_REDUCTION",
    "check_dynamic_options",
    "choose_elimination",
    "dynamic_condensation",
]

#: The ``reduction=`` name of the exact path in :func:`cvxupdate.update`.
DYNAMIC_REDUCTION = "dynamic"

#: The method name the exact path's results carry.
DYNAMIC_CONDENSATION = "dynamic-condensation"

#: What stops a direct elimination that takes over from another's result (a pole, a lost group, a factorization
#: that fails or does not fit in memory): the other's result then stands, with a warning.
_DIRECT_FAILURES = (DataError, IdentifiabilityError, SolverError, MemoryError, np.linalg.LinAlgError)

#: The ``elimination=`` choices of the exact path: chosen by the problem's shape, the Galerkin subspace, or a
#: factorization per mode.
ELIMINATIONS = ("auto", "subspace", "direct", "iterative")


def choose_elimination(
    elimination: str, n_groups: int, n_test_dofs: int, n_unmeasured: int, n_modes: int | None = None
) -> str:
    """The elimination ``elimination="auto"`` stands for: ``"direct"`` on at most ``CONDENSATION_DIRECT_MAX_DOFS``
    unmeasured DOFs; else ``"iterative"`` on at most ``CONDENSATION_ITERATIVE_MAX_DOFS`` unmeasured DOFs where the
    Jacobian has more columns in all than test DOFs (``p m > r``, ``n_modes`` given: the subspace then holds
    Guyan's ``T`` as well, and the iterative elimination forms the same ``T`` and no subspace) and ``p < r``, or
    where there are at least CONDENSATION_ITERATIVE_GROUPS_RATIO (3) times as many groups as test DOFs; else
    ``"direct"`` where ``p >= r`` and ``"subspace"`` below. Where the iterative elimination cannot run or does not
    converge (or settled where the exact gradient does not vanish), ``"auto"`` goes on with the direct
    elimination where ``p >= r`` (from where it stopped), else with the subspace (:func:`dynamic_condensation`).

    On the benchmark's 10^5-DOF models at p = 100 (RESULTS.md, "The iterative elimination") the iterative
    elimination took 6.3 and 4.5 times the floor where the subspace took 13.2 and 7.7 in the same run, both
    within 1e-8; at p = 6 (``p m < r``) the subspace was the faster (its first subspace has 30 vectors, the
    adjoint 300 columns). At p = 1000 on the 96,000-DOF truss (RESULTS.md, "The iterative elimination
    refreshed", "The adjoint's series by the fixed-interface gap") the iterative elimination with its adjoint
    refreshed took 9.0-11.2 times the floor to 5.3e-7 (five runs), where the direct elimination took 81
    (1.0e-6); at p = r = 300 its steps crept (29 steps to 2.8e-3, 122 times the floor, where the direct
    elimination took 7 to 4.1e-8 in 100) and at p = 600 they had not finished after 11 minutes: between r and
    3 r the direct elimination.

    On the benchmark truss with r = 300 (RESULTS.md, "Many groups: which elimination") the subspace's
    steps crept at p = 300 (23 steps, 6 times the direct elimination's time at 9,600 DOFs) and did not
    reach the answer at p = 1000, where the direct elimination, whose cost per step does not grow with
    ``p``, converged in 6; at p = 6 and 100 on 96,000 DOFs the subspace took a fifth to a third of its
    time. On small models the direct elimination's factorizations are cheap, and with noisy modes its
    exact gradient ends the steps at stationarity where the subspace's Galerkin gradient needs the duals'
    growths (RESULTS.md, "Which elimination by model size").
    """
    if elimination != "auto":
        return elimination
    if n_unmeasured <= CONDENSATION_DIRECT_MAX_DOFS:
        return "direct"
    within = n_unmeasured <= CONDENSATION_ITERATIVE_MAX_DOFS
    if n_groups >= n_test_dofs:
        far_more = n_groups >= CONDENSATION_ITERATIVE_GROUPS_RATIO * n_test_dofs
        return "iterative" if within and far_more else "direct"
    many_columns = n_modes is not None and n_groups * n_modes > n_test_dofs
    return "iterative" if many_columns and within else "subspace"


@dataclasses.dataclass
class _Outer:
    """Bookkeeping of the subspace iterations."""

    #: The subspace stops growing where its memory (:meth:`SubspaceCondensation.bytes_at`) would exceed this.
    memory_limit: float
    sizes: list[int] = dataclasses.field(default_factory=list)
    expansion_errors: list[float] = dataclasses.field(default_factory=list)
    thetas: list[np.ndarray] = dataclasses.field(default_factory=list)
    rejected: int = 0
    #: What the growth that was not made would have needed (0: none was refused).
    memory_needed: int = 0
    #: The subspace size at which the element strains were dropped to stay within the limit (0: never).
    strains_dropped_at: int = 0
    #: The subspace sizes at which it was compressed to stay within the limit, and its size after the last.
    compressions: list[int] = dataclasses.field(default_factory=list)
    compressed_at: int = 0
    #: The duals' error times the relative residual at each check (:func:`_grow_by_duals`), and the theta of
    #: the last check with what it found (held or not): the result's gradient is judged at its own theta.
    dual_errors: list[float] = dataclasses.field(default_factory=list)
    dual_checked_at: np.ndarray | None = None
    dual_held: bool = False


def dynamic_condensation(
    model: ParameterizedModel,
    data: ModalData,
    *,
    bounds: Bounds = None,
    tol: float = 1e-10,
    max_iter: int = 50,
    backend: str = "auto",
    refactor: bool = True,
    elimination: str = "auto",
) -> UpdateResult:
    """Update ``theta`` from incomplete modes without reduction error: the exact path for incomplete DOFs.

    Minimizes ``sum_i ||(D_aa - D_ad D_dd^{-1} D_da) phi_a,i||^2`` with
    ``D = K(theta) - lambda_i M``: the residual of Eq. (2) at the test DOFs
    once the unmeasured DOFs are eliminated exactly (each mode's dynamic
    condensation), by bounded Gauss-Newton with the exact Jacobian, in a
    subspace of the unmeasured DOFs grown by preconditioned residuals until it
    holds the exact expansions (see the module's notes). One factorization
    of ``K_dd`` at the nominal values (moved into the bounds), and one at the
    first step, serve every mode and every iteration. With at least as many
    groups as test DOFs or at most ``CONDENSATION_DIRECT_MAX_DOFS`` unmeasured
    DOFs (``elimination="auto"``), or ``elimination="direct"``, each mode's
    block is factored per evaluation instead
    (:func:`~cvxupdate.updating._direct_condensation.direct_condensation`,
    whose result's details are listed there). With exact modes the
    exact ``theta`` makes the residual zero; with noisy modes no reduction
    error enters. Reached as
    ``cu.update(model, data, reduction="dynamic")``.

    Parameters
    ----------
    model : ParameterizedModel
    data : ModalData
        Measured shapes at any subset of DOFs and their eigenvalues.
    bounds : None or (lower, upper)
        Held in every Gauss-Newton step.
    tol : float, default 1e-10
        Stop a Gauss-Newton run when the relative change of theta falls to
        ``tol``.
    max_iter : int, default 50
        At most this many Gauss-Newton steps, and this many growths of the
        subspace.
    backend : str, default "auto"
        The factorization of ``K_dd`` (:func:`cvxupdate.factorize`).
    refactor : bool, default True
        Factor ``K_dd`` once more after the first step (a better preconditioner:
        its quality is the distance of theta from the factored values); kept
        only where that ``K_dd`` is positive definite.
    elimination : {"auto", "subspace", "direct", "iterative"}, default "auto"
        ``"subspace"``: the unmeasured DOFs in the growing Galerkin subspace
        (above). ``"direct"``: one factorization of ``K_dd - lambda_i M_dd``
        per mode and evaluation, and the exact Jacobian by adjoint solves
        (:func:`~cvxupdate.updating._direct_condensation.direct_condensation`):
        the path for hundreds of groups, whose cost per step does not grow
        with ``p``. ``"iterative"``: the direct elimination's steps, each
        mode's expansion by conjugate gradients preconditioned by a
        factorization of one shift's block, the Jacobian through that shift's
        adjoint (with ``p >= r`` to first order in ``lambda_i - sigma``,
        refactored where theta has moved from it and the residual falls
        slowly)
        (:mod:`~cvxupdate.updating._iterative_condensation`; its results carry
        ``details["solves"]``, ``details["cg_iterations"]`` and
        ``details["adjoint_refreshes"]``); it raises
        :class:`~cvxupdate.updating._iterative_condensation.NotDefinite` (a
        ``ReductionError``) where a measured eigenvalue is not below the
        lowest with the test DOFs fixed. ``"auto"``: ``"direct"`` on at most
        ``CONDENSATION_DIRECT_MAX_DOFS`` (10,000) unmeasured DOFs; else, on at
        most ``CONDENSATION_ITERATIVE_MAX_DOFS`` (200,000), ``"iterative"``
        where ``p m > r`` (``p < r``) or ``p >= 3 r``, and where that cannot
        run or does not converge (its converged results above round-off are
        checked against the exact gradient, ``details["stationarity_step"]``)
        the direct elimination (``p >= r``, from where it stopped) or the
        subspace (``details["iterative_attempt"]`` then says why; the direct
        elimination starts at the nominal values where the iterative one came
        to no result); else ``"direct"``
        where ``p >= r`` and ``"subspace"`` below (:func:`choose_elimination`),
        and where that subspace run does not converge with the data reproduced
        (a relative residual of at most ``CONDENSATION_FALLBACK_RESIDUAL``,
        1e-4: exact or nearly exact modes; above it a warning says that the
        direct elimination was not run and how to ask for it), on up
        to ``CONDENSATION_FALLBACK_MAX_DOFS`` unmeasured DOFs, the direct
        elimination from its result, for at most
        ``CONDENSATION_FALLBACK_STEPS`` steps (``details["subspace_attempt"]``:
        the subspace run's ``message``, ``warnings`` and ``theta``); the result's
        ``details["elimination"]`` says which ran.

    Returns
    -------
    UpdateResult
        The subspace path's (the direct elimination's:
        :func:`~cvxupdate.updating._direct_condensation.direct_condensation`):
        ``method="dynamic-condensation"``, ``system=None``;
        ``details["elimination"]`` ``"subspace"`` (``"none"`` with every DOF
        measured, where ``e`` is linear in theta); ``residual_norm``
        is ``sqrt(sum_i ||e_i||^2)``; ``details["expanded"]`` the expanded
        modes, ``details["expansion_error"]`` the largest relative
        preconditioned residual ``||K_dd^{-1} rho_i|| / ||u_i||`` of the
        expansions (round-off when converged), ``details["subspace"]`` the
        subspace size of each outer iteration, ``details["identifiability"]``
        the diagnosis of the Jacobian at the solution, ``details["start"]``
        ``"guyan"`` (the one-shot estimate) or ``"nominal"`` (where the
        condensation residual is lower there, or no estimate could be formed),
        ``details["rejected"]`` how many steps were undone once the subspace
        showed that they raised the residual, ``details["relative_residual"]``
        ``residual_norm`` over ``||K_aa(theta) phi||`` (round-off for exact
        modes; above ``CONDENSATION_RESIDUAL_WARN`` a warning says the data
        are not reproduced: a local minimum, or a model or noise that leaves
        that much), ``details["fixed_interface"]``
        the lowest eigenvalue of the model with the test DOFs fixed,
        ``(K_dd(theta), M_dd)``, over the highest measured one (its Ritz value
        in the subspace: an upper bound; inf with every DOF measured) and
        ``details["fixed_interface_dofs"]``
        the unmeasured DOFs where those below ``CONDENSATION_NEAR_BAND``
        times it move most (where more test DOFs would move them up). A
        result that did not converge with that ratio below
        ``CONDENSATION_NEAR_BAND`` says so in a warning: in the band the
        condensations have poles, just above it the expansions converge
        slowly.
        ``details["dual_errors"]`` the checks, where Gauss-Newton settled with
        a residual above its round-off, that the subspace holds the gradient's
        duals ``D_dd^{-1} D_da e_i`` (their relative error times the relative
        residual; the subspace grows by their corrections until it is within
        the expansions' tolerance: without them the Galerkin Jacobian's
        gradient, not the exact one, vanishes where the run stops).
        ``converged`` is True only when the Gauss-Newton run, the
        expansions and (with a residual above round-off) the duals
        converged. Where the subspace's next growth would take more than
        ``CONDENSATION_MEMORY_FRACTION`` of the memory the process may use (the
        basis and ``p + 1`` reduced group matrices), the element
        strains, where they are kept (a model built from elements), are
        dropped first and the growth goes on from the groups' rows
        (``details["strains_dropped_at"]``, the subspace size then; 0 if
        never); then the subspace is compressed to
        ``CONDENSATION_RESTART_KEEP`` of its vectors, keeping the expansions
        and the lowest Ritz vectors of the model with the test DOFs fixed (a
        thick restart; ``details["compressions"]``, the sizes compressed);
        where even the compressed subspace could not grow it stops, with a
        warning (``details["memory_limited"]``). The first subspace, formed
        before the loop, is not checked.

    Raises
    ------
    DataError, ModelError, BoundsError, OptionError
        On bad input.
    ReductionError
        If ``K_dd`` at the nominal values is singular (the subspace path).
    DataError
        Also where a measured eigenvalue is an eigenvalue of the model with the
        test DOFs fixed at the start (the direct elimination).
    IdentifiabilityError
        If the Jacobian at the start is rank-deficient.

    Examples
    --------
    Paper Problem 2 (five of eight DOFs measured, exact modes 1 and 2):

    >>> import cvxupdate as cu
    >>> tam = cu.problems.kabe_tam()
    >>> res = cu.update(tam.model, tam.exact_modes(2), reduction="dynamic")
    >>> res.theta.round(8).tolist(), res.converged
    ([50.0, 40.0, 60.0, 20.0, 30.0, 10.0], True)
    """
    require_model(model)
    if not isinstance(data, ModalData):
        raise DataError(f"data must be a ModalData, got {type(data).__name__}")
    tol, max_iter = check_iteration(tol, max_iter)
    if not isinstance(backend, str):
        raise OptionError(f"backend must be a string, got {backend!r}")
    if not (isinstance(elimination, str) and elimination in ELIMINATIONS):
        raise OptionError(f"elimination must be one of {list(ELIMINATIONS)}, got {elimination!r}")
    lower, upper = resolve_bounds(bounds, model.nominal, model.names)
    reference = np.clip(model.nominal, lower, upper)
    incomplete = data.dofs is not None and data.n_rows < model.n_dof
    chosen = choose_elimination(elimination, model.n_groups, data.n_rows, model.n_dof - data.n_rows, data.n_modes)
    run_direct = functools.partial(
        direct_condensation, model, data, reference, lower, upper, tol=tol, backend=backend, method=DYNAMIC_CONDENSATION
    )
    if chosen == "direct" and incomplete:
        return run_direct(max_iter=max_iter)
    attempt: dict[str, Any] | None = None
    if chosen == "iterative" and incomplete:
        # Where it does not converge, the direct elimination takes over with many groups (the subspace's steps
        # creep there), the subspace with fewer.
        many_groups = model.n_groups >= data.n_rows
        fallback = ("the direct elimination", "direct") if many_groups else ("the subspace", "subspace")
        try:
            limit = CONDENSATION_CG_AUTO_ITER if elimination == "auto" else None
            iterative = _iterative(model, data, reference, backend, limit, run_direct, max_iter, lower, upper, tol)
        except NotDefinite as error:
            if elimination != "auto":
                raise
            attempt = {"message": str(error)}
        else:
            # As for the subspace's fallback below: not where the data are not reproduced (noisy modes), where no
            # elimination is what stops the run and the other would only take as long to say so.
            # A result that settled where the exact gradient does not vanish is handed on whatever its residual:
            # the other elimination's Jacobian is exact. (_stationary records its step only where it checked a
            # converged result, so a result that carries one and is not converged is one it flagged.)
            reproduced = iterative.details["relative_residual"] <= CONDENSATION_FALLBACK_RESIDUAL
            if iterative.converged or elimination != "auto":
                return iterative
            if not reproduced and "stationarity_step" not in iterative.details:
                note = _no_fallback(iterative, model, data, fallback[0], "the iterative elimination", fallback[1])
                return dataclasses.replace(iterative, warnings=(*iterative.warnings, note))
            attempt = _attempt(iterative)
        if many_groups:  # from where the iterative elimination stopped, where it came to a result
            if attempt.get("theta") is None:
                return _with_attempt(run_direct(max_iter=max_iter), attempt)
            try:
                direct = run_direct(max_iter=max_iter, start=attempt["theta"], start_name="iterative")
            except _DIRECT_FAILURES as error:
                # Whatever stops the direct elimination there, the iterative result stands, with its warnings.
                note = f"the direct elimination from this result could not run ({type(error).__name__}: {error})"
                return dataclasses.replace(iterative, warnings=(*iterative.warnings, note))
            return _with_attempt(direct, attempt)
    result = _subspace_path(model, data, reference, lower, upper, tol, max_iter, backend, refactor)
    if (
        elimination == "auto"
        and incomplete
        and not result.converged
        and model.n_dof - data.n_rows <= CONDENSATION_FALLBACK_MAX_DOFS
        and result.details["relative_residual"] <= CONDENSATION_FALLBACK_RESIDUAL
    ):
        result = _direct_after(result, run_direct, max_iter)
    elif elimination == "auto" and incomplete and not result.converged:
        # Not where the data are not reproduced (noisy modes: 0.85-1.5 % on the plate, 45 % on the 96,000-DOF
        # truss with noise of 1 % of each mode's peak): the elimination is not what stops such a run, and the
        # direct elimination's steps crept there for minutes (RESULTS.md). Not on the largest models either.
        note = _no_fallback(result, model, data, "the direct elimination", "the subspace", "direct")
        result = dataclasses.replace(result, warnings=(*result.warnings, note))
    return _with_attempt(result, attempt)


def _iterative(
    model: ParameterizedModel,
    data: ModalData,
    reference: np.ndarray,
    backend: str,
    limit: int | None,
    run_direct: Callable[..., UpdateResult],
    max_iter: int,
    lower: np.ndarray,
    upper: np.ndarray,
    tol: float,
) -> UpdateResult:
    """The iterative elimination's run, its result checked for stationarity (:func:`_stationary`); its
    factorization and adjoint are released on return, before any elimination that takes over."""
    problem = IterativeCondensation(model, data, reference, backend, max_cg_iterations=limit)
    return _stationary(problem, run_direct(max_iter=max_iter, problem=problem), lower, upper, tol)


def _stationary(
    problem: IterativeCondensation, result: UpdateResult, lower: np.ndarray, upper: np.ndarray, tol: float
) -> UpdateResult:
    """An iterative result that says it converged with its residual above round-off, checked against the exact
    gradient: where the Gauss-Newton step with it (:meth:`IterativeCondensation.stationarity_step`) moves a
    group by more than ``max(CONDENSATION_CHORD_STATIONARY, tol)`` of its value, the steps had settled at their
    Jacobian's own fixed point, and the result says so (not converged, stalled, warned)."""
    at_roundoff = CONDENSATION_ROUNDOFF_SPREAD * CONDENSATION_RESIDUAL_ROUNDOFF
    if not result.converged or result.details["relative_residual"] <= at_roundoff or result.theta is None:
        return result
    move = problem.stationarity_step(result.theta, lower, upper)
    if move <= max(CONDENSATION_CHORD_STATIONARY, tol):
        return dataclasses.replace(result, details=frozen_details({**result.details, "stationarity_step": move}))
    how_far = (
        f"a Gauss-Newton step with it moves a group by {move:.2g} of its value"
        if np.isfinite(move)
        else "the residual with the duals could not be evaluated there"
    )
    warning = (
        f"the iterative elimination's steps settled where the exact gradient does not vanish ({how_far}; relative "
        f"residual {result.details['relative_residual']:.2g}): its adjoint's own fixed point, not the answer; "
        "elimination='direct' steps with the exact Jacobian"
    )
    return dataclasses.replace(
        result,
        converged=False,
        status=STALLED,
        message=f"{result.message}; not stationary",
        warnings=(*result.warnings, warning),
        details=frozen_details({**result.details, "stationarity_step": move}),
    )


def _with_attempt(result: UpdateResult, attempt: dict[str, Any] | None) -> UpdateResult:
    """``result``, saying in its message and ``details["iterative_attempt"]`` that the iterative elimination ran
    first and did not converge, or could not run (``attempt``; None: it did not run)."""
    if attempt is None:
        return result
    note = f"the iterative elimination did not converge or could not run first ({attempt['message']})"
    return dataclasses.replace(
        result,
        message=f"{result.message}; {note}",
        details=frozen_details({**result.details, "iterative_attempt": attempt}),
    )


def _no_fallback(
    result: UpdateResult, model: ParameterizedModel, data: ModalData, skipped: str, after: str, name: str
) -> str:
    """The warning of an ``elimination="auto"`` result (``after``'s) that did not converge and that another
    elimination (``skipped``, by ``elimination=name``) did not take up: why not, and how to ask for it."""
    unmeasured = model.n_dof - data.n_rows
    if unmeasured > CONDENSATION_FALLBACK_MAX_DOFS:
        why = f"{unmeasured} unmeasured DOFs, above CONDENSATION_FALLBACK_MAX_DOFS ({CONDENSATION_FALLBACK_MAX_DOFS})"
    else:
        why = (
            f"it stopped ({result.status}) with the data reproduced only to a relative residual of "
            f"{result.details['relative_residual']:.2g}, above CONDENSATION_FALLBACK_RESIDUAL "
            f"({CONDENSATION_FALLBACK_RESIDUAL:g}), as noisy modes leave it, or a run stopped early"
        )
    return f"{skipped} was not run after {after} ({why}); elimination='{name}' runs it"


def _attempt(result: UpdateResult) -> dict[str, Any]:
    """What a result that another elimination took over keeps of it: its message, warnings, theta, status and
    residual norm."""
    return {
        "message": result.message,
        "warnings": result.warnings,
        "theta": result.theta,
        "status": result.status,
        "residual_norm": result.residual_norm,
    }


def _direct_after(subspace: UpdateResult, run_direct: Callable[..., UpdateResult], max_iter: int) -> UpdateResult:
    """The direct elimination, for at most ``CONDENSATION_FALLBACK_STEPS`` steps, from a subspace result that
    did not converge (``elimination="auto"``, where the result's relative residual is at most
    ``CONDENSATION_FALLBACK_RESIDUAL``): the better of the two by the residual, the direct one where it converged.
    ``run_direct(max_iter=..., start=...)`` is :func:`direct_condensation` with the call's other arguments.

    On a 30,000-DOF truss boom at p = 30 with exact modes the subspace's steps ended 0.08 off after 46 steps,
    not converged, where the direct elimination came back 2.8e-9 off in 4 (RESULTS.md, "Which elimination
    by model size"). Its result says what the subspace did: ``details["subspace_attempt"]`` keeps that run's
    message, warnings, theta, status, residual norm, history and details.
    """
    attempt = {**_attempt(subspace), "history": subspace.history, "details": subspace.details}
    try:
        direct = run_direct(max_iter=min(max_iter, CONDENSATION_FALLBACK_STEPS), start=subspace.theta)
    except _DIRECT_FAILURES as error:
        # Whatever stops the direct elimination (a pole, a lost group, a factorization that fails or does not
        # fit in memory), the subspace's result stands, with its warnings.
        return dataclasses.replace(
            subspace,
            warnings=(
                *subspace.warnings,
                f"the direct elimination from this result could not run ({type(error).__name__}: {error})",
            ),
        )
    # From the subspace's theta the direct steps only lower the exact residual there (its Galerkin value,
    # the subspace result's residual_norm, is not the same number); from the nominal values (the subspace's
    # theta a pole of the exact residual) the two are compared as they are.
    if not direct.converged and direct.details["start"] != "subspace" and direct.residual_norm > subspace.residual_norm:
        return dataclasses.replace(
            subspace,
            warnings=(
                *subspace.warnings,
                f"the direct elimination from this result did not converge either and ended with a larger "
                f"residual ({direct.residual_norm:.3g}); this is the subspace's",
            ),
        )
    note = (
        "the subspace elimination did not converge ("
        + (subspace.warnings[0] if subspace.warnings else "")
        + f"); the direct elimination went on from its result, for at most {CONDENSATION_FALLBACK_STEPS} steps"
    )
    warnings = direct.warnings
    if not direct.converged:
        warnings = (*warnings, f"{note} (details['subspace_attempt'])")
    return dataclasses.replace(
        direct,
        message=f"{direct.message}; {note}",
        warnings=warnings,
        details=frozen_details({**direct.details, "subspace_attempt": attempt}),
    )


def _subspace_path(
    model: ParameterizedModel,
    data: ModalData,
    reference: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    tol: float,
    max_iter: int,
    backend: str,
    refactor: bool,
) -> UpdateResult:
    """The subspace elimination (``elimination="subspace"``), its inputs checked by
    :func:`dynamic_condensation`."""
    condensation = SubspaceCondensation(model, data, reference, backend)
    theta, transform = _guyan_start(condensation, reference, lower, upper)
    condensation.start(reference, theta, transform)
    del transform  # Guyan's n x r T: 2.4 GB at 10^6 DOFs, no longer needed
    state = condensation.evaluate(theta)
    start = "guyan" if theta is not reference else "nominal"
    if theta is not reference:
        # The one-shot estimate carries the TAM's error, which can be larger than the nominal model's (64
        # times theta0 on the 998,400-DOF truss at p = 100): start where the condensation residual is lower.
        at_reference = condensation.evaluate(reference)
        if at_reference is not None and (state is None or residual_cost(at_reference) < residual_cost(state)):
            theta, state, start = reference, at_reference, "nominal"
    if state is None:
        state = _nudge(condensation, theta, lower, upper)
    diagnosis = _diagnose(condensation, state[1])
    diagnosis.require()
    outer = _Outer(memory_limit=condensation.memory_limit)
    history: list[IterationRecord] = []
    state = _converge_at(condensation, theta, state)
    if condensation.factor is None:  # complete data: e is linear in theta, no subspace
        theta, state, status = _gauss_newton(condensation, theta, state, lower, upper, tol, max_iter, history)
        outer.sizes.append(0)
        return _result(condensation, theta, state, status, history, outer, 0.0, lower, upper, tol, start, 1.0)
    # Inexact Gauss-Newton: a step is taken only where the subspace holds the expansions to a fraction of
    # the last step over the Jacobian's condition number (the factor by which the subspace's error enters
    # theta); otherwise the subspace grows there first. Many steps in one inaccurate subspace let theta
    # wander where that subspace's error, not the data, lowers the residual (p = 1000, and 10^6 DOFs).
    # One step per subspace: after a step the subspace grows by the expansions' change along it (the
    # motion load) before the next step, unless it already holds the expansions to convergence; a second
    # step in the same subspace only settles Gauss-Newton on a reduced model that the growth then revises
    # (on the benchmark's 10^5-DOF models at p = 6 it cost the plate 21 % more time and the truss 0-20 %, in
    # as many or more subspaces). Not while the trust region is shrunk after an undone step: there steps in
    # one subspace make the progress.
    condition = max(float(diagnosis.condition_number), 1.0) if np.isfinite(diagnosis.condition_number) else 1e16
    # The expansions' error that theta then carries, at most CONDENSATION_THETA_RTOL.
    converged_at = min(CONDENSATION_EXPANSION_RTOL, CONDENSATION_THETA_RTOL / condition)
    status, step, settled, refactored = OPTIMAL, CONDENSATION_TRUST, False, not refactor
    anchor, growths, steps, radius = theta, 0, 0, CONDENSATION_TRUST
    here: list[float] = []  # the expansion errors at this theta (since the last step)
    # The point before the last step, to judge that step once the subspace has grown where it led.
    before: np.ndarray | None = None
    grown_since_step = exhausted = stepped = False
    while True:
        psi = condensation.shapes(state[2])
        rho = condensation.unmeasured_residual(theta, psi)
        correction = condensation.factor.solve(rho)  # the residuals' corrections
        expansion_error = condensation.relative(correction, psi)
        if exhausted or (expansion_error <= converged_at and settled):
            # Settled where the subspace holds the expansions; with a residual that is not zero the gradient
            # needs the duals too: grow by their corrections and go on, or stop where they are held.
            grown = None
            if not exhausted and growths < max_iter:
                grown = _grow_by_duals(condensation, theta, state, converged_at, outer)
            if grown is not None:
                state = grown[0]
            if grown is None or not grown[1]:  # held, or no growth possible, or a pole of the grown subspace
                break
            settled, anchor, grown_since_step, stepped = False, theta, True, False
            growths += 1
            continue
        target = max(converged_at, CONDENSATION_FORCING * step / condition)
        forced = stepped and expansion_error > converged_at and growths < max_iter
        if settled or expansion_error > target or forced:
            outer.sizes.append(condensation.size)
            outer.expansion_errors.append(expansion_error)
            outer.thetas.append(theta.copy())
            here.append(expansion_error)
            if growths >= max_iter or _stagnated(here):
                # Out of subspaces, or round-off: the expansions no longer improve at this theta. Settled there,
                # the duals are checked as above.
                grown = None
                if settled and growths < max_iter:
                    grown = _grow_by_duals(condensation, theta, state, converged_at, outer)
                if grown is not None:
                    state = grown[0]
                if grown is None or not grown[1]:
                    break
                settled, anchor, grown_since_step, stepped, here = False, theta, True, False, []
                growths += 1
                continue
            added = (1 + CONDENSATION_KRYLOV_STEPS) * condensation.lam.size
            needed = condensation.bytes_at(condensation.size + added)
            if needed > outer.memory_limit:
                compressed = _make_room(condensation, theta, state, added, outer)
                if compressed is None:
                    outer.memory_needed = needed  # the next growth would not fit: stop here, and say so
                    break
                if compressed is not state:
                    # Compressed: the subspace no longer holds the expansions at the point before the last
                    # step (that step is not judged again), and its errors at theta start afresh.
                    state, before, here = compressed, None, []
            # The expansions' change since the subspace last grew (the direction in which it must hold them
            # next), and more Krylov vectors of each mode's own preconditioned operator
            # K_ref^{-1} D_dd(theta, lambda_i).
            load = condensation.motion(anchor, theta, psi)
            vectors = [correction, condensation.factor.solve(load) if np.any(load) else load]
            for _ in range(CONDENSATION_KRYLOV_STEPS - 1):
                vectors.append(condensation.factor.solve(condensation.apply_dynamic(theta, vectors[-2])))
            if condensation.grow(vectors) == 0:
                break
            growths, anchor, grown_since_step, stepped = growths + 1, theta, True, False
            refreshed = condensation.evaluate(theta)
            if refreshed is None:  # theta sits on a pole of the grown subspace: keep the last evaluation
                errors_, jacobian_, c_ = state
                state = (errors_, jacobian_, np.vstack([c_, np.zeros((condensation.size - c_.shape[0], c_.shape[1]))]))
                break
            state, settled = refreshed, False
            continue
        if before is not None and grown_since_step:
            # The last step was taken in a subspace that did not yet hold the expansions where it led: judge
            # it again now that it does. Where it raised the residual it is undone and the trust region
            # shrinks (a trust-region method on the exact residual, whose value is known only once the
            # subspace holds the expansions there).
            at_before = condensation.evaluate(before, jacobian=False)
            if at_before is not None and residual_cost(at_before) < residual_cost(state):
                at_before = condensation.evaluate(before)
                assert at_before is not None, "the same theta and subspace evaluated a moment ago"
                if history and np.array_equal(history[-1].theta, theta):
                    history.pop()  # the step is undone
                theta, state, radius, here, settled = before, at_before, radius / 4, [], False
                outer.rejected += 1
                before = None
                if radius < CONDENSATION_MIN_TRUST:
                    status, exhausted = STALLED, True  # measured once more at theta, then the end
                continue
            radius = min(2 * radius, CONDENSATION_TRUST)
        if steps >= max_iter:
            status = MAX_ITER
            break
        # A trust region: the subspace holds the expansions near the theta it was grown at, so one step
        # may move each value by at most ``radius`` (at most CONDENSATION_TRUST) of its size.
        reach = radius * np.maximum(np.abs(theta), np.abs(model.nominal))
        box_lower, box_upper = np.maximum(lower, theta - reach), np.minimum(upper, theta + reach)
        state = _grow_before_step(condensation, theta, state, box_lower, box_upper, outer)
        previous = theta
        theta, state, status = _gauss_newton(condensation, theta, state, box_lower, box_upper, tol, 1, history)
        steps += 1
        step = relative_change(theta, previous)
        before, grown_since_step, stepped = previous, False, step > tol and radius >= CONDENSATION_TRUST
        if step > 0:
            here = []
        # Settled: the step was at most tol (or the residual at round-off), or no step lowers the residual
        # in this subspace; either way only a larger subspace can tell more. A step cut by the trust region
        # has not settled, however short (the region shrinks after a rejected step).
        settled = status != MAX_ITER and not (step > 0 and at_box_edge(theta, box_lower, box_upper, lower, upper))
        if status == MAX_ITER:
            status = OPTIMAL
        if not refactored:
            # The preconditioner's quality is the distance of theta from its reference: factor K_dd once
            # more after the first step (kept only where it is definite; the bounds need not make it so).
            condensation.refactor(theta)
            refactored = True
    if status == OPTIMAL and not settled:
        status = MAX_ITER  # the subspace stopped growing (or the step limit came) before Gauss-Newton settled
    if not outer.sizes or outer.sizes[-1] != condensation.size:
        outer.sizes.append(condensation.size)
    return _result(
        condensation, theta, state, status, history, outer, expansion_error, lower, upper, tol, start, converged_at
    )


def _grow_before_step(
    condensation: SubspaceCondensation,
    theta: np.ndarray,
    state: tuple,
    lower: np.ndarray,
    upper: np.ndarray,
    outer: _Outer,
) -> tuple:
    """Grow the subspace, before a Gauss-Newton step from ``theta`` within ``lower`` and ``upper``, by the
    expansions' derivatives along the step and along the Jacobian's CONDENSATION_WEAK_DIRECTIONS weakest
    directions (each ``K_ref^{-1}`` of its :meth:`~SubspaceCondensation.derivative_load`, one vector per mode);
    the state at ``theta`` in the grown subspace (the old one, its coefficients padded, where the grown
    one puts ``theta`` on a pole). The growth after the step still takes the motion load along it (with
    ``theta``'s expansions): leaving it out cost the 998,400-DOF run three more steps (RESULTS.md).

    The Galerkin Jacobian is the derivative of the residual in the subspace: it differs from the exact
    one along a direction by the part of the expansions' derivative along it that the subspace misses,
    and the step takes that error divided by the direction's singular value. On the 96,000-DOF truss
    with 60 test DOFs (p = 20) the step from 0.32 off came to 0.29 off in the subspace the path had
    grown, and to 0.095 in the run's final one at the same theta, with the same residual (RESULTS.md).
    Only where the lowest Ritz value of the model with the test DOFs fixed lies above the highest measured
    eigenvalue and below CONDENSATION_WEAK_BAND times it: there ``K_ref^{-1}``, which builds the subspace,
    approximates each mode's ``D_dd^{-1}`` worst. Farther above the band the growths after each step
    hold those derivatives well enough (on the benchmark's 10^5-DOF models the growth took fewer steps
    but up to twice the time); in the band (poles) it made a run that fails anyway slower and farther
    off. And not where it would pass the memory limit: the step is then taken in the subspace as it is.
    """
    ratios, _ = condensation.fixed_interface(theta, below=-np.inf)
    if not ratios.size or not 1.0 < ratios.min() < CONDENSATION_WEAK_BAND:
        return state
    errors, jacobian, coefficients = state
    norms = safe_column_norms(jacobian)
    _, _, weak = np.linalg.svd(jacobian / norms, full_matrices=False)
    directions = [row / norms for row in weak[weak.shape[0] - min(CONDENSATION_WEAK_DIRECTIONS, weak.shape[0]) :]]
    # Along the step too: without it the 998,400-DOF run ended 0.30 off, not 1.6e-6 (RESULTS.md).
    step = bounded_gauss_newton_step(jacobian, errors, theta, lower, upper)
    if np.any(step):
        directions.append(step)
    added = len(directions) * condensation.lam.size
    if condensation.bytes_at(condensation.size + added) > outer.memory_limit:
        compressed = _make_room(condensation, theta, state, added, outer)
        if compressed is None:
            return state
        errors, jacobian, coefficients = state = compressed
    psi = condensation.shapes(coefficients)
    vectors = [condensation.factor.solve(condensation.derivative_load(direction, psi)) for direction in directions]
    if condensation.grow(vectors) == 0:
        return state
    refreshed = condensation.evaluate(theta)
    if refreshed is None:
        padding = np.zeros((condensation.size - coefficients.shape[0], coefficients.shape[1]))
        return errors, jacobian, np.vstack([coefficients, padding])
    return refreshed


def _grow_by_duals(
    condensation: SubspaceCondensation, theta: np.ndarray, state: tuple, converged_at: float, outer: _Outer
) -> tuple[tuple, bool] | None:
    """Check, where Gauss-Newton settled, that the subspace holds the gradient's duals, and grow it by their
    corrections where it does not: ``(state, True)`` with the state at ``theta`` in the grown subspace,
    ``(state, False)`` where the grown subspace puts ``theta`` on a pole (the last evaluation, its
    coefficients padded), or None where no growth is needed or possible (held, at round-off, no longer
    improving, a pole of the reduced model, or nothing new to add). The check's finding is recorded in
    ``outer`` for :func:`_gradient_unheld`.

    The gradient's error from the duals' is about their relative error times the residual's relative size
    (the duals are ``D_dd^{-1} D_da e_i``): held where that product is at most ``converged_at``, the
    expansions' own tolerance, where the residual is at its round-off (:func:`_residual_at_round_off`), and
    where the checks no longer halve the product (:func:`_stagnated`) with the duals' own relative error at
    most CONDENSATION_ROUNDOFF (their round-off, as for the expansions).
    """
    relative = _relative_residual(condensation, theta, state[0])
    if _residual_at_round_off(relative, converged_at):
        return None
    outer.dual_checked_at, outer.dual_held = theta.copy(), False
    dual = _dual_correction(condensation, theta, state)
    if dual is None:
        return None
    correction, dual_error = dual
    outer.dual_errors.append(dual_error * relative)
    stagnated = _stagnated(outer.dual_errors)
    outer.dual_held = outer.dual_errors[-1] <= converged_at or (stagnated and dual_error <= CONDENSATION_ROUNDOFF)
    if outer.dual_held or stagnated or condensation.grow(correction) == 0:
        return None
    refreshed = condensation.evaluate(theta)
    if refreshed is None:
        errors, jacobian, coefficients = state
        padding = np.zeros((condensation.size - coefficients.shape[0], coefficients.shape[1]))
        return (errors, jacobian, np.vstack([coefficients, padding])), False
    return refreshed, True


def _residual_at_round_off(relative: float, converged_at: float) -> bool:
    """Whether the relative residual is at most ``converged_at`` or CONDENSATION_RESIDUAL_ROUNDOFF: exact
    modes at the answer, where the duals are those of round-off and the gradient needs none."""
    return relative <= max(converged_at, CONDENSATION_RESIDUAL_ROUNDOFF)


def _gradient_unheld(
    condensation: SubspaceCondensation, theta: np.ndarray, errors: np.ndarray, converged_at: float, outer: _Outer
) -> str | None:
    """Why the result's gradient is not known to be the exact one (None where it is): its residual is above
    round-off and the duals were either not checked at this theta or found wanting there."""
    if condensation.factor is None:
        return None
    if _residual_at_round_off(_relative_residual(condensation, theta, errors), converged_at):
        return None
    checked_here = outer.dual_checked_at is not None and np.array_equal(outer.dual_checked_at, theta)
    if checked_here and outer.dual_held:
        return None
    if checked_here and outer.dual_errors:
        return f"their error times the relative residual {outer.dual_errors[-1]:.3g}, above {converged_at:.3g}"
    return "not checked at the result: the run stopped first (out of growths, a pole, or no growth possible)"


def _dual_correction(condensation: SubspaceCondensation, theta: np.ndarray, state: tuple) -> tuple | None:
    """The duals' preconditioned residuals ``K_ref^{-1} (D_dd z_i - D_da e_i)`` (n_d, m) at ``theta``
    (:meth:`SubspaceCondensation.dual_residual`) and the duals' relative error (the largest
    ``||correction_i|| / ||z_i||``); None at a pole of the reduced model."""
    dual = condensation.dual_residual(theta, state[0])
    if dual is None:
        return None
    duals, residual = dual
    correction = condensation.factor.solve(residual)
    sizes = np.linalg.norm(duals, axis=0)
    return correction, float(np.max(np.linalg.norm(correction, axis=0) / np.where(sizes > 0, sizes, 1.0)))


def _relative_residual(condensation: SubspaceCondensation, theta: np.ndarray, errors: np.ndarray) -> float:
    """``||e|| / ||K_aa(theta) phi||``: the residual over the size of its terms."""
    return relative_residual(errors, condensation.residual_scale(theta))


def _make_room(
    condensation: SubspaceCondensation, theta: np.ndarray, state: tuple, added: int, outer: _Outer
) -> tuple | None:
    """Make room in the memory limit for a growth by ``added`` vectors: drop the element strains where that
    is enough (``state`` itself comes back), else compress the subspace (:meth:`SubspaceCondensation.compress`,
    keeping CONDENSATION_RESTART_KEEP of it) and return the state at ``theta`` there (the same residual and
    expansions, the Jacobian of the smaller subspace; at a pole of it, the last evaluation with its
    coefficients mapped); None where it would not fit even so, or where the subspace has not grown since it
    was last compressed."""
    q, m = condensation.size, condensation.lam.size
    if condensation.strain_b and condensation.bytes_at(q + added, strains=False) <= outer.memory_limit:
        # The element strains (as many rows as elements, more than the basis's on a truss) go first: the row
        # form needs none, and the subspace grows on, with more flops per growth.
        condensation.drop_strains()
        outer.strains_dropped_at = q
        return state
    keep = int(CONDENSATION_RESTART_KEEP * q) - m
    if (
        keep < m
        or q == outer.compressed_at
        or condensation.bytes_at(keep + m + added, strains=False) > outer.memory_limit
    ):
        return None
    if condensation.strain_b and condensation.bytes_at(keep + m + added) > outer.memory_limit:
        condensation.drop_strains()  # the compressed subspace fits without them only: both
        outer.strains_dropped_at = q
    transform = condensation.compress(theta, state[2], keep)
    if transform is None:
        return None
    outer.compressions.append(q)
    outer.compressed_at = condensation.size
    refreshed = condensation.evaluate(theta)
    if refreshed is None:  # theta on a pole of the compressed subspace: the last evaluation, its coefficients mapped
        errors, jacobian, coefficients = state
        return errors, jacobian, transform.T @ coefficients
    return refreshed


def _converge_at(condensation: SubspaceCondensation, theta: np.ndarray, state: tuple) -> tuple:
    """Grow the subspace at the start until it holds the expansions at ``theta`` to CONDENSATION_START_RTOL
    (preconditioned Krylov steps, m solves each), before any step of theta relies on it."""
    if condensation.factor is None:
        return state
    for _ in range(CONDENSATION_START_STEPS):
        psi = condensation.shapes(state[2])
        correction = condensation.factor.solve(condensation.unmeasured_residual(theta, psi))
        if condensation.relative(correction, psi) <= CONDENSATION_START_RTOL or condensation.grow(correction) == 0:
            break
        refreshed = condensation.evaluate(theta)
        if refreshed is None:
            break
        state = refreshed
    return state


def _guyan_start(
    condensation: SubspaceCondensation, reference: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray | None]:
    """The one-shot Guyan estimate (Eq. 22) through the same factorization, moved into the bounds (the
    reference (nominal) values where it cannot be formed), and Guyan's ``T`` where the fit formed it."""
    if condensation.condensation is None:
        return reference, None
    reduction = Reduction("guyan", condensation.a, condensation=condensation.condensation)
    try:
        system = build_system(condensation.model, condensation.data, reduction, check=False)
        try:
            theta = np.asarray(solve(system, "normal").theta)
        except SolverError:
            theta = np.asarray(solve(system, "lstsq").theta)
    except (IdentifiabilityError, SolverError, DataError):
        return reference, reduction.transform
    theta = np.clip(theta, lower, upper)
    if condensation.evaluate(theta) is None or not np.all(np.isfinite(theta)):
        return reference, reduction.transform
    return theta, reduction.transform


def _nudge(condensation: SubspaceCondensation, theta: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> tuple:
    """The start sits on a pole of a reduced condensation (lambda_i a fixed-interface eigenvalue): move off it."""
    for scale in (1e-8, 1e-6, 1e-4):
        trial = np.clip(theta * (1 + scale), lower, upper)
        state = condensation.evaluate(trial)
        if state is not None:
            return state
    raise DataError(
        "a measured eigenvalue coincides with an eigenvalue of the model with the test DOFs fixed: "
        "its unmeasured components are not determined; measure other DOFs"
    )


def _stagnated(errors: list[float]) -> bool:
    """The expansions' error no longer falls: the last three subspaces did not halve the lowest before them."""
    return len(errors) > CONDENSATION_STAGNATION and min(errors[-CONDENSATION_STAGNATION:]) > 0.5 * min(
        errors[:-CONDENSATION_STAGNATION]
    )


def _diagnose(condensation: SubspaceCondensation, jacobian: np.ndarray):
    model = condensation.model
    return diagnose_matrix(
        jacobian,
        model.nominal,
        model.names,
        n_test_dofs=condensation.a.size,
        n_modes=condensation.lam.size,
        subject="J",
    )


def _gauss_newton(
    condensation: SubspaceCondensation,
    theta: np.ndarray,
    state: tuple,
    lower: np.ndarray,
    upper: np.ndarray,
    tol: float,
    max_iter: int,
    history: list[IterationRecord],
) -> tuple[np.ndarray, tuple, str]:
    # The residual is the sum of K_aa phi and terms that cancel it: its round-off is a fraction of that size.
    floor = (CONDENSATION_RESIDUAL_ROUNDOFF * condensation.residual_scale(theta)) ** 2
    return bounded_descent(condensation.evaluate, theta, state, lower, upper, tol, max_iter, history, floor)


def _result(
    condensation: SubspaceCondensation,
    theta: np.ndarray,
    state: tuple,
    status: str,
    history: list[IterationRecord],
    outer: _Outer,
    expansion_error: float,
    lower: np.ndarray,
    upper: np.ndarray,
    tol: float,
    start: str,
    converged_at: float,
) -> UpdateResult:
    model = condensation.model
    loop_theta = theta  # the duals were checked at the loop's theta, before it is snapped to the bounds
    theta, active = snap_to_bounds(theta, lower, upper, value_tolerance(theta, DYNAMIC_RESIDUAL_ACTIVE_RTOL))
    expanded = expansion_error <= converged_at or (
        _stagnated(outer.expansion_errors) and min(outer.expansion_errors) <= CONDENSATION_ROUNDOFF
    )
    limits = "max_iter steps and growths, or before the subspace could grow no further"
    warnings = stop_warnings(status, history, tol, limits)
    if not expanded:
        warnings += (
            f"the expansions of the unmeasured DOFs did not converge (relative error {expansion_error:.3g} "
            f"after {len(outer.sizes)} subspaces of up to {condensation.size} vectors): theta carries that error",
        )
    if outer.memory_needed:
        warnings += (
            f"the subspace stopped growing at {condensation.size} vectors: the next growth would need "
            f"{outer.memory_needed / 2**30:.1f} GiB (the basis and the p + 1 = {model.n_groups + 1} reduced group "
            f"matrices), above the limit of {outer.memory_limit / 2**30:.1f} GiB "
            f"(CONDENSATION_MEMORY_FRACTION, {CONDENSATION_MEMORY_FRACTION:.0%}, of the memory this process may "
            "use); fewer groups (merge groups the data cannot tell apart) or more test DOFs need a smaller "
            "subspace",
        )
    # Judged only where the run otherwise converged: a run cut short says so already, and its gradient was not
    # the point.
    unheld = _gradient_unheld(condensation, loop_theta, state[0], converged_at, outer)
    if unheld is not None and status == OPTIMAL and expanded:
        warnings += (
            f"the subspace does not hold the gradient's duals ({unheld}): with a residual that is not zero, "
            "theta may sit where the subspace's Jacobian, not the data's, makes the gradient vanish; "
            "elimination='direct' forms the exact one",
        )
    converged = status == OPTIMAL and expanded and unheld is None
    if not converged and condensation.factor is not None and model.n_groups >= condensation.a.size:
        warnings += (
            f"with p = {model.n_groups} groups and r = {condensation.a.size} test DOFs (p >= r) the subspace's "
            "Jacobian may need the expansions' derivatives along more directions than it holds; "
            "elimination='direct' (a factorization per mode and step, the exact Jacobian; the default "
            "elimination='auto' takes it where p >= r or the model is small, unless the iterative elimination "
            "runs and converges first, from p >= 3 r) converged on the benchmark's "
            "p = 300 and 1000 cases where this crept or did not converge (RESULTS.md, 'Many groups')",
        )
    ratios, near_dofs = condensation.fixed_interface(theta, CONDENSATION_NEAR_BAND)
    lowest = float(ratios[0]) if ratios.size else np.inf
    if not converged:
        warnings += fixed_interface_warnings(ratios, near_dofs)
    errors, jacobian, coefficients = state
    relative = _relative_residual(condensation, theta, errors)
    remedy = "; a start nearer the answer (model.with_nominal) or method='dynamic-residual' may find another"
    warnings += residual_warnings(relative, remedy)
    details = {
        "elimination": "subspace" if condensation.factor is not None else "none",  # "none": every DOF measured
        "expanded": ModalData(condensation.shapes(coefficients), condensation.data.eigenvalues),
        "expansion_error": expansion_error,
        "dual_errors": tuple(outer.dual_errors),
        "subspace": tuple(outer.sizes),
        "errors": tuple(outer.expansion_errors),
        "thetas": tuple(outer.thetas),
        "iterations": len(history),
        "identifiability": _diagnose(condensation, jacobian),
        "start": start,
        "rejected": outer.rejected,
        "memory_limited": bool(outer.memory_needed),
        "strains_dropped_at": outer.strains_dropped_at,
        "compressions": tuple(outer.compressions),
        "fixed_interface": lowest,
        "relative_residual": relative,
        "fixed_interface_dofs": tuple(int(dof) for dof in near_dofs),
    }
    message = (
        f"dynamic condensation by Gauss-Newton from the {start} start in {len(outer.sizes)} subspace(s) of up to "
        f"{condensation.size} vectors, {len(history)} step(s); expansion error {expansion_error:.3g}"
    )
    return group_result(
        model,
        theta,
        method=DYNAMIC_CONDENSATION,
        message=message,
        residual_norm=float(np.linalg.norm(errors)),
        active_bounds=active,
        details=details,
        status=status,
        system=None,
        history=tuple(history),
        converged=converged,
        warnings=warnings,
    )


def check_dynamic_options(keywords: Mapping[str, Any], defaults: Mapping[str, Any]) -> None:
    """The options of :func:`cvxupdate.update` that ``reduction="dynamic"`` does not take, refused by name.

    It takes ``bounds``, ``tol``, ``max_iter`` and ``backend``; ``method`` may
    stay ``"normal"`` or be ``"lstsq"`` (its steps are least-squares solves).

    Raises
    ------
    OptionError
    """
    method = keywords["method"]
    if not (isinstance(method, str) and method in ("normal", "lstsq")):
        raise OptionError(
            f"reduction='dynamic' is the exact path, solved by its own bounded Gauss-Newton: method={method!r} "
            "does not apply (leave method at 'normal'; bounds are honoured)"
        )
    given = [
        name
        for name in ("weights", "regularization", "lam", "sign", "solver_options")
        if keywords[name] is not None and keywords[name] is not defaults[name]
    ]
    if keywords["psd"] is not False:
        given.append("psd")
    if keywords["iterate"] is not False:
        given.append("iterate")
    if keywords["assembly"] != defaults["assembly"]:
        given.append("assembly")
    if given:
        raise OptionError(
            f"{sorted(given)} are options of the stacked-system fit, not of reduction='dynamic' (the exact path "
            "takes bounds, tol, max_iter and backend; it iterates by itself)"
        )
