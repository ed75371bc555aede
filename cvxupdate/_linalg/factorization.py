"""One sparse factorization of a symmetric positive definite matrix, many solves.

The Guyan reduction (Eq. 11) and every reduction or expansion built on it need
``K_dd^{-1}`` applied to blocks of right-hand sides. :func:`factorize` factors
the matrix once with the fastest backend installed and returns a
:class:`Factorization` whose :meth:`~Factorization.solve` takes dense or sparse
blocks of right-hand sides.

Backends (``backend=``):

- ``"cholmod"``: CHOLMOD's supernodal Cholesky through scikit-sparse (optional
  extra ``cvxupdate[cholmod]``; needs SuiteSparse, e.g. Debian's
  ``libsuitesparse-dev``);
- ``"pardiso"``: Intel MKL PARDISO through pypardiso with ``mtype=2`` (real
  symmetric positive definite, upper triangle only; optional extra
  ``cvxupdate[sparse]``);
- ``"superlu"``: SciPy's SuperLU, always available;
- ``"auto"`` (default): the first of ``AUTO_ORDER`` that is importable.

A singular (or numerically singular) matrix raises
:class:`~cvxupdate.ReductionError` naming the rows that move freely, whatever
the backend.

Examples
--------
>>> import numpy as np, scipy.sparse as sp
>>> from cvxupdate import factorize
>>> A = sp.csr_array(np.array([[2.0, -1.0], [-1.0, 2.0]]))
>>> factorize(A, backend="superlu").solve(np.array([1.0, 1.0])).round(12).tolist()
[1.0, 1.0]
"""

from __future__ import annotations

import importlib.util
import weakref
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .._defaults import (
    BLOCK_COLUMNS,
    DENSE_DIAGNOSIS_LIMIT,
    FACTOR_NNZ_LIMIT,
    MAX_LISTED,
    NULL_DOF_PARTICIPATION,
    NULL_EIGENVALUE_RTOL,
    PROBE_MOVING_RTOL,
    PROBE_NULL_RTOL,
    PROBE_SHIFT_RTOL,
    SINGULAR_PIVOT_RTOL,
)
from ..errors import ReductionError
from ._checks import index_vector, square_sparse

__all__ = [
    "AUTO_ORDER",
    "BACKENDS",
    "Factorization",
    "SingularMatrixError",
    "available_backends",
    "factorize",
    "lu_solver",
]

#: Every backend name :func:`factorize` knows.
BACKENDS = ("cholmod", "pardiso", "superlu")


#: The order in which ``backend="auto"`` tries the backends.
AUTO_ORDER = ("cholmod", "pardiso", "superlu")


_MODULES = {"cholmod": "sksparse", "pardiso": "pypardiso", "superlu": "scipy"}


def available_backends() -> tuple[str, ...]:
    """The backends importable here, in the order ``backend="auto"`` would try them."""
    return tuple(name for name in AUTO_ORDER if importlib.util.find_spec(_MODULES[name]) is not None)


