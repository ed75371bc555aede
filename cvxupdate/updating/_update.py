"""One call from model and measured modes to the updated model."""

from __future__ import annotations

import functools
import inspect
from collections.abc import Mapping
from dataclasses import replace
from types import MappingProxyType
from typing import Any

from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel
from ..reduction._base import Reduction, ReductionSpec
from ..result import UpdateResult, canonical_method
from ..solvers._solve import solve_system
from ..solvers.bounds import Bounds, resolve_bounds
from ..system._build import build_system
from ..system.validation import check_modes
from ._dynamic_condensation import DYNAMIC_REDUCTION, check_dynamic_options, dynamic_condensation
from ._dynamic_residual import dynamic_residual
from ._ml import ML, check_refine, refine_ml, with_bound_covariance, with_noise_covariance
from ._options import UPDATE_METHODS, UpdateOptions, read_update_options
from ._reduction_error import with_reduction_error
from .iterated import iterate_reduction

__all__ = ["UPDATE_DEFAULTS", "UPDATE_KEYWORDS", "UPDATE_METHODS", "update"]


def update(
    model: ParameterizedModel,
    data: ModalData,
    *,
    reduction: ReductionSpec = "guyan",
    method: str = "normal",
    bounds: Bounds = None,
    solver_options: Mapping[str, Any] | None = None,
    iterate: bool = False,
    tol: float = 1e-10,
    max_iter: int = 50,
    weights: Any = None,
    regularization: str | None = None,
    lam: Any = None,
    sign: str | None = None,
    psd: bool | float = False,
    assembly: str = "auto",
    backend: str = "auto",
    elimination: str = "auto",
    refine: str | None = None,
    noise: Any = None,
) -> UpdateResult:
    """Correct the group values of ``model`` so that it reproduces the measured modes.

    The submatrix method: reduce the model to the test DOFs (Eq. 7-13), stack
    ``L s = r`` (Eq. 14-20), check identifiability (Eq. 21), solve in the
    least-squares sense (Eq. 22 or its alternatives) and return
    ``K = K_a + sum_j s_j K_j`` (Eq. 3). No eigensolution, no iteration (unless
    ``iterate=True`` rebuilds the reduction, or ``method="dynamic-residual"``).

    Parameters
    ----------
    model : ParameterizedModel
        The analytical model; its nominal values are ``theta0``.
    data : ModalData
        Measured shapes at the test DOFs and eigenvalues.
    reduction : None, "guyan", "irs", "serep", "dynamic", (name, options), Reduction or callable, default "guyan"
        The test-analysis model (:func:`cvxupdate.guyan`, :func:`cvxupdate.irs`,
        :func:`cvxupdate.serep`; options as ``("serep", {"n_modes": 3})``).
        Ignored when the modes cover every DOF, and by the dynamic residual.
        ``"dynamic"`` is the exact path for incomplete DOFs: each mode's own
        dynamic condensation, iterated to convergence in a subspace grown with
        one factorization, or with one factorization per mode and step
        (``elimination``;
        :func:`cvxupdate.updating._dynamic_condensation.dynamic_condensation`;
        it takes ``bounds``, ``tol``, ``max_iter``, ``backend`` and ``elimination``).
    method : {"normal", "lstsq", "cvxpy", "dynamic-residual"}, default "normal"
        The first three solve the stacked system (see :func:`cvxupdate.solve`);
        ``"dynamic-residual"`` keeps the unmeasured mode components as
        unknowns instead of reducing the model
        (:func:`cvxupdate.methods.dynamic_residual`).
    bounds : None, (lower, upper), cu.bounds.relative(...) or cu.bounds.physical()
        Bounds on ``theta`` (``method="cvxpy"`` or ``"dynamic-residual"``);
        e.g. ``(0, None)`` keeps every group value non-negative.
    solver_options : mapping, optional
        Passed to ``cvxpy.Problem.solve`` (``method="cvxpy"``).
    iterate : bool, default False
        Iterated TAM: rebuild the reduction from the corrected stiffness and
        fit again until theta settles (:func:`cvxupdate.iterated.iterate_reduction`);
        the result's ``history`` and ``converged`` record the iteration.
    tol : float, default 1e-10
        For ``iterate=True`` and the dynamic residual: stop when the relative
        change of theta falls to ``tol`` or below.
    max_iter : int, default 50
        For ``iterate=True`` and the dynamic residual: at most this many fits or steps.
    weights, regularization, lam, sign, psd
        The convex variants (the first three methods): weights of the
        equations, Tikhonov or L1 regularization with ``lam`` a number or a rule
        ("gcv", "lcurve", "discrepancy"), the sign of the changes, and the
        definiteness of the reduced stiffness; see :func:`cvxupdate.solve`.
    assembly : {"auto", "elements", "columns", "adjoint"}, default "auto"
        How ``L`` is formed; see :func:`cvxupdate.build_system`.
    backend : {"auto", "cholmod", "pardiso", "superlu"}, default "auto"
        The sparse factorization of ``K_dd`` for the Guyan reduction
        (:func:`cvxupdate.factorization.factorize`).
    elimination : {"auto", "subspace", "direct", "iterative"}, default "auto"
        ``reduction="dynamic"`` only: how each mode's unmeasured DOFs are
        eliminated. ``"subspace"``: in one Galerkin subspace grown with one
        factorization of ``K_dd`` (fast with tens to a hundred groups).
        ``"iterative"``: each mode's expansion by conjugate gradients
        preconditioned by a factorization of ``K_dd - sigma M_dd``, the
        Jacobian through that shift's adjoint (``r`` solves; with ``p >= r``
        to first order in ``lambda_i - sigma``, ``2 r`` solves, and ``r`` more
        with a new factorization wherever theta has left the factored values
        and the residual falls slowly) with the exact gradient: where every measured
        eigenvalue lies below the lowest of the model with the test DOFs
        fixed (else it raises, naming the others).
        ``"direct"``: one factorization of ``K_dd - lambda_i M_dd`` per mode
        and evaluation, and the exact Jacobian by ``min(p, r)`` solves per mode,
        whatever the number of groups: for hundreds of groups or more, where
        the subspace's Jacobian misleads the steps (RESULTS.md: p = 1000).
        ``"auto"``: ``"direct"`` on at most 10,000 unmeasured DOFs (where its
        factorizations are cheap, and with noisy modes that the model
        reproduces it was the faster and ended at stationarity), else, up to
        200,000, ``"iterative"`` where ``p m > r`` or ``p >= 3 r`` (on the
        10^5-DOF benchmarks at p = 100 about half the subspace's time, at
        p = 1000 a fourth to a sixth of the direct elimination's), going on with the
        direct elimination (``p >= r``) or the subspace where it cannot run or
        does not converge with the data reproduced
        (``details["iterative_attempt"]``; also where a converged iterative
        result fails its check against the exact gradient,
        ``details["stationarity_step"]``), else ``"direct"`` where ``p >= r``
        and ``"subspace"`` below,
        which the direct elimination takes up from its result where it did not
        converge (for at most five steps, up to 2,000,000 unmeasured DOFs,
        where the data are reproduced to a relative residual of 1e-4: exact or
        nearly exact modes; otherwise a warning says so);
        ``details["elimination"]`` says which ran.
    refine : None or "ml", default None
        ``"ml"`` refines the fast estimate to the maximum-likelihood estimate
        under ``noise`` (the weighted output-error fit, one eigensolution per
        step, with MAC pairing, a trust region and the bounds in every step;
        ``cvxupdate.updating._ml``); its ``covariance`` is the Cramer-Rao bound
        at the solution (:func:`cvxupdate.crlb`) and its ``method`` ``"ml"``.
    noise : NoiseModel, mapping, float or (shapes, frequency), optional
        The measurement noise (:class:`cvxupdate.NoiseModel`). With it, a
        plain (unweighted, unregularized) stacked-system fit reports the
        first-order covariance of the equation-error estimate under this noise
        (the sandwich form, noise in ``L`` and ``r``), and ``refine="ml"`` weighs
        its residuals by it. With ``refine="ml"``, ``bounds`` hold in every
        step of the refinement; a fast method that takes none (``"normal"``,
        ``"lstsq"``) is then run without them and its estimate projected onto them.

    Returns
    -------
    UpdateResult
        A one-shot fit through a TAM carries ``reduction_error``, the
        a-posteriori estimate of its reduction error, and a warning naming
        ``reduction="dynamic"`` when it exceeds ``REDUCTION_ERROR_WARN``.

    Notes
    -----
    Which path when, for modes measured at some DOFs only:

    - ``reduction="guyan"`` (default), one shot: fastest (about the cost of
      one factorization of ``K_dd``) and exact only when the modes' inertia at
      the unmeasured DOFs is negligible; read ``reduction_error``: with 300 of
      10^5 DOFs measured it was 1e-3..1e-2 and theta was off by 1e-2..3e-1
      even with exact modes (``benchmarks/RESULTS.md``);
    - ``reduction="dynamic"``: no reduction error (theta to round-off with
      exact modes: 8.9e-13 to 5.2e-9 on the benchmark's 10^5-DOF models with
      p = 6 and 100); two factorizations and a growing subspace of block
      solves, 7-15 times the floor there (``benchmarks/RESULTS.md``); use it
      whenever the one-shot fit warns, or for the answer. With at least three
      times as many groups as test DOFs on 10^4 to 2 x 10^5 unmeasured DOFs it takes
      the iterative elimination with its adjoint refreshed
      (``elimination="auto"``): at p = 1000 on the 96,000-DOF truss 6.1e-7
      off, at that problem's floor, in 9.0-11.2 times the floor, and on the
      100,800-DOF plate 1.0e-8 in 14.4-21.4 (the direct elimination: 81 and 87
      times). On at most 10,000 unmeasured DOFs, with
      ``r <= p < 3 r``, or with ``p >= r`` above 2 x 10^5, it factors each
      mode's block per step instead;
      with noisy modes that the model reproduces, on 10^3-10^4 DOFs, that was
      up to 74 times faster than the subspace. It does not
      converge (and says so: ``converged`` False, a warning) where the model
      with the test DOFs fixed resonates just above the measured band (10^6
      DOFs, 300 test DOFs: the subspace ended 1.7e-6 off; the direct steps
      that then take over, at most five, came to 6.7e-7 in 54 times the
      floor, still flagged not converged);
    - with noisy shapes every one of these is an equation-error fit, biased
      by the noise (the group values shrink): give ``noise=`` (each result is
      then tested against it, ``details["chi2"]``, and warns where it is
      refuted) and ``refine="ml"``, the maximum-likelihood estimate (one
      eigensolution per evaluation; at the Cramer-Rao bound on the benchmark's
      noisy 10^5-DOF cases, where the fits above were 7.8-744 bounds off);
    - ``method="dynamic-residual"``: the same exactness with a least-squares
      fit of every row of Eq. (2) (a different weighting of noisy data), one
      sparse LU per mode and step: small models;
    - ``iterate=True`` with ``"serep"``: exact at its fixed point, but each
      fit needs an eigensolution and the iteration can diverge.

    Raises
    ------
    OptionError, BoundsError
        Before any work, on a bad option (the rule is in :mod:`cvxupdate.errors`).
    ModelError, DataError, ReductionError
        On a bad model, bad data, or a model that cannot be reduced to the test DOFs.
    IdentifiabilityError
        When the data cannot determine every group (see :func:`cvxupdate.identifiability`).
    SolverError
        When the solver runs and fails (see :func:`cvxupdate.solve`).

    Examples
    --------
    >>> import cvxupdate as cu
    >>> problem = cu.problems.kabe_8dof()
    >>> data = problem.simulated.select([0])
    >>> res = cu.update(problem.model, data)
    >>> round(float(res.theta[5]), 1)        # k6 < 0: physically unrealizable
    -2.5
    >>> res = cu.update(problem.model, data, method="cvxpy", bounds=(0, None))
    >>> float(res.theta[5]), int(res.active_bounds[5])
    (0.0, -1)

    Problem 2 (five of eight DOFs measured): the iterated SEREP TAM and the
    dynamic residual leave no reduction error.

    >>> tam = cu.problems.kabe_tam()
    >>> res = cu.update(tam.model, tam.exact_modes(2), reduction="serep", iterate=True)
    >>> res.theta.round(8).tolist(), res.converged
    ([50.0, 40.0, 60.0, 20.0, 30.0, 10.0], True)
    """
    # The keyword-only parameters of this signature are the one list of update's options; all of them are
    # checked here, before any work (bounds and sign against the model when it is one).
    keywords = {name: value for name, value in locals().items() if name in UPDATE_KEYWORDS}
    noise_model = check_refine(refine, noise)
    if isinstance(reduction, str) and reduction == DYNAMIC_REDUCTION:  # the exact path for incomplete DOFs
        check_dynamic_options(keywords, UPDATE_DEFAULTS)
        exact = dynamic_condensation(
            model, data, bounds=bounds, tol=tol, max_iter=max_iter, backend=backend, elimination=elimination
        )
        if noise_model is None:
            return exact
        if refine == ML:
            return refine_ml(model, data, noise_model, exact, bounds=bounds)
        return with_bound_covariance(exact, data, noise_model)
    checked_model = model if isinstance(model, ParameterizedModel) else None
    fast_keywords = {name: value for name, value in keywords.items() if name not in NOISE_KEYWORDS}
    if refine == ML and canonical_method(method) in UNBOUNDED_METHODS:
        # The refinement holds the bounds; a fast method that cannot is started without them (its
        # estimate is projected onto them).
        fast_keywords["bounds"] = None
        if checked_model is not None:
            resolve_bounds(bounds, checked_model.nominal, checked_model.names)
    options = read_update_options(fast_keywords, UPDATE_DEFAULTS, checked_model)
    result = _fast(model, data, options)
    if noise_model is None:
        return result
    if refine == ML:
        return refine_ml(model, data, noise_model, result, bounds=bounds)
    plain = options.solve is not None and options.solve.weights is None and options.solve.regularization is None
    return with_noise_covariance(result, data, noise_model, plain)


