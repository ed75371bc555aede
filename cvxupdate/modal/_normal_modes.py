"""Normal modes of a model: the eigenproblem ``K(theta) phi = lambda M phi`` (Eq. 1)."""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg
import scipy.sparse.linalg as spla

from .._defaults import (
    DENSE_EIGEN_LIMIT,
    MODE_SIGN_TIE_RTOL,
    RIGID_EIGENVALUE_FLOOR,
    RIGID_EIGENVALUE_RTOL,
    SINGULAR_STIFFNESS_SHIFT,
)
from .._linalg._checks import index_scalar
from .._linalg.factorization import Factorization, factorize
from ..errors import ModelError, ReductionError
from ..model._parameterized import ParameterizedModel, require_model
from ._modal_data import ModalData

__all__ = ["normal_modes"]


def normal_modes(model: ParameterizedModel, theta: Any = None, n_modes: int | None = None) -> ModalData:
    """Solve ``K(theta) phi = lambda M phi`` (Eq. 2) for the lowest modes, mass-normalized.

    Parameters
    ----------
    model : ParameterizedModel
    theta : (p,) array_like, optional
        Group values; the model's nominal values when None.
    n_modes : int, optional
        How many of the lowest modes; all when None (dense models only).

    Returns
    -------
    ModalData
        Shapes at every DOF with ``phi^T M phi = I``, each signed so that its
        largest-magnitude entry is positive; where several entries share that
        magnitude (to ``MODE_SIGN_TIE_RTOL``, as on a symmetric structure) the
        first of them in DOF order is, so that the sign does not depend on the
        machine's round-off.

    Raises
    ------
    ModelError
        If the mass matrix is singular (massless DOFs: reduce them first) or
        ``n_modes`` is out of range.
    """
    return lowest_modes(model, theta, n_modes)


def lowest_modes(
    model: ParameterizedModel, theta: Any = None, n_modes: int | None = None, *, definite: bool = False
) -> ModalData:
    """:func:`normal_modes`, and with ``definite=True`` a fast refusal of a K(theta) that is not positive definite.

    An iterative method's trial point with a mechanism (a group value driven to
    zero) fails the sparse Cholesky factorization of K(theta) at once; by
    default the eigensolution then goes on, with an LU of a shifted K, to count
    the rigid-body modes for the error message, which costs hundreds of LU
    solves on a large model. With ``definite=True`` it raises :class:`ModelError`
    as soon as the factorization fails.
    """
    return lowest_modes_and_factor(model, theta, n_modes, definite=definite)[0]


def lowest_modes_and_factor(
    model: ParameterizedModel, theta: Any = None, n_modes: int | None = None, *, definite: bool = False
) -> tuple[ModalData, Factorization | None]:
    """:func:`lowest_modes` and the Cholesky factorization of ``K(theta)`` its shift-invert used (None on the
    dense path, or where ``K(theta)`` is singular), for callers that solve with ``K(theta)`` too."""
    model = require_model(model)
    factor: Factorization | None = None
    stiffness = model.stiffness(theta)
    n = model.n_dof
    if n_modes is not None:
        n_modes = index_scalar(n_modes, "n_modes", ModelError, upper=n + 1)
        if n_modes == 0:
            raise ModelError("n_modes must be at least 1")
    singular = False
    if n <= DENSE_EIGEN_LIMIT:
        last = n - 1 if n_modes is None else n_modes - 1
        try:
            values, vectors = scipy.linalg.eigh(stiffness.toarray(), model.mass.toarray(), subset_by_index=(0, last))
        except np.linalg.LinAlgError:
            raise ModelError(
                "mass is singular (massless DOFs); normal_modes needs a positive definite mass matrix"
            ) from None
    else:
        if n_modes is None:
            raise ModelError(f"the model has {n} DOFs; pass n_modes for a sparse eigensolution")
        start = np.random.default_rng(0).standard_normal(n)  # fixed start vector: reproducible modes
        if n_modes >= n:
            raise ModelError(f"the sparse eigensolver finds at most {n - 1} of the {n} modes; lower n_modes")
        try:
            try:
                # Shift-invert about 0 with one sparse Cholesky of K (issue 6): a shift of a fixed
                # fraction of K does not separate the low modes of a large, flexible structure.
                factor = factorize(stiffness, name="the stiffness matrix")
            except ReductionError as exc:  # K singular: rigid-body modes, reported below
                if definite:
                    raise ModelError(f"K(theta) is not positive definite: {exc}") from None
                singular = True
                shift = -SINGULAR_STIFFNESS_SHIFT * abs(stiffness.diagonal()).max()
                values, vectors = spla.eigsh(stiffness, k=n_modes, M=model.mass, sigma=shift, which="LM", v0=start)
            else:
                inverse = spla.LinearOperator((n, n), matvec=factor.solve, dtype=np.float64)
                values, vectors = spla.eigsh(
                    stiffness, k=n_modes, M=model.mass, sigma=0.0, which="LM", v0=start, OPinv=inverse
                )
        except (spla.ArpackError, RuntimeError) as exc:  # ArpackNoConvergence is an ArpackError
            raise ModelError(f"the sparse eigensolution of K(theta) phi = lambda M phi failed: {exc}") from None
        order = np.argsort(values)
        values, vectors = values[order], vectors[:, order]
        vectors = vectors / np.sqrt(np.einsum("ij,ij->j", vectors, model.mass @ vectors))
    # Zero to round-off, relative to the largest computed eigenvalue. When K failed its Cholesky
    # factorization, all of the lowest computed modes may be mechanisms (then that test sees nothing),
    # so zero is also judged against a few round-offs of max K_ii / max M_ii, a lower bound of
    # lambda_max; a slender boom's lambda_1 (1.5e-14 of it at 3,000 bays) stays above that.
    floor = RIGID_EIGENVALUE_FLOOR * abs(stiffness.diagonal()).max() / max(abs(model.mass.diagonal()).max(), 1e-300)
    if n <= DENSE_EIGEN_LIMIT and n_modes is not None and n_modes < n and values.min() <= floor:
        singular = not _positive_definite(stiffness)  # dense subset: factor only when the floor matters
    if not singular:
        floor = 0.0
    rigid = np.flatnonzero(values <= max(RIGID_EIGENVALUE_RTOL * abs(values).max(), floor, 1e-300))
    if rigid.size:
        raise ModelError(
            f"the model has {rigid.size} rigid-body mode(s) or mechanism(s) (eigenvalue ~ 0); "
            "support it, or add stiffness, before computing its elastic modes"
        )
    return ModalData(vectors * _sign_convention(vectors), values), factor


def _sign_convention(vectors: np.ndarray) -> np.ndarray:
    """Each mode's sign: that of its first entry (in DOF order) whose magnitude is within
    ``MODE_SIGN_TIE_RTOL`` of its largest.

    The largest entry alone is not enough: a symmetric structure's mode has equal peaks of opposite
    sign, and which of them ``argmax`` picks then depends on the last bit, i.e. on the BLAS kernel of
    the machine (a noise realization added to such modes, and every number derived from it, changed
    between two CPUs).
    """
    magnitude = np.abs(vectors)
    near_peak = magnitude >= (1.0 - MODE_SIGN_TIE_RTOL) * magnitude.max(axis=0)
    first = np.argmax(near_peak, axis=0)
    return np.sign(vectors[first, np.arange(vectors.shape[1])])


def _positive_definite(matrix: Any) -> bool:
    """Whether a small (dense-path) symmetric matrix has a Cholesky factorization."""
    try:
        np.linalg.cholesky(matrix.toarray())
    except np.linalg.LinAlgError:
        return False
    return True