@dataclass(frozen=True, eq=False)
class Factorization:
    """A factored symmetric positive definite matrix ``A``.

    Attributes
    ----------
    backend : str
        ``"cholmod"``, ``"pardiso"`` or ``"superlu"``.
    size : int
        The order ``n`` of ``A``.
    factor_nnz : int or None
        Nonzeros of the factor where the backend reports them (its memory is
        about ``12 * factor_nnz`` bytes); None for pardiso.
    """

    backend: str
    size: int
    factor_nnz: int | None
    _solver: Any
    _matrix: Any

    def solve(self, rhs: Any) -> np.ndarray:
        """Return ``A^{-1} rhs`` for a vector, a dense ``(n, k)`` block or a sparse ``(n, k)`` matrix.

        Sparse right-hand sides are densified :data:`BLOCK_COLUMNS` columns at a
        time, so the workspace beyond the row-major ``(n, k)`` result stays small.
        """
        rhs = self._right_hand_sides(rhs, None)
        if rhs.ndim == 1:
            dense = rhs.toarray() if sp.issparse(rhs) else rhs
            return self._solve_block(np.asfortranarray(dense, dtype=np.float64)[:, None])[:, 0]
        out = np.empty((self.size, rhs.shape[1]))
        for columns, solution in self.solve_blocks(rhs):
            out[:, columns] = solution  # straight into the row-major result, no copy in between
        return out

    def solve_blocks(self, rhs: Any, rows: Any = None) -> Iterator[tuple[slice, np.ndarray]]:
        """``A^{-1} rhs`` a block of at most :data:`BLOCK_COLUMNS` columns at a time.

        For callers that put the solution somewhere else than an ``(n, k)``
        array (the dependent rows of Guyan's ``T``, a product with ``K_ad``):
        no ``(n, k)`` result is allocated.

        Parameters
        ----------
        rhs : (n, k) array_like or sparse matrix, or (N, k) with ``rows``
        rows : (n,) array of int, optional
            Take the right-hand sides from these rows of ``rhs`` (e.g. the
            dependent DOFs of model-sized vectors), a block at a time.

        Yields
        ------
        columns : slice
            The columns of ``rhs`` solved in this block.
        solution : (n, w) numpy.ndarray
            ``A^{-1} rhs[:, columns]``, column-major; read it before the next block.

        Raises
        ------
        ReductionError
            If ``rhs`` is not a 2-D block of ``n`` rows (or ``rows`` not ``n`` indices).
        """
        rhs = self._right_hand_sides(rhs, rows)
        if rhs.ndim != 2:
            raise ReductionError(f"right-hand sides have shape {rhs.shape}; expected a 2-D block")
        if sp.issparse(rhs) and rows is not None:
            rhs, rows = sp.csc_array(rhs[rows]), None
        k = rhs.shape[1]
        # One column-major workspace for every block: the backends want columns
        # contiguous, and a fresh block per step costs more than the copy into it.
        workspace = np.empty((self.size, min(k, BLOCK_COLUMNS)), order="F")
        for start in range(0, k, BLOCK_COLUMNS):
            columns = slice(start, min(start + BLOCK_COLUMNS, k))
            block = workspace[:, : columns.stop - start]
            if sp.issparse(rhs):
                rhs[:, columns].toarray(out=block)
            elif rows is None:
                block[...] = rhs[:, columns]
            else:
                block[...] = rhs[rows, columns]
            yield columns, self._solve_block(block)

    def _right_hand_sides(self, rhs: Any, rows: Any) -> Any:
        rhs = sp.csc_array(rhs) if sp.issparse(rhs) else np.asarray(rhs, dtype=np.float64)
        if rhs.ndim not in (1, 2) or (rows is None and rhs.shape[0] != self.size):
            raise ReductionError(f"right-hand side has shape {rhs.shape}; expected ({self.size},) or ({self.size}, k)")
        if rows is not None and np.shape(rows) != (self.size,):
            raise ReductionError(f"rows has shape {np.shape(rows)}; expected ({self.size},)")
        return rhs

    def _solve_block(self, block: np.ndarray) -> np.ndarray:
        """``A^{-1} block`` for a column-major ``(n, k)`` block, in the backend's own layout."""
        if self.backend == "cholmod":
            return self._solver.solve_A(block)
        if self.backend == "pardiso":
            return self._solver.solve(self._matrix, block)
        return self._solver.solve(block)


def factorize(
    matrix: Any,
    backend: str = "auto",
    *,
    labels: Any = None,
    name: str = "the matrix",
) -> Factorization:
    """Factor a sparse symmetric positive definite matrix once, for many solves.

    Parameters
    ----------
    matrix : (n, n) sparse matrix or array_like
        Symmetric positive definite (e.g. the dependent-DOF block ``K_dd`` of Eq. 9).
    backend : {"auto", "cholmod", "pardiso", "superlu"}, default "auto"
        Which library factors it; "auto" takes the first importable of :data:`AUTO_ORDER`.
    labels : (n,) array_like of int, optional
        What to call each row in an error message (e.g. the model DOF of each
        row of ``K_dd``); ``0 .. n-1`` when None.
    name : str
        How the matrix is named in an error message.

    Returns
    -------
    Factorization

    Raises
    ------
    ReductionError
        If the backend is unknown or not installed, or the matrix is singular
        (the rows that move freely are named) or not positive definite.

    Notes
    -----
    Singularity is judged the same way for every backend: a pivot (SuperLU's
    ``U``, CHOLMOD's ``D``) below ``SINGULAR_PIVOT_RTOL`` times the largest diagonal
    entry, a failed factorization, or a probe solve ``x = A^{-1} b`` with
    ``||x|| max|diag A| / ||b|| > 1 / SINGULAR_PIVOT_RTOL`` (a lower bound of the
    condition number). The probe's solution is dominated by the near-null
    vectors, which name the rows that move freely.
    """
    chosen = _choose(backend)
    matrix = sp.csc_array(square_sparse(matrix, name, ReductionError))  # square, real, finite, symmetric
    n = matrix.shape[0]
    labels = np.arange(n) if labels is None else index_vector(labels, "labels", ReductionError, unique=False)
    if labels.shape != (n,):
        raise ReductionError(f"labels has {labels.size} entries for the {n} rows of {name}")
    diagonal = matrix.diagonal()
    scale = float(np.abs(diagonal).max()) if n else 0.0
    if n == 0:
        raise ReductionError(f"{name} is empty")
    if np.any(diagonal < 0.0):
        negative = labels[np.flatnonzero(diagonal < 0.0)[:MAX_LISTED]].tolist()
        raise ReductionError(f"{name} is not positive definite: negative diagonal entries at DOFs {negative}")
    if scale == 0.0 or np.any(diagonal == 0.0):
        _raise_singular(matrix, labels, name, chosen, diagonal_hint=diagonal == 0.0)
    try:
        factor = _FACTORIZERS[chosen](matrix, scale)
    except SingularMatrixError:
        _raise_singular(matrix, labels, name, chosen)
    probe = np.random.default_rng(0).standard_normal(n)
    x = factor.solve(probe)
    if not np.all(np.isfinite(x)) or np.linalg.norm(x) * scale > np.linalg.norm(probe) / SINGULAR_PIVOT_RTOL:
        _raise_singular(matrix, labels, name, chosen, probe_solution=x)
    return factor


