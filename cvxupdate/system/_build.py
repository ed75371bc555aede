"""The stacked linear system ``L s = r`` of the submatrix method (Eq. 14-21)."""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from .._defaults import ELEMENT_CHUNK, TRANSFORM_BYTES_LIMIT
from .._linalg._checks import flag, readonly
from .._linalg._scaling import column_norms
from ..errors import DataError
from ..modal._modal_data import ModalData
from ..model._parameterized import ParameterizedModel, require_model
from ..reduction._base import Reduction, ReductionSpec
from ..reduction._guyan import static_condensation
from ..reduction._lookup import resolve_reduction
from ._diagnosis import check_identifiable
from ._linear_system import LinearSystem
from .validation import collinear_warnings

__all__ = ["ASSEMBLIES", "build_system"]

#: How :func:`build_system` may form ``L``.
ASSEMBLIES = ("auto", "elements", "columns", "adjoint")


def build_system(
    model: ParameterizedModel,
    data: ModalData,
    reduction: ReductionSpec = "guyan",
    *,
    check: bool = True,
    assembly: str = "auto",
    backend: str = "auto",
) -> LinearSystem:
    """Build ``L s = r`` from the model and the measured modes (Eq. 14-20).

    With the reduction ``T`` and ``Psi = T Phi_m``, every block is formed from
    the action of the sparse matrices on ``Psi``, which equals Eq. (15)-(16)
    with ``K_jR = T^T K_j T`` without forming any reduced submatrix:

    - ``assembly="elements"``: ``L_j = (B_j T)^T diag(k_j) (B_j Psi)`` from the
      group's element deformations (models from :func:`cvxupdate.elements.assemble`);
      it does not cancel for smooth shapes;
    - ``"columns"``: ``L_j = T^T (K_j Psi)``, restricted to the DOFs group j touches;
    - ``"adjoint"``: the Guyan ``T`` is never formed: ``Psi`` takes ``m`` solves with
      the factored ``K_dd`` and ``T^T (K_j Psi)`` ``p*m`` more, instead of ``r``;
    - ``"auto"``: the ordering by cost: ``"adjoint"`` when its ``(p + 2) m``
      solves are fewer than ``r / 2`` (a Guyan reduction with few groups),
      else ``"elements"`` when the model has element data, else ``"columns"``.

    The two forms that multiply ``K_j Psi`` first ("columns", "adjoint")
    lose digits for smooth shapes: the nodal forces of one group nearly
    cancel, and ``T^T`` sums them again. On a 3,000-bay boom (36,000 DOF)
    they were 1e-7 off (relative to ``max |L|``) where the element form was
    4e-11 off, both against a long-double evaluation with the same ``T``
    (``tests/system/test_sparse_assembly.py``). "adjoint" is the fastest for few groups;
    ask for it when that accuracy is enough.

    The right-hand side is ``R = T^T (M Psi Lambda - K_fixed Psi) - sum_j theta0_j L_j``
    (Eq. 16), so ``K(theta0) Psi`` is never formed.

    Parameters
    ----------
    model : ParameterizedModel
    data : ModalData
        Measured shapes at the test DOFs and their eigenvalues.
    reduction : None, "guyan", Reduction or callable, default "guyan"
        How to reduce the model to the test DOFs. Ignored when the data cover
        every DOF (then no reduction is done); when they do not, None is an error.
    check : bool, default True
        Check identifiability (Eq. 21 and the rank of ``L``) and raise if it fails.
    assembly : {"auto", "elements", "columns", "adjoint"}, default "auto"
        How ``L`` is formed (above); "adjoint" needs ``reduction="guyan"``.
    backend : {"auto", "cholmod", "pardiso", "superlu"}, default "auto"
        The factorization of ``K_dd`` for ``reduction="guyan"``
        (:func:`cvxupdate.factorization.factorize`).

    Returns
    -------
    LinearSystem

    Raises
    ------
    DataError
        If the data do not fit the model, or ``assembly`` is unknown or not
        possible with this model and reduction.
    ReductionError
        If the reduction fails (e.g. a singular ``K_dd``).
    IdentifiabilityError
        If ``check`` and the system cannot determine every group (see
        :func:`check_identifiable`).
    """
    require_model(model)
    check = flag(check, "check", DataError)
    if not isinstance(data, ModalData):
        raise DataError(f"data must be a ModalData, got {type(data).__name__}")
    if not isinstance(assembly, str) or assembly not in ASSEMBLIES:
        raise DataError(f"unknown assembly {assembly!r}; choose one of {list(ASSEMBLIES)}")
    if assembly == "elements" and model.deformations is None:
        raise DataError("assembly='elements' needs a model with element data (built by cvxupdate.elements.assemble)")
    dofs = data.model_dofs(model.n_dof)
    guyan_by_name = isinstance(reduction, str) and reduction == "guyan" and dofs.size < model.n_dof
    if guyan_by_name:
        condensation = static_condensation(model, dofs, backend=backend)
        reduction_ = Reduction("guyan", dofs, condensation=condensation)
    else:
        if assembly == "adjoint":
            raise DataError("assembly='adjoint' needs reduction='guyan' and modes at only some DOFs")
        reduction_ = resolve_reduction(reduction, model, dofs, n_measured=data.n_modes)
    assembly = _choose_assembly(assembly, model, data, reduction_)
    blocked = (
        assembly == "elements" and reduction_.transform is None and 8 * model.n_dof * dofs.size > TRANSFORM_BYTES_LIMIT
    )
    if assembly != "adjoint" and not blocked:
        reduction_.dense_transform()
    with np.errstate(over="ignore", invalid="ignore"):  # overflow is reported just below
        psi = reduction_.expand(data.shapes)
        if assembly == "adjoint":
            matrix = _adjoint_columns(model, reduction_, psi)
        elif blocked:
            matrix = _element_columns_blocked(model, reduction_.condensation, psi)
        elif assembly == "elements":
            matrix = np.column_stack([_element_block(B, k, reduction_.transform, psi) for B, k in model.deformations])
        else:
            matrix = np.column_stack([_group_block(group, reduction_.transform, psi) for group in model.groups])
        loads = np.asarray(model.mass @ psi) * data.eigenvalues
        if model.fixed.nnz:
            loads = loads - np.asarray(model.fixed @ psi)
        rhs = reduction_.project(loads).ravel(order="F") - matrix @ model.nominal
        scales = column_norms(np.column_stack([matrix, rhs]))  # scaled first: inf only if they overflow
    if not (np.all(np.isfinite(matrix)) and np.all(np.isfinite(rhs)) and np.all(np.isfinite(scales))):
        raise DataError("L or r overflowed to inf: rescale the model or the mode shapes (e.g. mass-normalize them)")
    collinear_warnings(data, psi, model)  # raises DataError on the same mode twice
    rows = np.column_stack([np.tile(dofs, data.n_modes), np.repeat(np.arange(data.n_modes), dofs.size)])
    system = LinearSystem(readonly(matrix), readonly(rhs), readonly(rows), model, reduction_)
    if check:
        check_identifiable(system)
    return system


