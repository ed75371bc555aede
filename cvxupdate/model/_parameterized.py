"""The parameterized finite-element model ``K(theta) = K_fixed + sum_j theta_j K_j``."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from .._defaults import COMPACT_GROUPS_LIMIT, DEFORMATION_RTOL, DENSE_MASS_CHECK_LIMIT, MASS_PSD_RTOL, SYMMETRY_RTOL
from .._linalg._checks import check_sparse_dtype, finite_vector, readonly, readonly_sparse, real_matrix, square_sparse
from ..errors import ModelError

__all__ = ["ParameterizedModel", "check_mass", "require_model"]


@dataclass(frozen=True, eq=False)
class ParameterizedModel:
    """A mass matrix and a stiffness matrix written as a sum of scaled group submatrices.

    The stiffness is ``K(theta) = fixed + sum_j theta_j * groups[j]`` (the paper's
    Eq. 3 with ``theta = theta0 + s``): each group is the unit submatrix of the
    elements that share one property (a spring constant, an EA, an EI), so that
    updating ``theta`` keeps the connectivity and the consistency of ``K``.

    Parameters
    ----------
    mass : (n, n) array_like or sparse matrix
        Symmetric positive semidefinite mass matrix with positive total mass.
        Massless DOFs (zero rows) are allowed; negative masses are not.
    groups : sequence of (n, n) array_like or sparse matrix
        The unit submatrices ``K_j``, symmetric, none all zero.
    nominal : (p,) array_like
        The nominal (analytical) group values ``theta0``.
    fixed : (n, n) array_like or sparse matrix, optional
        The stiffness that is not updated. Zero when omitted.
    names : sequence of str, optional
        One unique name per group; ``k1 ... kp`` when omitted.
    deformations : sequence of (B_j, k_j), optional
        Element-level data of each group, as :func:`cvxupdate.elements.assemble`
        makes them: ``B_j`` (sparse, ``(n_e, n)``) maps the DOFs to the
        deformations of the group's elements and ``k_j`` (``(n_e,)``) holds
        their unit stiffnesses, so that ``K_j = B_j^T diag(k_j) B_j``. With
        them, :func:`cvxupdate.build_system` forms ``L_j`` from element
        deformations, which does not cancel for smooth shapes the way ``K_j x``
        does. Checked against ``groups`` (relative tolerance 1e-10).

    Attributes
    ----------
    mass, fixed : scipy.sparse.csr_array
        Owned copies of the inputs (the caller's arrays are never modified).
    groups : tuple of scipy.sparse arrays
        CSR, or COO when ``p`` row-pointer arrays of length ``n`` would
        outweigh the groups' entries (large models with many groups, see
        ``COMPACT_GROUPS_LIMIT``); either supports ``group @ x``.
    deformations : tuple of (scipy.sparse.csr_array, numpy.ndarray) or None
    nominal : numpy.ndarray
        Read-only copy of ``theta0``.
    names : tuple of str

    Raises
    ------
    ModelError
        If a matrix is not square, not of the mass matrix's size, not symmetric,
        not finite, if the mass matrix is not positive semidefinite, if a group is
        all zero, or if ``nominal`` or ``names`` do not match the groups.

    Examples
    --------
    >>> import numpy as np, cvxupdate as cu
    >>> k1 = np.array([[1.0, -1.0], [-1.0, 1.0]])   # spring between DOFs 0 and 1
    >>> k2 = np.array([[0.0, 0.0], [0.0, 1.0]])     # spring from DOF 1 to ground
    >>> model = cu.ParameterizedModel(np.eye(2), [k1, k2], [10.0, 5.0])
    >>> model.stiffness().toarray()
    array([[ 10., -10.],
           [-10.,  15.]])
    """

    mass: Any
    groups: Any
    nominal: Any
    fixed: Any = None
    names: Any = None
    deformations: Any = None

    def __post_init__(self) -> None:
        mass = square_sparse(self.mass, "mass", ModelError)
        n = mass.shape[0]
        if n == 0:
            raise ModelError("mass is empty; the model needs at least one DOF")
        check_mass(mass)
        if sp.issparse(self.groups) or isinstance(self.groups, np.ndarray):
            raise ModelError(
                "groups must be a sequence of (n, n) matrices, one per group; "
                f"got a single {type(self.groups).__name__}"
            )
        try:
            raw_groups = list(self.groups)
        except TypeError:
            raise ModelError("groups must be a sequence of (n, n) matrices, one per group") from None
        if not raw_groups:
            raise ModelError("groups is empty; the model needs at least one group to update")
        compact = len(raw_groups) * (n + 1) > COMPACT_GROUPS_LIMIT
        groups = tuple(_group_matrix(g, f"groups[{j}]", n, compact) for j, g in enumerate(raw_groups))
        p = len(groups)
        nominal = finite_vector(self.nominal, "nominal", ModelError, length=p)
        names = _check_names(self.names, p)
        for j, group in enumerate(groups):
            if group.nnz == 0:
                raise ModelError(
                    f"groups[{j}] ({names[j]!r}) is all zero: it cannot change the stiffness; "
                    "remove it or give it its elements"
                )
        if self.fixed is None:
            fixed = sp.csr_array((n, n), dtype=np.float64)
        else:
            fixed = square_sparse(self.fixed, "fixed", ModelError, size=n)
        deformations = _check_deformations(self.deformations, groups, names)
        for field, value in (
            ("mass", mass),
            ("groups", groups),
            ("nominal", nominal),
            ("fixed", fixed),
            ("names", names),
            ("deformations", deformations),
        ):
            object.__setattr__(self, field, value)
        # Not a field: all groups' COO entries with their owner, for stiffness(); frozen: set by object.__setattr__.
        self._stacked: tuple[np.ndarray, ...]
        object.__setattr__(self, "_stacked", _stack(groups, fixed))

    @property
    def n_dof(self) -> int:
        """Number of DOFs ``n``."""
        return self.mass.shape[0]

    @property
    def n_groups(self) -> int:
        """Number of group parameters ``p``."""
        return len(self.groups)

    def parameters(self, theta: Any = None) -> np.ndarray:
        """Check group values against this model.

        Parameters
        ----------
        theta : (p,) array_like, optional
            Group values; the nominal values when None.

        Returns
        -------
        numpy.ndarray
            A read-only copy of ``theta`` (or :attr:`nominal`).

        Raises
        ------
        ModelError
            If ``theta`` does not have ``p`` finite real entries.
        """
        if theta is None:
            return self.nominal
        return finite_vector(theta, "theta", ModelError, length=self.n_groups)

    def stiffness(self, theta: Any = None) -> sp.csr_array:
        """Assemble ``K(theta) = fixed + sum_j theta_j K_j`` (Eq. 3 / Eq. 23).

        Parameters
        ----------
        theta : (p,) array_like, optional
            Group values; the nominal ``theta0`` when None.

        Returns
        -------
        scipy.sparse.csr_array
            The (n, n) stiffness matrix.
        """
        values = self.parameters(theta)
        rows, cols, entries, owner = self._stacked
        weights = np.append(values, 1.0)[owner]  # the last owner is the fixed part
        n = self.n_dof
        with np.errstate(over="ignore", invalid="ignore"):
            stiffness = sp.coo_array((entries * weights, (rows, cols)), shape=(n, n)).tocsr()
            stiffness.sum_duplicates()
        if not np.all(np.isfinite(stiffness.data)):
            raise ModelError(
                "K(theta) overflows to inf or NaN: theta or the group matrices are too large; rescale them"
            )
        return stiffness

    def with_nominal(self, theta: Any) -> ParameterizedModel:
        """Return the same model with ``theta`` as its nominal values.

        This is how an updated model is made: the (read-only) matrices are
        shared, only the group values change.

        Parameters
        ----------
        theta : (p,) array_like
            The new nominal values.

        Returns
        -------
        ParameterizedModel

        Raises
        ------
        ModelError
            If ``theta`` does not have ``p`` finite real entries.
        """
        values = self.parameters(theta)
        clone = object.__new__(ParameterizedModel)
        for field in ("mass", "groups", "fixed", "names", "deformations", "_stacked"):
            object.__setattr__(clone, field, getattr(self, field))
        object.__setattr__(clone, "nominal", values)
        return clone

    def group_index(self, group: int | str) -> int:
        """Return the 0-based index of a group given by index or by name.

        Raises
        ------
        ModelError
            If no group has that name, or the index is out of range.
        """
        if isinstance(group, str):
            try:
                return self.names.index(group)
            except ValueError:
                raise ModelError(f"no group named {group!r}; groups are {list(self.names)}") from None
        if isinstance(group, (bool, np.bool_)) or not isinstance(group, (int, np.integer)):
            raise ModelError(f"a group is given by its name or its integer index, got {group!r}")
        index = int(group)
        if not -self.n_groups <= index < self.n_groups:
            raise ModelError(f"group index {group} is out of range for {self.n_groups} groups")
        return index % self.n_groups

    def __repr__(self) -> str:
        return (
            f"ParameterizedModel(n_dof={self.n_dof}, groups={list(self.names)}, "
            f"nominal={np.array2string(self.nominal, precision=6)})"
        )


def _group_matrix(value: Any, name: str, n: int, compact: bool) -> Any:
    """A checked group submatrix: CSR, or a canonical read-only COO when ``compact``."""
    if not (compact and sp.issparse(value)):
        matrix = square_sparse(value, name, ModelError, size=n)
        return readonly_coo(matrix.tocoo()) if compact else matrix
    check_sparse_dtype(value, name, ModelError, "cvxupdate works with real symmetric matrices")
    coo = sp.coo_array(value, dtype=np.float64, copy=True)
    if coo.shape != (n, n):
        raise ModelError(f"{name} has shape {coo.shape}, expected ({n}, {n}) like the mass matrix")
    if not np.all(np.isfinite(coo.data)):
        raise ModelError(f"{name} contains NaN or inf")
    coo.sum_duplicates()  # canonical: sorted by (row, col), no duplicates
    coo.eliminate_zeros()
    row, col = coo.coords
    key = row.astype(np.int64) * n + col
    transposed = col.astype(np.int64) * n + row
    mirror = np.argsort(transposed, kind="stable")  # entry i's mirror image is entry mirror[i]
    scale = np.abs(coo.data).max() if coo.nnz else 0.0
    if not np.array_equal(key, transposed[mirror]):
        raise ModelError(f"{name} is not symmetric: its pattern differs from its transpose's")
    if coo.nnz and np.abs(coo.data - coo.data[mirror]).max() > SYMMETRY_RTOL * scale:
        raise ModelError(f"{name} is not symmetric (relative tolerance {SYMMETRY_RTOL:g})")
    return readonly_coo(coo)


def readonly_coo(matrix: sp.coo_array) -> sp.coo_array:
    """Mark the arrays behind a COO array this package owns as read-only and return it."""
    matrix.data.setflags(write=False)
    for index in matrix.coords:
        index.setflags(write=False)
    return matrix


def _stack(groups: tuple, fixed: sp.csr_array) -> tuple[np.ndarray, ...]:
    """All groups' and the fixed part's entries in one COO triple, with the owner of each entry."""
    parts = [sp.coo_array(matrix) for matrix in (*groups, fixed)]
    rows = np.concatenate([part.coords[0] for part in parts]).astype(np.int64)
    cols = np.concatenate([part.coords[1] for part in parts]).astype(np.int64)
    entries = np.concatenate([part.data for part in parts])
    owner = np.repeat(np.arange(len(parts)), [part.nnz for part in parts])
    return tuple(readonly(array) for array in (rows, cols, entries, owner))


def _check_deformations(value: Any, groups: tuple, names: tuple[str, ...]) -> tuple | None:
    if value is None:
        return None
    try:
        pairs = list(value)
    except TypeError:
        raise ModelError("deformations must be a sequence of (B_j, k_j) pairs, one per group") from None
    if len(pairs) != len(groups):
        raise ModelError(f"deformations has {len(pairs)} entries for {len(groups)} groups")
    checked = []
    for j, (pair, group) in enumerate(zip(pairs, groups, strict=True)):
        label = f"deformations[{j}] ({names[j]!r})"
        try:
            B, k = pair
        except (TypeError, ValueError):
            raise ModelError(f"{label} must be a pair (B, k)") from None
        B = real_matrix(B, f"{label} B", ModelError)
        k = finite_vector(k, f"{label} k", ModelError, length=B.shape[0])
        if B.ndim != 2 or B.shape[1] != group.shape[0] or not np.all(np.isfinite(B.data)):
            raise ModelError(f"{label}: B must be a finite ({k.size}, {group.shape[0]}) matrix, got {B.shape}")
        rebuilt = sp.csr_array(B.T @ sp.diags_array(k) @ B)
        difference = abs(rebuilt - sp.csr_array(group)).max() if (rebuilt.nnz or group.nnz) else 0.0
        if difference > DEFORMATION_RTOL * abs(sp.csr_array(group)).max():
            raise ModelError(f"{label}: B^T diag(k) B differs from groups[{j}] by {difference:.3g}")
        checked.append((readonly_sparse(B), k))
    return tuple(checked)


def _check_names(names: Sequence[str] | None, p: int) -> tuple[str, ...]:
    if names is None:
        return tuple(f"k{j + 1}" for j in range(p))
    if isinstance(names, str):
        raise ModelError("names must be a sequence of strings, one per group, not a single string")
    try:
        names = tuple(names)
    except TypeError:
        raise ModelError(f"names must be a sequence of strings, one per group, got {names!r}") from None
    if len(names) != p:
        raise ModelError(f"names has {len(names)} entries for {p} groups")
    for j, name in enumerate(names):
        if not isinstance(name, str) or not name:
            raise ModelError(f"names[{j}] must be a non-empty string, got {name!r}")
    seen: set[str] = set()
    for name in names:
        if name in seen:
            raise ModelError(f"names must be unique; {name!r} appears twice")
        seen.add(name)
    return names


def check_mass(mass: sp.csr_array) -> None:
    """Raise ModelError unless ``mass`` is non-negative on its diagonal, of positive total, and PSD."""
    diagonal = mass.diagonal()
    negative = np.flatnonzero(diagonal < 0)
    if negative.size:
        raise ModelError(
            f"mass has negative diagonal entries (first at DOF {negative[0]}: {diagonal[negative[0]]:.6g}); "
            "masses must be non-negative"
        )
    with np.errstate(over="ignore"):
        total = diagonal.sum()
    if not total > 0:
        raise ModelError("mass has no positive entry on its diagonal; the total mass must be positive")
    n = mass.shape[0]
    off_diagonal = mass - sp.diags_array(diagonal)
    if off_diagonal.count_nonzero() == 0 or n > DENSE_MASS_CHECK_LIMIT:
        return
    lowest = scipy.linalg.eigvalsh(mass.toarray(), subset_by_index=(0, 0))[0]
    if lowest < -MASS_PSD_RTOL * abs(diagonal).max():
        raise ModelError(f"mass is not positive semidefinite: its smallest eigenvalue is {lowest:.6g}")


def require_model(model: Any, name: str = "model") -> ParameterizedModel:
    """Return ``model`` if it is a :class:`ParameterizedModel`, else raise ModelError naming it."""
    if not isinstance(model, ParameterizedModel):
        raise ModelError(f"{name} must be a ParameterizedModel, got {type(model).__name__}")
    return model