class PatternFactorizer:
    """Factor sparse symmetric matrices that may be indefinite or singular, many of one sparsity pattern
    (the shifted blocks ``K_dd(theta) - lambda_i M_dd`` of every mode and evaluation); None (at once,
    with no diagnosis of the moving rows) where the backend cannot.

    Where :func:`factorize` would name the rows of a singular or indefinite matrix (a dense eigensolution
    or a second factorization), this only tries: for a caller that then turns to an LU factorization.
    SuperLU (the backend where neither CHOLMOD nor PARDISO is installed) factors an indefinite matrix
    as well.

    With CHOLMOD the fill-reducing ordering and the symbolic factorization of the first matrix serve
    every later one of the same pattern (its index arrays, and their integer type, compared entry by
    entry; another pattern is analyzed afresh): on the 96,000-DOF benchmark truss a factorization took
    0.30-0.42 s for 0.45-0.60 s, and the direct elimination's evaluation without the Jacobian (ten of
    them and ten solves) 5.0 s for 6.0 s. The other backends factor each matrix from the start.

    Raises
    ------
    ReductionError
        If the backend is unknown or not installed (when constructed).
    """

    def __init__(self, backend: str = "auto") -> None:
        self.backend = _choose(backend)
        self._pattern: tuple[np.ndarray, np.ndarray] | None = None
        self._symbolic: Any = None

    def factor_if_definite(self, matrix: Any, strict: bool = False) -> Factorization | None:
        """The matrix's Cholesky factorization (SuperLU's LU where that is the backend); None where it is
        not positive definite to the pivot tolerance, or singular. SuperLU factors an indefinite matrix
        too, unless ``strict``: then a non-positive pivot of its LU gives None as well (:func:`_superlu`)."""
        chosen = self.backend
        matrix = sp.csc_array(matrix, dtype=np.float64)
        if not matrix.has_sorted_indices:
            matrix = matrix.sorted_indices()  # a copy: the caller's matrix is left as it was
        diagonal = matrix.diagonal()
        scale = float(np.abs(diagonal).max()) if matrix.shape[0] else 0.0
        if scale == 0.0 or (chosen != "superlu" and np.any(diagonal <= 0.0)):
            return None
        try:
            if chosen == "cholmod":
                factor = self._cholmod(matrix, scale)
            elif chosen == "superlu":
                factor = _superlu(matrix, scale, definite=strict)
            else:
                factor = _FACTORIZERS[chosen](matrix, scale)
        except SingularMatrixError:
            return None
        return _if_nonsingular(factor, matrix.shape[0], scale)

    def _cholmod(self, matrix: sp.csc_array, scale: float) -> Factorization:
        from sksparse.cholmod import CholmodNotPositiveDefiniteError, analyze

        pattern = self._pattern
        same = (
            pattern is not None
            and pattern[0].dtype == matrix.indptr.dtype
            and pattern[1].dtype == matrix.indices.dtype
            and np.array_equal(pattern[0], matrix.indptr)
            and np.array_equal(pattern[1], matrix.indices)
        )
        legacy = sp.csc_matrix(matrix)
        if not same:
            self._symbolic = analyze(legacy)
            self._pattern = (matrix.indptr.copy(), matrix.indices.copy())
        try:
            factor = self._symbolic.cholesky(legacy)
        except CholmodNotPositiveDefiniteError:
            raise SingularMatrixError from None
        return _cholmod_checked(factor, matrix.shape[0], scale)