def _fast(model: ParameterizedModel, data: ModalData, options: UpdateOptions) -> UpdateResult:
    """The update without noise model: the submatrix fit (iterated when asked) or the dynamic residual."""
    if options.solve is None:
        # dynamic_residual checks the measured modes itself (check_modes' tests, on the shapes it expands at its start)
        return dynamic_residual(model, data, bounds=options.bounds, tol=options.tol, max_iter=options.max_iter)
    solve = options.solve

    def fit(reduction_: ReductionSpec | Reduction) -> UpdateResult:
        system = build_system(model, data, reduction_, check=False, assembly=options.assembly, backend=options.backend)
        notes = check_modes(system.model, data, system.reduction)  # warnings: eigenvalue units, look-alike modes
        result = solve_system(system, solve)
        result = with_reduction_error(result, system, data)  # the TAM's a-posteriori error, warned when large
        return replace(result, warnings=result.warnings + notes) if notes else result

    if options.iterate:
        # The exact path honours what is left (bounds): it takes over when the TAM cannot be rebuilt.
        plain = solve.weights is None and solve.regularization is None and solve.sign is None and solve.psd is None
        fallback = (
            functools.partial(
                dynamic_condensation,
                model,
                data,
                bounds=options.bounds,
                tol=options.tol,
                max_iter=options.max_iter,
                backend=options.backend,
            )
            if plain
            else None
        )
        return iterate_reduction(
            fit, model, data, options.reduction, tol=options.tol, max_iter=options.max_iter, fallback=fallback
        )
    return fit(options.reduction)


#: The keywords of :func:`update` and their defaults (a problem file's ``[update]`` table takes
#: exactly these): its signature is the one list of them.
UPDATE_DEFAULTS = MappingProxyType(
    {
        name: parameter.default
        for name, parameter in inspect.signature(update).parameters.items()
        if parameter.kind is inspect.Parameter.KEYWORD_ONLY
    }
)
UPDATE_KEYWORDS = tuple(UPDATE_DEFAULTS)
#: The keywords of the noise model and the refinement (read by :func:`check_refine`, not the option reader).
NOISE_KEYWORDS = ("refine", "noise")
#: The fast methods that take no bounds: with ``refine="ml"`` the bounds go to the refinement alone.
UNBOUNDED_METHODS = ("normal", "lstsq")