def _choose_assembly(assembly: str, model: ParameterizedModel, data: ModalData, reduction: Reduction) -> str:
    if assembly != "auto":
        return assembly
    solves_adjoint = (model.n_groups + 2) * data.n_modes
    if reduction.transform is None and solves_adjoint < reduction.n_test_dofs / 2:
        return "adjoint"
    return "elements" if model.deformations is not None else "columns"


def _element_block(B: sp.csr_array, k: np.ndarray, transform: Any, psi: np.ndarray) -> np.ndarray:
    """``vec((B T)^T diag(k) (B Psi))``, in chunks of elements (the element-deformation form of Eq. 15)."""
    block = np.zeros((transform.shape[1], psi.shape[1]))
    for start in range(0, B.shape[0], ELEMENT_CHUNK):
        part = B[start : start + ELEMENT_CHUNK]
        strained = part @ transform
        forces = k[start : start + ELEMENT_CHUNK, None] * np.asarray(part @ psi)
        block += np.asarray(strained.T @ forces)
    return block.ravel(order="F")


def _element_columns_blocked(model: ParameterizedModel, condensation: Any, psi: np.ndarray) -> np.ndarray:
    """Every ``vec((B_j T)^T diag(k_j) (B_j Psi))`` with Guyan's ``T`` solved a block of columns at a time.

    The element-deformation form of Eq. 15 as :func:`_element_block` forms it,
    without the ``(n, r)`` ``T``: each block of ``K_dd^{-1} K_da`` columns is
    strained through every group's elements (in chunks) and dropped, so the
    memory beyond the factor is one block and the element forces ``k_j B_j Psi``.
    """
    active, dependent = condensation.active, condensation.dependent
    r, m = active.size, psi.shape[1]
    chunks = []  # (group, B on the dependent DOFs, B on the test DOFs, element forces), ELEMENT_CHUNK rows each
    for j, (B, k) in enumerate(model.deformations):
        csr = sp.csr_array(B)
        for start in range(0, csr.shape[0], ELEMENT_CHUNK):
            part = csr[start : start + ELEMENT_CHUNK]
            forces = k[start : start + ELEMENT_CHUNK, None] * np.asarray(part @ psi)
            csc = sp.csc_array(part)
            chunks.append((j, sp.csr_array(csc[:, dependent]), sp.csc_array(csc[:, active]), forces))
    blocks = np.zeros((model.n_groups, r, m))
    for columns, solved in condensation.factor.solve_blocks(condensation.coupling):
        solution = np.ascontiguousarray(solved)  # row-major once: a sparse product would copy it every time
        for j, on_dependent, on_active, forces in chunks:
            # B T for these columns of T: identity rows at the test DOFs, -K_dd^{-1} K_da below.
            strained = on_active[:, columns].toarray() - on_dependent @ solution
            blocks[j, columns] += strained.T @ forces
    return np.column_stack([block.ravel(order="F") for block in blocks])


def _group_block(group: Any, transform: Any, psi: np.ndarray) -> np.ndarray:
    """``vec(T^T (K_j Psi))`` on the rows group j touches (Eq. 15 without ``K_jR``)."""
    coo = sp.coo_array(group)
    touched, local = np.unique(coo.coords[0], return_inverse=True)
    rows = sp.csr_array((coo.data, (local, coo.coords[1])), shape=(touched.size, group.shape[1]))
    return np.asarray(transform[touched].T @ (rows @ psi)).ravel(order="F")


def _adjoint_columns(model: ParameterizedModel, reduction: Reduction, psi: np.ndarray) -> np.ndarray:
    """Every ``vec(T^T K_j Psi)`` with ``T^T`` applied by solves: ``p*m`` of them, in blocks of groups."""
    m = psi.shape[1]
    per_block = max(1, 256 // m)
    columns: list[np.ndarray] = []
    for start in range(0, model.n_groups, per_block):
        groups = model.groups[start : start + per_block]
        forces = np.column_stack([np.asarray(group @ psi) for group in groups])
        projected = reduction.project(forces)
        columns.extend(projected[:, j * m : (j + 1) * m].ravel(order="F") for j in range(len(groups)))
    return np.column_stack(columns)