def _if_nonsingular(factor: Factorization, n: int, scale: float) -> Factorization | None:
    """``factor``, or None where a probe solve shows it singular to SINGULAR_PIVOT_RTOL."""
    probe = np.random.default_rng(0).standard_normal(n)
    x = factor.solve(probe)
    if not np.all(np.isfinite(x)) or np.linalg.norm(x) * scale > np.linalg.norm(probe) / SINGULAR_PIVOT_RTOL:
        return None
    return factor


class SingularMatrixError(np.linalg.LinAlgError):
    """The one singular-matrix error of the factorizations: a zero, tiny or (SPD) negative pivot, or a
    non-finite solution. :func:`factorize` turns it into the ReductionError that names the DOFs;
    :func:`lu_solver`'s callers turn it into the error that names their input."""


def _choose(backend: Any) -> str:
    if not isinstance(backend, str) or backend not in (*BACKENDS, "auto"):
        raise ReductionError(f"unknown factorization backend {backend!r}; choose 'auto' or one of {list(BACKENDS)}")
    installed = available_backends()
    if backend == "auto":
        return installed[0]
    if backend not in installed:
        extra = {"cholmod": "cholmod", "pardiso": "sparse"}[backend]
        raise ReductionError(
            f"factorization backend {backend!r} needs {_MODULES[backend]}, which is not installed; "
            f"pip install 'cvxupdate[{extra}]' (see the documentation, 'Large models') or use backend='auto'"
        )
    return backend


