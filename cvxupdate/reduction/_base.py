"""The reduction type: the map ``T`` from the test DOFs to all DOFs (Eq. 10), and the identity."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._linalg._checks import index_vector, operand, readonly, readonly_sparse, real_array, square_sparse
from .._linalg.factorization import Factorization
from ..errors import DataError, ReductionError
from ..model._parameterized import ParameterizedModel, require_model

__all__ = ["Reduction", "ReductionSpec", "StaticCondensation", "identity"]


@dataclass(frozen=True, eq=False)
class Reduction:
    """The map ``T`` from the test DOFs to all DOFs (Eq. 10).

    Attributes
    ----------
    kind : str
        ``"none"`` (the modes cover every DOF), ``"guyan"``, ``"irs"`` or ``"serep"``.
    dofs : (r,) numpy.ndarray of int
        The test DOFs, in the order of the rows of the reduced matrices.
    transform : (n, r) numpy.ndarray or scipy.sparse.csr_array or None
        ``T``; its rows at ``dofs`` form the identity (for SEREP with fewer
        modes than test DOFs, a projector onto the retained modes). None when
        the reduction acts through ``condensation`` without forming ``T``
        (large models, see :func:`cvxupdate.build_system`);
        :meth:`dense_transform` forms it.
    condensation : StaticCondensation or None
        The factored ``K_dd`` of a Guyan reduction that was not formed.
    """

    kind: str
    dofs: np.ndarray
    transform: Any = None
    condensation: Any = None

    def __post_init__(self) -> None:
        if not isinstance(self.kind, str) or not self.kind:
            raise ReductionError(f"Reduction.kind must be a non-empty string such as 'guyan', got {self.kind!r}")
        dofs = index_vector(self.dofs, "Reduction.dofs", ReductionError)
        if self.transform is None:
            if not isinstance(self.condensation, StaticCondensation):
                raise ReductionError("a Reduction needs its transform (n, r), or a StaticCondensation")
            if not np.array_equal(self.condensation.active, dofs):
                raise ReductionError("Reduction.dofs differ from the condensation's test DOFs")
            object.__setattr__(self, "dofs", dofs)
            return
        transform = self.transform
        if sp.issparse(transform):
            if np.iscomplexobj(transform.data) or not np.issubdtype(transform.dtype, np.number):
                raise ReductionError(f"Reduction.transform must be a real (n, r) matrix, got dtype {transform.dtype}")
            transform = readonly_sparse(sp.csr_array(transform, dtype=np.float64, copy=True))
            finite = np.all(np.isfinite(transform.data))
        else:
            transform = readonly(
                real_array(transform, "Reduction.transform", ReductionError, "must be a real (n, r) matrix")
            )
            finite = np.all(np.isfinite(transform))
        if transform.ndim != 2 or transform.shape[1] != dofs.size or (dofs.size and dofs.max() >= transform.shape[0]):
            raise ReductionError(
                f"Reduction.transform has shape {transform.shape}; expected (n, {dofs.size}) with n > every test DOF"
            )
        if not finite:
            raise ReductionError("Reduction.transform contains NaN or inf")
        object.__setattr__(self, "dofs", dofs)
        object.__setattr__(self, "transform", transform)

    def dense_transform(self) -> Any:
        """``T``, formed (``r`` solves, then cached) when the reduction holds only a condensation."""
        if self.transform is None:
            object.__setattr__(self, "transform", readonly(self.condensation.transform()))
        return self.transform

    @property
    def n_dof(self) -> int:
        """Number of model DOFs ``n``."""
        return self.condensation.n_dof if self.transform is None else self.transform.shape[0]

    @property
    def n_test_dofs(self) -> int:
        """Number of test DOFs ``r``."""
        return self.dofs.size

    def expand(self, shapes: np.ndarray) -> np.ndarray:
        """Expand shapes at the test DOFs to all DOFs: ``T phi_a`` (Eq. 10)."""
        shapes = operand(shapes, self.n_test_dofs, "shapes", ReductionError)
        if self.transform is None:
            return self.condensation.expand(shapes)
        return np.asarray(self.transform @ shapes)

    def project(self, vectors: np.ndarray) -> np.ndarray:
        """Apply ``T^T`` to (n, k) vectors, giving (r, k) (k solves when ``T`` is not formed)."""
        vectors = operand(vectors, self.n_dof, "vectors", ReductionError)
        if self.transform is None:
            return self.condensation.project(vectors)
        return np.asarray(self.transform.T @ vectors)

    def apply(self, matrix: Any) -> np.ndarray:
        """Return the dense reduced matrix ``T^T A T`` (Eq. 12-13), symmetrized against round-off."""
        matrix = square_sparse(matrix, "matrix", ReductionError, size=self.n_dof)
        transform = self.dense_transform()
        reduced = transform.T @ (matrix @ transform)
        reduced = reduced.toarray() if sp.issparse(reduced) else np.asarray(reduced)
        return (reduced + reduced.T) / 2.0

    def reduced_model(self, model: ParameterizedModel) -> ParameterizedModel:
        """The test-analysis model: ``M_R``, ``K_fixed,R`` and every ``K_jR`` on the test DOFs (Eq. 12-13).

        The result is a :class:`ParameterizedModel` with ``r`` DOFs (in the order
        of :attr:`dofs`) and the same groups, names and nominal values, so that
        ``cvxupdate.normal_modes(tam.with_nominal(theta))`` gives the TAM's
        modes for any ``theta``. Its matrices are dense-backed (``r x r``).
        """
        if require_model(model).n_dof != self.n_dof:
            raise DataError(f"this reduction is for a model with {self.n_dof} DOFs, not {model.n_dof}")
        return ParameterizedModel(
            mass=self.apply(model.mass),
            groups=[self.apply(group) for group in model.groups],
            nominal=model.nominal,
            fixed=self.apply(model.fixed),
            names=model.names,
        )


#: What ``reduction=`` accepts: a name (``"guyan"``, ``"irs"``, ``"serep"``), a name with
#: options (``("serep", {"n_modes": 3})``), a ready Reduction, or a callable
#: ``(model, dofs) -> Reduction`` that builds from ``model``'s nominal stiffness.
ReductionSpec = (
    str | tuple[str, Mapping[str, Any]] | Reduction | Callable[[ParameterizedModel, np.ndarray], Reduction] | None
)


def identity(model: ParameterizedModel, dofs: Any = None) -> Reduction:
    """The no-reduction case: the modes are given at every DOF, possibly reordered.

    Raises
    ------
    DataError
        If ``dofs`` is not a permutation of all the model's DOFs.
    """
    n = require_model(model).n_dof
    order = np.arange(n) if dofs is None else index_vector(dofs, "dofs", DataError, upper=n)
    if order.size != n:
        raise DataError(f"no reduction needs the modes at all {n} DOFs, got {order.size}; use reduction='guyan'")
    transform = sp.csr_array((np.ones(n), (order, np.arange(n))), shape=(n, n))
    return Reduction("none", order, transform)


@dataclass(frozen=True, eq=False)
class StaticCondensation:
    """The factored dependent block of Guyan's partition (Eq. 9), applied without forming ``T``.

    ``T = [I; -K_dd^{-1} K_da]`` (Eq. 11) acts through one factorization of
    ``K_dd``: :meth:`expand` costs one solve per column, :meth:`project` (``T^T Y``)
    one solve per column, :meth:`transform` (the dense ``T``) ``r`` solves.

    Attributes
    ----------
    active, dependent : numpy.ndarray of int
        The test DOFs and the other DOFs.
    factor : cvxupdate.factorization.Factorization
        Of ``K_dd``.
    coupling : scipy.sparse.csc_array
        ``K_da``, (n_d, r).
    """

    active: np.ndarray
    dependent: np.ndarray
    factor: Factorization
    coupling: Any

    @property
    def n_dof(self) -> int:
        """Number of model DOFs ``n``."""
        return self.active.size + self.dependent.size

    def expand(self, shapes: np.ndarray) -> np.ndarray:
        """``T phi_a`` (Eq. 10): (r, k) shapes at the test DOFs to (n, k), with k solves."""
        shapes = np.asarray(shapes, dtype=np.float64)
        block = shapes.reshape(shapes.shape[0], -1)  # a vector as one column
        out = np.empty((self.n_dof, block.shape[1]))
        out[self.active] = block
        for columns, solution in self.factor.solve_blocks(self.coupling @ block):
            out[self.dependent, columns] = -solution
        return out.reshape(self.n_dof, *shapes.shape[1:])

    def project(self, vectors: np.ndarray) -> np.ndarray:
        """``T^T Y = Y_a - K_ad K_dd^{-1} Y_d`` for (n, k) vectors, with k solves."""
        vectors = np.asarray(vectors, dtype=np.float64)
        block = vectors.reshape(vectors.shape[0], -1)  # a vector as one column
        out = block[self.active]
        for columns, solution in self.factor.solve_blocks(block, rows=self.dependent):
            out[:, columns] -= self.coupling.T @ solution
        return out.reshape(self.active.size, *vectors.shape[1:])

    def transform(self) -> np.ndarray:
        """The dense ``(n, r)`` Guyan transformation ``T`` (Eq. 11), with r solves in blocks.

        Each block of solutions goes straight into the dependent rows of ``T``:
        no second ``(n, r)`` array (solving into a row-major block first and
        copying whole rows was slower, mostly for the fresh memory of that
        second array; ``benchmarks/bench_large.py``).
        """
        r = self.active.size
        out = np.empty((self.n_dof, r))
        for columns, solution in self.factor.solve_blocks(self.coupling):
            out[self.dependent, columns] = -solution
        out[self.active] = 0.0
        out[self.active, np.arange(r)] = 1.0
        return out
