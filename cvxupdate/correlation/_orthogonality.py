"""Mass orthogonality of measured modes: the check, mass normalization and orthogonalization."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.sparse as sp

from .._defaults import DEPENDENT_SHAPES_RTOL, ORTHOGONALITY_LIMIT
from .._linalg._checks import is_choice, readonly, real_scalar, square_sparse
from ..errors import DataError, ModelError
from ..model._parameterized import check_mass
from ._mac import real_shapes

__all__ = ["Orthogonality", "mass_normalize", "orthogonality", "orthogonalize"]


ORTHOGONALIZATION_METHODS = ("symmetric", "baruch", "gram-schmidt")


def mass_normalize(shapes: Any, mass: Any) -> np.ndarray:
    """Scale each mode so that ``phi_j^T M phi_j = 1``, keeping its sign.

    Parameters
    ----------
    shapes : (n, m) array_like
        Real mode shapes at the DOFs of ``mass``.
    mass : (n, n) array_like or sparse matrix
        The mass matrix at those DOFs (the full one, or a reduced one).

    Returns
    -------
    (n, m) numpy.ndarray
        A new array; the input is not modified.

    Raises
    ------
    DataError
        If the shapes do not fit ``mass``, or a mode has no positive modal mass.
    """
    phi = real_shapes(shapes, "shapes")
    weight = checked_mass(mass, phi.shape[0])
    phi = phi / np.abs(phi).max(axis=0)  # the result does not depend on each mode's scale: no overflow
    modal_mass = np.einsum("ij,ij->j", phi, weight @ phi)
    bad = np.flatnonzero(~(modal_mass > 0) | ~np.isfinite(modal_mass))
    if bad.size:
        raise DataError(f"mode {bad[0]} has modal mass {modal_mass[bad[0]]:.3g}; it cannot be mass-normalized")
    return phi / np.sqrt(modal_mass)


@dataclass(frozen=True, eq=False)
class Orthogonality:
    """The generalized mass matrix of a set of modes and how far it is from diagonal.

    Attributes
    ----------
    generalized_mass : (m, m) numpy.ndarray
        ``Phi^T M Phi``.
    normalized : (m, m) numpy.ndarray
        ``G_ij / sqrt(G_ii G_jj)``: ones on the diagonal.
    max_off_diagonal : float
        The largest ``|normalized_ij|``, ``i != j`` (0 for one mode).
    limit : float
        The acceptance limit the check used.
    """

    generalized_mass: np.ndarray
    normalized: np.ndarray
    max_off_diagonal: float
    limit: float

    @property
    def acceptable(self) -> bool:
        """True when ``max_off_diagonal <= limit`` (the paper's 0.1 by default)."""
        return self.max_off_diagonal <= self.limit


def orthogonality(shapes: Any, mass: Any, *, limit: float = ORTHOGONALITY_LIMIT) -> Orthogonality:
    """The orthogonality check of measured modes: ``Phi^T M Phi`` and its largest off-diagonal term.

    The paper's acceptance check: the method works "as long as the off-diagonal
    terms of the generalized mass matrix remain small compared to the diagonal
    terms"; Kabe's simulated modes keep them below 0.1.

    Parameters
    ----------
    shapes : (n, m) array_like or ModalData
        Mode shapes at the DOFs of ``mass``.
    mass : (n, n) array_like or sparse matrix
        The mass matrix at those DOFs (for measured modes at test DOFs, a
        reduced mass matrix, e.g. ``cu.guyan(model, dofs).mass``).
    limit : float, default 0.1
        The acceptance limit reported by :attr:`Orthogonality.acceptable`.

    Returns
    -------
    Orthogonality

    Raises
    ------
    DataError
        If the shapes do not fit ``mass``, or a mode has no positive modal mass.

    Examples
    --------
    >>> import cvxupdate as cu
    >>> problem = cu.problems.kabe_8dof()
    >>> check = cu.orthogonality(problem.simulated, problem.model.mass)
    >>> round(check.max_off_diagonal, 3), check.acceptable
    (0.069, True)
    """
    limit = real_scalar(limit, "limit", DataError, low=0.0)
    phi = real_shapes(shapes, "shapes")
    weight = checked_mass(mass, phi.shape[0])
    unit = float(np.abs(phi).max())  # Phi^T M Phi formed at unit scale, then scaled back (or refused as overflow)
    generalized = (phi / unit).T @ (weight @ (phi / unit))
    with np.errstate(over="ignore"):
        generalized = (generalized + generalized.T) / 2 * unit * unit
    if not np.all(np.isfinite(generalized)):
        raise DataError("Phi^T M Phi overflows: the shapes or the mass are too large; rescale them")
    diagonal = np.diag(generalized)
    bad = np.flatnonzero(~(diagonal > 0))
    if bad.size:
        raise DataError(f"mode {bad[0]} has modal mass {diagonal[bad[0]]:.3g}; check the shapes and the mass matrix")
    scale = np.sqrt(diagonal)
    normalized = generalized / np.outer(scale, scale)
    off = np.abs(normalized - np.diag(np.diag(normalized)))
    return Orthogonality(
        generalized_mass=readonly(generalized),
        normalized=readonly(normalized),
        max_off_diagonal=float(off.max()) if off.size > 1 else 0.0,
        limit=float(limit),
    )


def orthogonalize(shapes: Any, mass: Any, method: str = "symmetric") -> np.ndarray:
    """Make measured modes mass-orthonormal, ``Phi_c^T M Phi_c = I``.

    Parameters
    ----------
    shapes : (n, m) array_like or ModalData
        Linearly independent mode shapes at the DOFs of ``mass``.
    mass : (n, n) array_like or sparse matrix
        Positive definite on the span of the shapes.
    method : {"symmetric", "baruch", "gram-schmidt"}, default "symmetric"
        - ``"symmetric"``: the paper's Eq. (25), Targoff's symmetric
          orthogonalization ``Phi_c = Phi (Phi^T M Phi)^(-1/2)``.
        - ``"baruch"``: Baruch and Bar-Itzhack's optimal weighted
          orthogonalization (AIAA J. 16, 1978): the mass-orthonormal set closest
          to ``Phi`` in ``||N (Phi_c - Phi)||_F`` with ``N^T N = M``, computed as
          ``N^-1 U V^T`` from the SVD ``N Phi = U S V^T`` (a polar
          decomposition). In exact arithmetic this is the same set as Eq. (25),
          which is what makes Eq. (25) optimal; the SVD route is the stabler one.
        - ``"gram-schmidt"``: mass-weighted modified Gram-Schmidt in mode
          order; keeps the first mode's shape, changes later ones more.

    Returns
    -------
    (n, m) numpy.ndarray
        A new array.

    Raises
    ------
    DataError
        If the method is unknown, the shapes do not fit ``mass``, or they are
        linearly dependent in the mass inner product.

    Examples
    --------
    >>> import numpy as np, cvxupdate as cu
    >>> problem = cu.problems.kabe_8dof()
    >>> phi = cu.orthogonalize(problem.simulated, problem.model.mass)
    >>> bool(np.allclose(phi.T @ problem.model.mass @ phi, np.eye(2)))
    True
    """
    if not is_choice(method, ORTHOGONALIZATION_METHODS):
        raise DataError(f"unknown orthogonalization method {method!r}; choose one of {list(ORTHOGONALIZATION_METHODS)}")
    phi = real_shapes(shapes, "shapes")
    weight = checked_mass(mass, phi.shape[0])
    phi = phi / np.abs(phi).max()  # one common scale: every method's result is independent of it
    check = orthogonality(phi, weight)
    eigenvalues = scipy.linalg.eigvalsh(check.normalized)
    if eigenvalues[0] <= DEPENDENT_SHAPES_RTOL * eigenvalues[-1]:
        raise DataError(
            "the shapes are linearly dependent in the mass inner product (Phi^T M Phi is singular); "
            "drop the repeated mode before orthogonalizing"
        )
    if method == "symmetric":
        values, vectors = scipy.linalg.eigh(check.generalized_mass)
        return phi @ (vectors / np.sqrt(values)) @ vectors.T
    if method == "baruch":
        dense = weight.toarray()
        try:
            factor = scipy.linalg.cholesky(dense, lower=False)  # M = N^T N with N upper triangular
        except np.linalg.LinAlgError:
            raise DataError("mass is not positive definite; the 'baruch' method needs M = N^T N") from None
        u, _, vt = scipy.linalg.svd(factor @ phi, full_matrices=False)
        return scipy.linalg.solve_triangular(factor, u @ vt, lower=False)
    basis = phi.copy()
    for j in range(basis.shape[1]):
        for k in range(j):
            basis[:, j] -= (basis[:, k] @ (weight @ basis[:, j])) * basis[:, k]
        basis[:, j] /= np.sqrt(basis[:, j] @ (weight @ basis[:, j]))
    return basis


def checked_mass(mass: Any, size: int) -> sp.csr_array:

    try:
        weight = square_sparse(mass, "mass", ModelError)
        check_mass(weight)  # the mass checks of ParameterizedModel: no negative or indefinite mass
    except ModelError as exc:
        raise DataError(str(exc)) from None
    if weight.shape[0] != size:
        raise DataError(
            f"mass is {weight.shape[0]} x {weight.shape[0]} but the shapes have {size} rows; "
            "give the mass matrix at the DOFs of the shapes (a reduced one for test DOFs)"
        )
    return weight