def _superlu(matrix: sp.csc_array, scale: float, definite: bool = True) -> Factorization:
    """SuperLU's LU with diagonal pivots in a symmetric ordering (an ``L D L^T`` in effect: ``U``'s diagonal
    has the matrix's inertia, Sylvester's law); SingularMatrixError where a pivot is at most
    SINGULAR_PIVOT_RTOL of ``scale``, or, if ``definite``, not positive (as CHOLMOD and PARDISO refuse)."""
    try:
        # The symmetric ordering keeps the fill of an SPD matrix near Cholesky's.
        factor = spla.splu(matrix, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    except RuntimeError:
        raise SingularMatrixError from None
    pivots = factor.U.diagonal()
    if np.abs(pivots).min() <= SINGULAR_PIVOT_RTOL * scale or (definite and pivots.min() <= 0.0):
        raise SingularMatrixError
    return Factorization("superlu", matrix.shape[0], int(factor.L.nnz + factor.U.nnz), factor, None)


def _cholmod(matrix: sp.csc_array, scale: float) -> Factorization:
    from sksparse.cholmod import CholmodNotPositiveDefiniteError, cholesky

    try:
        factor = cholesky(sp.csc_matrix(matrix))
    except CholmodNotPositiveDefiniteError:
        raise SingularMatrixError from None
    return _cholmod_checked(factor, matrix.shape[0], scale)


def _cholmod_checked(factor: Any, n: int, scale: float) -> Factorization:
    """A CHOLMOD factor as a Factorization; SingularMatrixError where a pivot is at most
    SINGULAR_PIVOT_RTOL of ``scale``."""
    pivots = factor.D()
    if pivots.min() <= SINGULAR_PIVOT_RTOL * scale:
        raise SingularMatrixError
    nnz = int(factor.L().nnz) if n <= FACTOR_NNZ_LIMIT else None
    return Factorization("cholmod", n, nnz, factor, None)


def _pardiso(matrix: sp.csc_array, scale: float) -> Factorization:
    from pypardiso import PyPardisoSolver
    from pypardiso.pardiso_wrapper import PyPardisoError

    upper = sp.csr_matrix(sp.triu(matrix, format="csr"))
    upper.sort_indices()
    solver = PyPardisoSolver(mtype=2)
    try:
        solver.factorize(upper)
    except PyPardisoError:
        solver.free_memory(everything=True)
        raise SingularMatrixError from None
    factorization = Factorization("pardiso", matrix.shape[0], None, solver, upper)
    # PARDISO's factor lives outside Python: release it when the Factorization goes.
    weakref.finalize(factorization, solver.free_memory, True)
    return factorization


_FACTORIZERS = {"superlu": _superlu, "cholmod": _cholmod, "pardiso": _pardiso}


def _raise_singular(
    matrix: sp.csc_array,
    labels: np.ndarray,
    name: str,
    backend: str,
    *,
    probe_solution: np.ndarray | None = None,
    diagonal_hint: np.ndarray | None = None,
) -> None:
    moving = _moving_rows(matrix, probe_solution, diagonal_hint)
    hint = ""
    if moving is not None and moving.size:
        listed = labels[moving[:MAX_LISTED]].tolist()
        more = f" and {moving.size - MAX_LISTED} more" if moving.size > MAX_LISTED else ""
        hint = f": DOFs {listed}{more} can move without straining any element once the test DOFs are held"
    raise ReductionError(
        f"{name} is singular{hint or ' or not positive definite'} (factorization backend {backend!r}); "
        "add one of these DOFs to the test DOFs, or support the model"
    )


def _moving_rows(
    matrix: sp.csc_array, probe_solution: np.ndarray | None, diagonal_hint: np.ndarray | None
) -> np.ndarray | None:
    """The rows of the (near-)null space, by a dense search when small, else from a probe solve."""
    n = matrix.shape[0]
    if n <= DENSE_DIAGNOSIS_LIMIT:
        values, vectors = scipy.linalg.eigh(matrix.toarray())
        largest = max(float(np.abs(values).max()), 1e-300)
        null = vectors[:, np.abs(values) <= NULL_EIGENVALUE_RTOL * largest]
        return np.flatnonzero(np.abs(null).max(axis=1) > NULL_DOF_PARTICIPATION) if null.size else None
    if diagonal_hint is not None and np.any(diagonal_hint):
        return np.flatnonzero(diagonal_hint)
    if probe_solution is None or not np.all(np.isfinite(probe_solution)):
        # Shift by a small multiple of the largest diagonal entry and solve once:
        # the solution is dominated by the near-null vectors.
        shift = PROBE_SHIFT_RTOL * float(np.abs(matrix.diagonal()).max())
        try:
            shifted = spla.splu(sp.csc_array(matrix + shift * sp.eye_array(n, format="csc")))
        except RuntimeError:
            return None
        probe = np.random.default_rng(0).standard_normal(n)
        probe_solution = shifted.solve(probe)
        if np.linalg.norm(probe_solution) * shift < PROBE_NULL_RTOL * np.linalg.norm(probe):
            return None  # no near-null vector: indefinite rather than singular
    magnitude = np.abs(probe_solution)
    return np.flatnonzero(magnitude > PROBE_MOVING_RTOL * magnitude.max())


def lu_solver(matrix: Any, scale: float | None = None) -> Callable[[np.ndarray], np.ndarray]:
    """LU-factorize a square sparse matrix once and return its solve.

    Parameters
    ----------
    matrix : (k, k) sparse matrix or array_like
    scale : float, optional
        The magnitude pivots are judged against; the largest entry of ``matrix``
        when None. A shifted matrix such as ``K_dd - lambda M_dd`` passes the
        size of its terms, since the shift can cancel them.

    Returns
    -------
    callable
        ``solve(rhs)`` for (k,) or (k, c) right-hand sides.

    Raises
    ------
    SingularMatrixError
        If the matrix is singular to working precision (a pivot below
        ``SINGULAR_PIVOT_RTOL`` times ``scale``, or a non-finite solution);
        callers turn it into the package error that names their input.
    """
    csc = sp.csc_array(matrix, dtype=np.float64)
    largest = float(abs(csc).max()) if csc.nnz else 0.0
    if largest == 0.0:
        raise SingularMatrixError("the matrix is zero")
    scale = max(largest, scale or 0.0)
    try:
        lu = spla.splu(csc)
    except RuntimeError as exc:
        raise SingularMatrixError(str(exc)) from None
    if np.abs(lu.U.diagonal()).min() <= SINGULAR_PIVOT_RTOL * scale:
        raise SingularMatrixError("a pivot is below round-off")

    def solve(rhs: np.ndarray) -> np.ndarray:
        solution = lu.solve(np.asarray(rhs, dtype=np.float64))
        if not np.all(np.isfinite(solution)):
            raise SingularMatrixError("the solution is not finite")
        return solution

    return solve
