"""The stacked linear system ``L s = r`` of the submatrix method (Eq. 14-21)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from ._checks import finite_vector, index_vector, readonly, real_array
from .errors import DataError, IdentifiabilityError
from .identifiability import Identifiability, diagnose
from .modal import ModalData
from .model import ParameterizedModel, require_model
from .reduction import Reduction, ReductionSpec, resolve_reduction, static_condensation
from .validation import collinear_warnings

__all__ = ["LinearSystem", "build_system", "check_identifiable"]


@dataclass(frozen=True, eq=False)
class LinearSystem:
    """The stacked system ``L s = r`` (Eq. 18-20) with ``s = theta - theta0``.

    Attributes
    ----------
    matrix : (q, p) numpy.ndarray
        ``L``: column ``j`` stacks the columns of ``L_j = K_jR Phi_m`` (Eq. 15, 19).
    rhs : (q,) numpy.ndarray
        ``r``: the stacked columns of ``R = M_R Phi_m Lambda_m - K_aR Phi_m`` (Eq. 16, 20).
    rows : (q, 2) numpy.ndarray of int
        For each row, the model DOF (a test DOF) and the mode (0-based index
        into the data) it comes from.
    model : ParameterizedModel
        The model whose nominal values are ``theta0``.
    reduction : Reduction
        The reduction used to build the system.
    """

    matrix: np.ndarray
    rhs: np.ndarray
    rows: np.ndarray
    model: ParameterizedModel
    reduction: Reduction

    def __post_init__(self) -> None:
        model = require_model(self.model, "LinearSystem.model")
        if not isinstance(self.reduction, Reduction) or self.reduction.n_dof != model.n_dof:
            raise DataError(f"LinearSystem.reduction must be a Reduction of the model's {model.n_dof} DOFs")
        matrix = real_array(self.matrix, "LinearSystem.matrix", DataError, "must be a real (q, p) matrix")
        if matrix.ndim != 2 or matrix.shape[1] != model.n_groups or not np.all(np.isfinite(matrix)):
            raise DataError(f"LinearSystem.matrix must be a finite (q, {model.n_groups}) matrix, got {matrix.shape}")
        rhs = finite_vector(self.rhs, "LinearSystem.rhs", DataError, length=matrix.shape[0])
        rows = real_array(self.rows, "LinearSystem.rows", DataError, "must be a (q, 2) integer array")
        if rows.shape != (matrix.shape[0], 2) or matrix.shape[0] == 0:
            raise DataError(f"LinearSystem.rows must be a (q, 2) array of (DOF, mode) pairs, q = {matrix.shape[0]} > 0")
        rows = index_vector(rows.ravel(), "LinearSystem.rows", DataError, upper=model.n_dof, unique=False).reshape(
            -1, 2
        )
        if not np.all(np.isin(rows[:, 0], self.reduction.dofs)):
            raise DataError("LinearSystem.rows name DOFs that are not test DOFs of LinearSystem.reduction")
        for field, value in (("matrix", matrix), ("rhs", rhs), ("rows", rows)):
            object.__setattr__(self, field, readonly(value))

    @property
    def n_equations(self) -> int:
        """``q = r * m``."""
        return self.matrix.shape[0]

    @property
    def n_parameters(self) -> int:
        """``p``."""
        return self.matrix.shape[1]

    @property
    def n_modes(self) -> int:
        """Number of measured modes ``m`` in the system."""
        return int(self.rows[:, 1].max()) + 1

    def influence(self) -> np.ndarray:
        """Relative effect of each group on the equations: ``|theta0_j| ||L_j|| / ||L diag(theta0)||``.

        A group with a tiny influence changes the equations less than round-off
        or measurement error can: its value cannot be identified from the data.
        Groups with a zero nominal value are measured by ``||L_j||`` alone.
        """
        weights = np.where(self.model.nominal != 0, np.abs(self.model.nominal), 1.0)
        effects = np.linalg.norm(self.matrix, axis=0) * weights
        total = float(np.linalg.norm(effects))
        return effects / total if total > 0 else effects

    @property
    def names(self) -> tuple[str, ...]:
        """The group names, one per column."""
        return self.model.names

    def residual(self, s: np.ndarray) -> np.ndarray:
        """Return the residual ``L s - r`` of Eq. (18).

        Parameters
        ----------
        s : (p,) array_like
            Scaling factors ``theta - theta0``.

        Returns
        -------
        (q,) numpy.ndarray
        """
        return self.matrix @ finite_vector(s, "s", DataError, length=self.n_parameters) - self.rhs

    def scaled_singular_values(self) -> np.ndarray:
        """Singular values of ``L`` with its columns scaled to unit norm, largest first.

        The column scaling makes the rank judgement independent of the units of
        the group values.
        """
        return np.linalg.svd(unit_columns(self.matrix)[0], compute_uv=False)

    def condition_number(self) -> float:
        """Condition number of the column-scaled ``L`` (inf when rank-deficient)."""
        values = self.scaled_singular_values()
        return float(values[0] / values[-1]) if values[-1] > 0 else math.inf


#: How :func:`build_system` may form ``L``.
ASSEMBLIES = ("auto", "elements", "columns", "adjoint")

#: Element deformations are multiplied in chunks of this many rows (bounds the workspace).
ELEMENT_CHUNK = 20_000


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
    - ``"auto"``: ``"elements"`` when the model has element data (accuracy
      first), else ``"adjoint"`` when its ``(p + 2) m`` solves are fewer than
      ``r`` (a Guyan reduction), else ``"columns"``.

    The two forms that multiply ``K_j Psi`` first ("columns", "adjoint")
    lose digits for smooth shapes: the nodal forces of one group nearly
    cancel, and ``T^T`` sums them again. On a 3,000-bay boom (36,000 DOF)
    they were 1e-7 off (relative to ``max |L|``) where the element form was
    4e-11 off, both against a long-double evaluation with the same ``T``
    (``tests/test_sparse_path.py``). "adjoint" is the fastest for few groups;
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
    if not isinstance(check, bool):
        raise DataError(f"check must be True or False, got {check!r}")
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
        reduction_ = resolve_reduction(reduction, model, dofs)
    assembly = _choose_assembly(assembly, model, data, reduction_)
    if assembly != "adjoint":
        reduction_.dense_transform()
    with np.errstate(over="ignore", invalid="ignore"):  # overflow is reported just below
        psi = reduction_.expand(data.shapes)
        if assembly == "adjoint":
            matrix = _adjoint_columns(model, reduction_, psi)
        elif assembly == "elements":
            matrix = np.column_stack([_element_block(B, k, reduction_.transform, psi) for B, k in model.deformations])
        else:
            matrix = np.column_stack([_group_block(group, reduction_.transform, psi) for group in model.groups])
        loads = np.asarray(model.mass @ psi) * data.eigenvalues
        if model.fixed.nnz:
            loads = loads - np.asarray(model.fixed @ psi)
        rhs = reduction_.project(loads).ravel(order="F") - matrix @ model.nominal
        scales = np.append(np.linalg.norm(matrix, axis=0), np.linalg.norm(rhs))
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
    if model.deformations is not None:
        return "elements"
    solves_adjoint = (model.n_groups + 2) * data.n_modes
    if reduction.transform is None and solves_adjoint < reduction.n_test_dofs:
        return "adjoint"
    return "columns"


def _element_block(B: sp.csr_array, k: np.ndarray, transform: Any, psi: np.ndarray) -> np.ndarray:
    """``vec((B T)^T diag(k) (B Psi))``, in chunks of elements (the element-deformation form of Eq. 15)."""
    block = np.zeros((transform.shape[1], psi.shape[1]))
    for start in range(0, B.shape[0], ELEMENT_CHUNK):
        part = B[start : start + ELEMENT_CHUNK]
        strained = part @ transform
        forces = k[start : start + ELEMENT_CHUNK, None] * np.asarray(part @ psi)
        block += np.asarray(strained.T @ forces)
    return block.ravel(order="F")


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
    columns = []
    for start in range(0, model.n_groups, per_block):
        groups = model.groups[start : start + per_block]
        forces = np.column_stack([np.asarray(group @ psi) for group in groups])
        projected = reduction.project(forces)
        columns.extend(projected[:, j * m : (j + 1) * m].ravel(order="F") for j in range(len(groups)))
    return np.column_stack(columns)


def check_identifiable(system: LinearSystem, *, allow_rank_deficient: bool = False) -> Identifiability:
    """Diagnose ``L`` and raise unless it has full column rank.

    Checks the counting condition ``q >= p`` (Eq. 21), the groups that do not
    act on the data, and then the rank of the column-scaled ``L``. This is the
    one place where a solve decides whether a rank-deficient system is an error.

    Parameters
    ----------
    system : LinearSystem
    allow_rank_deficient : bool, default False
        True for solves that pick one solution of a rank-deficient system
        (regularized ones): the diagnosis is returned without raising.

    Returns
    -------
    Identifiability
        See :func:`cvxupdate.identifiability`.

    Raises
    ------
    IdentifiabilityError
        With the number of missing equations and the modes or test DOFs that
        would supply them, or with the groups that the data cannot tell apart.
    """
    if not isinstance(system, LinearSystem):
        raise IdentifiabilityError(f"system must be a LinearSystem from build_system(), got {type(system).__name__}")
    return diagnose(system).require(allow_rank_deficient=allow_rank_deficient)


def unit_columns(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Scale the columns of ``matrix`` to unit norm; return it and the norms (zero columns stay zero)."""
    norms = np.linalg.norm(matrix, axis=0)
    safe = np.where(norms > 0, norms, 1.0)
    return matrix / safe, norms
