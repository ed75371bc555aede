"""Monte Carlo uncertainty of an update: perturb the measured modes, update again, collect theta.

Each trial adds Gaussian noise to the measured shapes (standard deviation
``noise x`` the largest entry of each mode) and, optionally, relative noise to
the frequencies, and reruns :func:`cvxupdate.update` with the same options.
Everything that does not depend on the noise is built once: the reduction
(``T`` comes from the analytical model, Eq. 11), the reduced group matrices
``K_jR`` from which each trial's ``L s = r`` is formed (Eq. 15-16), and, for
``method="cvxpy"`` with up to ``solvers.PARAMETER_FACTOR_LIMIT`` groups, the
compiled convex program, which each trial re-solves with new Parameters (above
that, each trial compiles the QP form for its own Gram matrix). No updated
stiffness is assembled per trial.
The spread of the samples covers what the first-order covariance
(:mod:`cvxupdate.uncertainty`) leaves out: the noise in ``L`` itself, bounds,
and the L1 penalty.
"""

from __future__ import annotations

import concurrent.futures
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from functools import partial
from typing import Any

import numpy as np

from .._defaults import KEPT_MESSAGES, MC_CHUNK_TRIALS, MC_MAX_TASKS, REDUCED_TENSOR_LIMIT
from .._linalg._checks import integer_scalar, optional_flag, readonly, real_array, real_scalar
from .._progress import progress as progress_bar
from ..errors import CvxUpdateError, DataError, OptionError, SolverError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel, require_model
from ..reduction._base import ReductionSpec
from ..reduction._lookup import resolve_reduction
from ..solvers._solve import check_solve_keywords, solve_options, solve_parameters, solve_system
from ..system._build import build_system
from ..system._linear_system import LinearSystem
from ..system._noise import NoiseModel
from ..system.validation import check_modes
from ._ml import with_noise_covariance
from ._reduction_error import with_reduction_error

__all__ = ["MonteCarloResult", "monte_carlo"]


@dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """The group values of every successful trial, and their percentiles.

    Attributes
    ----------
    samples : (n_ok, p) numpy.ndarray
        ``theta`` of each successful trial (read-only).
    levels : (k,) numpy.ndarray
        The percentile levels, in percent.
    percentiles : (k, p) numpy.ndarray
        ``np.percentile(samples, levels, axis=0)``: one row per level, one column per group.
    names : tuple of str
        The group names.
    nominal : UpdateResult
        The update from the unperturbed data, with the warnings :func:`cvxupdate.update` gives.
    n_trials : int
        Trials run.
    failures : int
        Trials whose update raised a :class:`~cvxupdate.CvxUpdateError` (e.g. a
        noisy system that is not identifiable); their messages are in ``messages``.
    messages : tuple of str
        Up to five distinct failure messages.
    """

    samples: np.ndarray
    levels: np.ndarray
    percentiles: np.ndarray
    names: tuple[str, ...]
    nominal: Any
    n_trials: int
    failures: int
    messages: tuple[str, ...]

    @property
    def realizable(self) -> float:
        """Fraction of successful trials with every group value ``>= 0``."""
        if self.samples.shape[0] == 0:
            return math.nan
        return float(np.mean(np.all(self.samples >= 0, axis=1)))

    @property
    def spread(self) -> np.ndarray:
        """The empirical standard deviation of each group over the successful trials (NaN with fewer than two)."""
        if self.samples.shape[0] < 2:
            return np.full(len(self.names), math.nan)
        return self.samples.std(axis=0, ddof=1)

    @property
    def standard_errors(self) -> np.ndarray | None:
        """The standard errors the nominal update reports (``nominal.standard_errors``), beside :attr:`spread`.

        For the plain (unweighted, unregularized) fits they come from the noise
        of the trials (the sandwich form of :func:`cvxupdate.update` with
        ``noise=``); otherwise from the solver's first-order covariance.
        """
        return self.nominal.standard_errors

    def percentile(self, level: float) -> np.ndarray:
        """The ``level``-th percentile of each group over the successful trials."""
        return np.percentile(self.samples, level, axis=0)

    def __repr__(self) -> str:
        rows = ", ".join(
            f"{name}: [{low:.4g}, {mid:.4g}, {high:.4g}]"
            for name, low, mid, high in zip(
                self.names,
                self.percentiles[0],
                self.percentiles[len(self.levels) // 2],
                self.percentiles[-1],
                strict=True,
            )
        )
        return (
            f"MonteCarloResult(n_trials={self.n_trials}, failures={self.failures}, "
            f"percentiles {self.levels.tolist()}: {rows})"
        )


def monte_carlo(
    model: ParameterizedModel,
    data: ModalData,
    *,
    noise: float | tuple[float, float],
    n: int = 1000,
    seed: int | None = None,
    method: str = "normal",
    reduction: ReductionSpec = "guyan",
    levels: Sequence[float] = (5.0, 50.0, 95.0),
    progress: bool | None = None,
    executor: concurrent.futures.Executor | None = None,
    **update_options: Any,
) -> MonteCarloResult:
    """Rerun an update on ``n`` noisy copies of the measured modes; return percentiles per group.

    Parameters
    ----------
    model : ParameterizedModel
    data : ModalData
        The measured modes (the noise is added to them).
    noise : float or (float, float)
        The shape noise, as a fraction of each mode's largest entry; a pair
        ``(shapes, frequencies)`` also perturbs each frequency by the relative
        standard deviation ``frequencies``.
    n : int, default 1000
        Number of trials.
    seed : int, optional
        Seed of ``numpy.random.default_rng``: the same seed gives the same samples.
    method : str, default "normal"
        One of the stacked-system methods of :func:`cvxupdate.solve` (``"normal"``,
        ``"lstsq"``, ``"cvxpy"``); not the dynamic residual, which has no fixed reduction to reuse.
    reduction : None, "guyan", Reduction or callable, default "guyan"
        Built once, from the analytical model, and reused by every trial.
    levels : sequence of float, default (5, 50, 95)
        Percentile levels, in percent.
    progress : bool, optional
        Show a tqdm progress bar (the ``progress`` extra; one tick per chunk of
        ``MC_CHUNK_TRIALS`` trials). By default only when tqdm is installed and
        stderr is a terminal.
    executor : concurrent.futures.Executor, optional
        Runs the trials, in at most ``MC_MAX_TASKS`` chunks (of at least
        ``MC_CHUNK_TRIALS``): a
        ``ProcessPoolExecutor``, or a cluster's (``dask.distributed``'s
        ``Client.get_executor()``). The noise is drawn before, in the calling
        process, so the samples equal the serial run's for the same seed.
        In this process when None.
    **update_options
        ``bounds``, ``weights``, ``regularization``, ``lam``, ``sign``, ``psd``,
        ``solver_options``: passed to every update.

    Returns
    -------
    MonteCarloResult

    Raises
    ------
    OptionError
        On an option :func:`cvxupdate.solve` does not take, or a bad one, or
        an ``executor`` that is not a ``concurrent.futures.Executor``.
    DataError
        On a bad ``noise``, ``n``, ``levels`` or ``seed``.
    CvxUpdateError
        Whatever :func:`cvxupdate.update` raises on the unperturbed data
        (checked first, before any trial).
    SolverError
        If every trial failed (the messages of the first failures are quoted).

    Examples
    --------
    >>> import cvxupdate as cu
    >>> kabe = cu.problems.kabe_8dof()
    >>> mc = cu.monte_carlo(kabe.model, kabe.exact_modes(2), noise=0.01, n=50, seed=1)
    >>> mc.percentiles.shape, mc.failures
    ((3, 6), 0)
    """
    require_model(model)
    check_solve_keywords(update_options, "monte_carlo")
    if not isinstance(data, ModalData):
        raise DataError(f"data must be a ModalData, got {type(data).__name__}")
    shape_noise, frequency_noise = _check_noise(noise)
    n = integer_scalar(n, "n", DataError, low=1, expected="a positive integer number of trials")
    progress = optional_flag(progress, "progress", OptionError)
    levels_ = real_array(levels, "levels", DataError, "must be percentiles in [0, 100]")
    if levels_.ndim != 1 or levels_.size == 0 or not np.all((levels_ >= 0) & (levels_ <= 100)):
        raise DataError(f"levels must be percentiles in [0, 100], got {levels!r}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
        raise DataError(f"seed must be a non-negative integer or None, got {seed!r}")
    fixed_reduction = resolve_reduction(reduction, model, data.model_dofs(model.n_dof), n_measured=data.n_modes)
    system = build_system(model, data, fixed_reduction, check=False)
    options = solve_options(method, update_options, model)  # checked once, before any trial
    nominal = with_reduction_error(solve_system(system, options), system, data)  # as update() reports it
    notes = check_modes(model, data, fixed_reduction)  # as update() does: eigenvalue units, look-alike modes
    if notes:
        nominal = replace(nominal, warnings=nominal.warnings + notes)
    if options.weights is None and options.regularization is None and shape_noise + frequency_noise > 0:
        # The covariance the update reports under this noise (the sandwich form), beside the spread of the trials.
        try:
            with np.errstate(over="ignore", invalid="ignore"):
                stated = NoiseModel(frequency=frequency_noise, shapes=shape_noise)
                noisy = with_noise_covariance(nominal, data, stated, True)
        except DataError:  # an absurd noise level (its variance overflows) keeps the solver's covariance
            noisy = nominal
        if noisy.covariance is not None and np.all(np.isfinite(noisy.covariance)):
            nominal = noisy
    systems = _SystemBuilder(system)
    rng = np.random.default_rng(seed)
    peaks = np.abs(data.shapes).max(axis=0)
    # The noise is drawn here, in trial order, whatever runs the trials: the same seed gives the same samples.
    # An executor gets at most MC_MAX_TASKS chunks (each task pays its pickling and, for cvxpy, a compile);
    # the serial run draws one chunk at a time, so its memory does not grow with n.
    size = MC_CHUNK_TRIALS if executor is None else max(MC_CHUNK_TRIALS, -(-int(n) // MC_MAX_TASKS))

    def drawn_chunks() -> Iterator[list[tuple[np.ndarray, np.ndarray]]]:
        for start in range(0, int(n), size):
            chunk = []
            for _ in range(start, min(start + size, int(n))):
                with np.errstate(over="ignore"):  # noise so large it overflows: that trial fails, as it should
                    shapes = data.shapes + shape_noise * peaks * rng.standard_normal(data.shapes.shape)
                    omega = data.omega * (1.0 + frequency_noise * rng.standard_normal(data.n_modes))
                chunk.append((shapes, np.abs(omega)))
            yield chunk

    chunks = drawn_chunks()
    n_chunks = -(-int(n) // size)
    # A plain dict for the solver options: the read-only mapping does not pickle (for a process pool).
    portable = replace(options, solver_options=dict(options.solver_options))
    task = partial(_run_trials, systems, portable, data.dofs)
    outcomes: Iterator[list[np.ndarray | str]]
    if executor is None:
        outcomes = map(task, chunks)
    else:
        if not isinstance(executor, concurrent.futures.Executor):
            raise OptionError(f"executor must be a concurrent.futures.Executor or None, got {type(executor).__name__}")
        outcomes = executor.map(task, chunks)
    samples: list[np.ndarray] = []
    messages: list[str] = []
    failures = 0
    bar = progress_bar(range(n_chunks), description="monte carlo", enabled=progress)
    for _, chunk in zip(bar, outcomes, strict=True):
        for outcome in chunk:
            if isinstance(outcome, str):
                failures += 1
                if len(messages) < KEPT_MESSAGES and outcome not in messages:
                    messages.append(outcome)
            else:
                samples.append(outcome)
    if not samples:
        raise SolverError(f"every one of the {int(n)} Monte Carlo trials failed; the first: {messages[0]}")
    matrix = np.array(samples, dtype=np.float64).reshape(len(samples), model.n_groups)
    table = np.percentile(matrix, levels_, axis=0)
    return MonteCarloResult(
        samples=readonly(matrix),
        levels=readonly(levels_),
        percentiles=readonly(table),
        names=model.names,
        nominal=nominal,
        n_trials=int(n),
        failures=failures,
        messages=tuple(messages),
    )


def _run_trials(
    systems: _SystemBuilder, options: Any, dofs: np.ndarray | None, draws: list[tuple[np.ndarray, np.ndarray]]
) -> list[np.ndarray | str]:
    """Solve one chunk of noisy trials: theta of each, or the message of its failure (module level: picklable)."""
    outcomes: list[np.ndarray | str] = []
    for shapes, omega in draws:
        try:
            noisy = systems.build(ModalData.from_omega(shapes, omega, dofs))
            outcomes.append(solve_parameters(noisy, covariance=False, options=options).theta)
        except CvxUpdateError as exc:
            outcomes.append(str(exc))
    return outcomes


class _SystemBuilder:
    """``L s = r`` for new shapes at the same test DOFs, from matrices reduced once.

    ``L_j = K_jR Phi`` and ``R = M_R Phi Lambda - K_R(theta0) Phi`` (Eq. 15-16) with
    ``K_jR = T^T K_j T``: the same system as :func:`cvxupdate.build_system`,
    without touching the full model in each trial.
    """

    def __init__(self, system: LinearSystem) -> None:
        self.system = system
        model, reduction = system.model, system.reduction
        r = system.reduction.n_test_dofs
        self.reduced = model.n_groups * r * r <= REDUCED_TENSOR_LIMIT
        if self.reduced:
            self.groups = np.stack([reduction.apply(group) for group in model.groups])
            self.mass = reduction.apply(model.mass)
            self.stiffness = reduction.apply(model.stiffness())

    def build(self, data: ModalData) -> LinearSystem:
        system = self.system
        if not self.reduced:
            return build_system(system.model, data, system.reduction, check=False)
        shapes = data.shapes
        r, m = shapes.shape
        with np.errstate(over="ignore", invalid="ignore"):  # overflow is reported just below, as build_system does
            matrix = np.einsum("jab,bm->amj", self.groups, shapes).reshape(r * m, -1, order="F")
            rhs = (self.mass @ shapes * data.eigenvalues - self.stiffness @ shapes).ravel(order="F")
            scales = np.append(np.linalg.norm(matrix, axis=0), np.linalg.norm(rhs))
        if not (np.all(np.isfinite(matrix)) and np.all(np.isfinite(rhs)) and np.all(np.isfinite(scales))):
            raise DataError("L or r overflowed to inf in a trial: the noise is too large for these shapes")
        return LinearSystem(readonly(matrix), readonly(rhs), system.rows, system.model, system.reduction)


def _check_noise(noise: Any) -> tuple[float, float]:
    pair = noise if isinstance(noise, (tuple, list)) else (noise, 0.0)
    if len(pair) != 2:
        raise DataError(f"noise must be a number or a pair (shapes, frequencies), got {noise!r}")
    values = []
    for name, value in zip(("shape noise", "frequency noise"), pair, strict=True):
        values.append(real_scalar(value, name, DataError, low=0.0))
    return values[0], values[1]
