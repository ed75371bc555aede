"""Solvers for the stacked system ``L s = r``.

Three paths share one result type:

- ``"normal"``: the paper's normal equations ``s = (L^T L)^{-1} L^T r`` (Eq. 22),
  the baseline, with the columns of ``L`` equilibrated before the Cholesky solve;
- ``"lstsq"``: least squares by QR with column pivoting (LAPACK ``gelsy``),
  which never squares the condition number;
- ``"cvxpy"``: the same least-squares problem posed in cvxpy and solved by
  Clarabel, with optional bounds on ``theta``, sign constraints on ``s``, an L1
  penalty and the definiteness constraint ``K_R(theta) >= eps I``.

Every path takes weights (:mod:`cvxupdate.weights`) and Tikhonov regularization
(:mod:`cvxupdate.regularization`); all options are posed on the weighted,
column-scaled system ``A z = b`` with ``A = W^(1/2) L D^{-1}``, ``z = D s``,
``D = diag(||W^(1/2) L_j||)``.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, NamedTuple

import numpy as np

from .._defaults import ACTIVE_RESIDUAL_RTOL
from .._linalg._checks import readonly, readonly_sparse
from .._linalg._scaling import safe_column_norms, unit_columns, vector_norm
from ..errors import IdentifiabilityError, OptionError, SolverError
from ..model._parameterized import ParameterizedModel
from ..result import OPTIMAL, UpdateResult
from ..system._diagnosis import check_identifiable
from ..system._identifiability import Identifiability, diagnose_matrix
from ..system._linear_system import LinearSystem
from ._convex import solve_cvxpy
from ._direct import solve_lstsq, solve_normal
from ._fit import Fit
from ._options import METHODS, SolveOptions, bounded_box, check_method, check_method_takes_bounds, read_solve_options
from .bounds import Bounds, snap_to_bounds
from .regularization import Regularization, tikhonov_lam
from .uncertainty import first_order_covariance
from .weights import Weights, whiten

__all__ = [
    "METHODS",
    "SOLVE_KEYWORDS",
    "Solution",
    "check_solve_keywords",
    "check_system",
    "solve",
    "solve_options",
    "solve_parameters",
    "solve_system",
]


def solve(
    system: LinearSystem,
    method: str = "normal",
    *,
    bounds: Bounds = None,
    solver_options: Mapping[str, Any] | None = None,
    weights: Any = None,
    regularization: str | None = None,
    lam: Any = None,
    sign: str | None = None,
    psd: bool | float = False,
) -> UpdateResult:
    """Solve ``L s = r`` in the least-squares sense and return the updated model.

    Parameters
    ----------
    system : LinearSystem
        From :func:`cvxupdate.build_system`.
    method : {"normal", "lstsq", "cvxpy"}, default "normal"
        ``"normal"`` is the paper's Eq. (22); ``"lstsq"`` an orthogonal
        factorization; ``"cvxpy"`` the problem ``min ||L s - r||^2`` with
        ``lower <= theta0 + s <= upper`` and the options below, solved by Clarabel.
    bounds : None, (lower, upper), or cu.bounds.relative / cu.bounds.physical
        Bounds on ``theta``; scalars or (p,) arrays, None or inf for a free side.
        Only ``method="cvxpy"`` takes finite bounds.
    solver_options : mapping, optional
        Keyword arguments for ``cvxpy.Problem.solve`` (e.g. Clarabel's
        ``tol_gap_rel``); ``method="cvxpy"`` only. Without tolerances among
        them, a solve that fails or ends inaccurate at the tight defaults
        (``CLARABEL_TOLERANCES``) is repeated at Clarabel's own, then at
        ``CLARABEL_RETRY_TOLERANCES``, and the message says so.
    weights : None, (q,) array or cu.weights.Weights
        Minimize ``||W^(1/2) (L s - r)||^2``: one weight per equation, or
        ``cu.weights.per_mode``, ``per_dof``, ``covariance`` (every method).
    regularization : None, "tikhonov" or "l1"
        Add ``lam ||D s||^2`` (toward the nominal model; every method), with
        ``D = diag(||W^(1/2) L_j||)``, or ``lam c ||s / theta0||_1`` (few changed
        groups; ``method="cvxpy"``); see :mod:`cvxupdate.regularization`. A regularized fit does not need
        ``q >= p`` or full rank.
    lam : float, "gcv", "lcurve", "discrepancy" or cu.regularization.discrepancy(sigma)
        The regularization weight or the rule that chooses it (default "gcv");
        see :mod:`cvxupdate.regularization`.
    sign : None, "nonpositive" or "nonnegative"
        Constrain every change ``s = theta - theta0`` (damage only lowers
        stiffness: "nonpositive"); ``method="cvxpy"``.
    psd : bool or float, default False
        Keep the reduced stiffness definite, ``T^T K(theta) T >= eps I`` (a
        linear matrix inequality); True is ``eps = 0``; ``method="cvxpy"``.

    Returns
    -------
    UpdateResult
        With ``lam`` when regularized, ``covariance`` when it can be estimated
        (:func:`cvxupdate.uncertainty.first_order_covariance`; not for L1), and
        in ``details``: ``"weights"``, ``"weighted_residual_norm"``, the lam
        curve ``"lam_curve"`` (``lam``, ``residual_norm``, ``solution_norm``,
        ``df``, ``gcv``) when ``lam`` was chosen by a rule, and
        ``"psd_min_eigenvalue"`` with ``psd``; when regularized, ``"regularization"``
        (the kind) and ``"lam_rule"`` (the rule, or the type of a numeric ``lam``).
        A regularized fit whose (weighted) ``L`` does not determine ``theta``
        also has ``details["identifiability"]`` and a ``warnings`` entry with the
        number of equations, the rank, and that the regularization chose the answer.

    Raises
    ------
    BoundsError
        On malformed or infeasible bounds (named per group, also against
        ``sign`` and ``psd``), or constraints with a method that cannot honour them.
    DataError
        If the weights do not fit the system.
    IdentifiabilityError
        If the fit is not regularized and ``L`` (with weights, ``W^(1/2) L``)
        does not have full column rank (see :func:`cvxupdate.check_identifiable`).
    OptionError
        If an option is invalid (``method``, ``solver_options``,
        ``regularization``, ``lam``, ``psd``: finite, >= 0 and at most
        ``PSD_EPS_LIMIT`` x the largest nominal stiffness coefficient) or does not fit the method, or
        ``system`` is not a LinearSystem. A subclass of SolverError.
    SolverError
        If cvxpy/Clarabel ends with any status other than optimal (at every
        tolerance it is given) or crashes, the solution is not finite, or the normal equations are too ill-conditioned
        (``cond(L^T L)`` above ``cvxupdate._defaults.NORMAL_CONDITION_LIMIT``).
    """
    # The keyword-only parameters of this signature are the one list of the solve's options.
    keywords = {name: value for name, value in locals().items() if name in SOLVE_KEYWORDS}
    check_method(method)
    check_system(system)
    return solve_system(system, solve_options(method, keywords, system.model))


def solve_system(system: LinearSystem, options: SolveOptions) -> UpdateResult:
    """:func:`solve` with options already checked by :func:`solve_options` (what :func:`cvxupdate.update` calls)."""
    solution = solve_parameters(system, options=options)
    updated = system.model.with_nominal(solution.theta)
    return UpdateResult(
        theta=solution.theta,
        s=solution.s,
        model=updated,
        stiffness=readonly_sparse(updated.stiffness()),
        residual_norm=vector_norm(system.residual(solution.s)),
        status=OPTIMAL,
        message=solution.message,
        method=options.method,
        active_bounds=solution.active,
        system=system,
        lam=solution.lam,
        covariance=solution.covariance,
        warnings=solution.warnings,
        details=MappingProxyType(solution.details),
    )


#: The keywords of :func:`solve` besides ``method``, and their defaults: what
#: :func:`cvxupdate.monte_carlo` passes on and :func:`cvxupdate.update` hands to the solve.
SOLVE_DEFAULTS = MappingProxyType(
    {
        name: parameter.default
        for name, parameter in inspect.signature(solve).parameters.items()
        if parameter.kind is inspect.Parameter.KEYWORD_ONLY
    }
)
SOLVE_KEYWORDS = tuple(SOLVE_DEFAULTS)


def solve_options(method: Any, keywords: Mapping[str, Any], model: ParameterizedModel | None = None) -> SolveOptions:
    """Check the keywords of :func:`solve` (any subset; the others at their defaults) into one SolveOptions.

    With ``model``, the bounds and ``sign`` are checked against its nominal
    values and names too (see :func:`read_solve_options`).

    Raises
    ------
    OptionError
        On a keyword :func:`solve` does not take, or as :func:`solve`.
    """
    check_solve_keywords(keywords)
    return read_solve_options(method, {**SOLVE_DEFAULTS, **keywords}, model)


def check_solve_keywords(keywords: Mapping[str, Any], caller: str = "a solve") -> None:
    """Raise OptionError on a keyword that :func:`solve` does not take."""
    unknown = sorted(set(keywords) - set(SOLVE_KEYWORDS))
    if unknown:
        raise OptionError(f"unknown options {unknown}; {caller} takes {list(SOLVE_KEYWORDS)}")


def check_system(system: Any) -> LinearSystem:
    """Return ``system`` if it is a LinearSystem, else raise OptionError."""
    if not isinstance(system, LinearSystem):
        raise OptionError(f"system must be a LinearSystem from build_system(), got {type(system).__name__}")
    return system


class Solution(NamedTuple):
    """What :func:`solve_parameters` returns: the parts of an UpdateResult that need no assembly."""

    theta: np.ndarray
    s: np.ndarray
    active: np.ndarray
    lam: float | None
    covariance: np.ndarray | None
    message: str
    details: dict[str, Any]
    warnings: tuple[str, ...] = ()


def solve_parameters(
    system: LinearSystem,
    method: str | None = None,
    *,
    covariance: bool = True,
    options: SolveOptions | None = None,
    **keywords: Any,
) -> Solution:
    """:func:`solve` without assembling the updated model: theta, s, active bounds, lam, covariance.

    For loops over many systems (:func:`cvxupdate.monte_carlo`); ``covariance=False``
    skips the first-order covariance. Pass the options either as ``method``
    (default "normal") and the keywords of :func:`solve` (checked here) or, in a
    loop, once checked as ``options`` (:func:`solve_options`). Same errors as
    :func:`solve`.
    """
    check_system(system)
    model = system.model
    if options is None:
        options = solve_options("normal" if method is None else method, keywords, model)
    elif keywords:
        raise OptionError(f"give the options either as keywords or as options=, not both ({sorted(keywords)})")
    elif method is not None and method != options.method:
        raise OptionError(f"method={method!r} disagrees with options.method={options.method!r}; give one of them")
    method = options.method
    theta0 = model.nominal
    lower, upper = bounded_box(options.bounds, options.sign, model)
    check_method_takes_bounds(method, lower, upper)
    weighting = options.weights
    regular = options.regularization
    eps = options.psd
    weighted_matrix, rhs = whiten(system, weighting)
    diagnosis = _check_well_posed(system, weighted_matrix, weighting, regular)
    matrix, norms = unit_columns(weighted_matrix)
    norms = np.where(norms > 0, norms, 1.0)
    known_scale = weighting is not None and weighting.known_scale
    details: dict[str, Any] = {"weights": "none" if weighting is None else weighting.kind}
    lam_value: float | None = None
    curve: dict[str, np.ndarray] | None = None
    if regular is not None:
        details["regularization"] = regular.kind
        if not regular.automatic:
            assert isinstance(regular.lam, float), "a lam that is not automatic is a number"
            lam_value = regular.lam
        elif regular.kind == "tikhonov":
            assert not isinstance(regular.lam, float), "an automatic lam is a rule, not a number"
            lam_value, curve = tikhonov_lam(matrix, rhs, regular.lam, known_scale)
    fit = Fit(matrix, rhs, norms, theta0, lower, upper, regular, lam_value or 0.0, model.names)
    if method == "normal":
        z, message = solve_normal(fit)
    elif method == "lstsq":
        z, message = solve_lstsq(fit)
    else:
        z, lam_value, l1_curve, message, lmi = solve_cvxpy(system, fit, eps, dict(options.solver_options), known_scale)
        curve = curve if l1_curve is None else l1_curve
        if lmi is not None:
            details["psd_min_eigenvalue"] = lmi
    if regular is not None:
        details["lam_rule"] = regular.lam if isinstance(regular.lam, str) else type(regular.lam).__name__
    if curve is not None:
        details["lam_curve"] = MappingProxyType({key: readonly(np.array(value)) for key, value in curve.items()})
    if not np.all(np.isfinite(z)):
        raise SolverError(f"method {method!r} returned a non-finite solution; the system is too ill-conditioned")
    theta = np.clip(theta0 + z / norms, lower, upper)
    # An interior-point solution approaches an active bound from inside: put it on the bound.
    tolerance = ACTIVE_RESIDUAL_RTOL * (vector_norm(system.rhs) or 1.0) / safe_column_norms(system.matrix)
    theta, active = snap_to_bounds(theta, lower, upper, tolerance)
    s = readonly(theta - theta0)
    weighted_residual = matrix @ (s * norms) - rhs
    details["weighted_residual_norm"] = vector_norm(weighted_residual)
    estimate = None
    if covariance and (regular is None or regular.kind == "tikhonov"):
        free = active == 0
        estimate = first_order_covariance(matrix, weighted_residual, norms, free, lam_value or 0.0, known_scale)
    if regular is None:
        lam_used: float | None = None
    else:
        assert lam_value is not None, "a regularized fit has a lam: given, chosen by its rule, or from solve_cvxpy"
        lam_used = float(lam_value)
    notes: tuple[str, ...] = ()
    if diagnosis is not None and not diagnosis.identifiable:
        assert regular is not None, "an unidentifiable fit that is not regularized was refused"
        details["identifiability"] = diagnosis
        notes = (_chosen_by_regularization(diagnosis, regular, lam_used),)
        message = (
            f"{message}; the data do not determine theta (rank {diagnosis.rank} < {diagnosis.n_parameters} groups): "
            f"the {regular.kind} regularization chose it (see warnings)"
        )
    return Solution(theta, s, active, lam_used, estimate, message, details, notes)


def _check_well_posed(
    system: LinearSystem, weighted: np.ndarray, weighting: Weights | None, regular: Regularization | None
) -> Identifiability | None:
    """The one place that decides whether the fit's matrix must have full column rank.

    The matrix judged is the one the solve fits, ``W^(1/2) L`` with weights
    (zero or tiny weights remove equations: ``L`` may have full rank while
    ``W^(1/2) L`` does not). Plain least squares (also with ``lam = 0``) needs
    full rank (Eq. 21) on every path; a regularized fit with ``lam > 0`` or a
    rule is well posed without it (L1 damage localization has ``q < p``), and
    its diagnosis is returned so that the result can say that the
    regularization, not the data, chose the answer.

    Raises
    ------
    IdentifiabilityError
        If the fit is not regularized and the (weighted) matrix is rank-deficient.
    """
    if weighting is None:
        if regular is None or regular.lam == 0.0:
            check_identifiable(system)
            return None
        return system.diagnosis()
    model = system.model
    diagnosis = diagnose_matrix(
        weighted,
        model.nominal,
        model.names,
        n_test_dofs=system.reduction.n_test_dofs,
        n_modes=system.n_modes,
        subject="W^(1/2) L (L with the weights)",
    )
    if (regular is None or regular.lam == 0.0) and not diagnosis.identifiable:
        dropped = int(np.count_nonzero(~np.any(weighted != 0, axis=1)))
        weighted_out = f"{dropped} of the {system.n_equations} equations have weight 0; " if dropped else ""
        raise IdentifiabilityError(
            f"with the {weighting.kind} weights ({weighted_out}{diagnosis.explain()}); or give more equations weight"
        )
    return diagnosis


def _chosen_by_regularization(diagnosis: Identifiability, regular: Regularization, lam: float | None) -> str:
    """The note of a regularized fit whose data do not determine theta: what the regularization decided."""
    p = diagnosis.n_parameters
    lam_text = "" if lam is None else f" (lam = {lam:.3g})"
    return (
        f"the data do not determine theta: {diagnosis.n_equations} equations of rank {diagnosis.rank} for {p} "
        f"groups, so the {regular.kind} regularization{lam_text} chose the answer in the "
        f"{p - diagnosis.rank} undetermined direction(s), not the data; {diagnosis.explain()}"
    )
