"""Element builder: springs and truss bars, each with a group label, assembled
into a :class:`~cvxupdate.ParameterizedModel`.

Each element contributes ``scale * k_unit`` to the submatrix of its group, so
that the element's stiffness is ``theta_group * scale * k_unit``. With the
default ``scale = 1`` a spring's group value is its spring constant and a bar's
group value is its axial stiffness ``EA``; pass ``scale = A`` to make the group
value Young's modulus instead. An element whose group is ``None`` is not
updated: it goes into the fixed stiffness with ``scale`` as its actual value.

Examples
--------
Two masses on springs, the spring to ground in group ``"ground"``:

>>> import cvxupdate as cu
>>> from cvxupdate.elements import Spring, assemble
>>> model = assemble(
...     [Spring("ground", 0), Spring("link", 0, 1)],
...     masses=[1.0, 2.0],
...     nominal={"ground": 100.0, "link": 50.0},
... )
>>> model.stiffness().toarray()
array([[150., -50.],
       [-50.,  50.]])
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol

import numpy as np
import scipy.sparse as sp

from .._defaults import BUILD_DOF_LIMIT
from .._linalg._checks import finite_vector, index_scalar, index_vector, integer_scalar, real_array, real_matrix
from ..errors import ModelError
from ._parameterized import ParameterizedModel

__all__ = ["Bar", "Deformation", "Element", "Spring", "assemble", "free_dofs", "from_deformations"]


class Element(Protocol):
    """What :func:`assemble` needs from an element (springs, bars, or your own).

    An element belongs to ``group`` (None: the fixed, non-updated part) and
    contributes ``scale * B^T diag(k) B`` to that group's submatrix, where
    ``deformation`` returns the element's DOFs, the matrix ``B`` that maps their
    displacements to the element's independent deformations (elongation, ...)
    and the unit stiffness ``k`` of each deformation. Keeping ``B`` and ``k``
    lets a group's stiffness be applied as ``B^T (k * (B x))``, which does not
    cancel for smooth displacements the way ``K_j x`` does.

    ``group`` and ``scale`` are read-only members, so that frozen dataclasses
    such as :class:`Spring` and :class:`Bar` follow the protocol.
    """

    @property
    def group(self) -> str | None:
        """The element's group name; None for the fixed, non-updated part."""
        ...

    @property
    def scale(self) -> float:
        """The factor on the element's contribution ``B^T diag(k) B``."""
        ...

    def deformation(self, points: np.ndarray | None, n_dof: int, label: str) -> Deformation:
        """Return ``(dofs, B, k)``: ``(d,)`` DOFs, ``(n_def, d)`` and ``(n_def,)`` arrays."""
        ...


class Deformation(NamedTuple):
    """An element's DOFs, deformation matrix ``B`` and unit stiffnesses ``k``."""

    dofs: np.ndarray
    B: np.ndarray
    k: np.ndarray


@dataclass(frozen=True)
class Spring:
    """A linear spring between DOFs ``a`` and ``b``, or from ``a`` to ground when ``b`` is None.

    Its unit matrix is ``[[1, -1], [-1, 1]]`` on ``(a, b)``, or ``[1]`` on ``a``
    (Eq. 4-5 of the paper): ``B = [1, -1]`` (or ``[1]``), ``k = 1``.
    """

    group: str | None
    a: int
    b: int | None = None
    scale: float = 1.0

    def deformation(self, points: np.ndarray | None, n_dof: int, label: str) -> Deformation:
        """The spring's stretch ``u_a - u_b`` (or ``u_a``) with unit stiffness."""
        ends = [self.a] if self.b is None else [self.a, self.b]
        dofs = [index_scalar(end, f"{label}: DOF", ModelError, upper=n_dof) for end in ends]
        if len(dofs) == 2 and dofs[0] == dofs[1]:
            raise ModelError(f"{label} connects DOF {dofs[0]} to itself")
        B = np.array([[1.0]]) if self.b is None else np.array([[1.0, -1.0]])
        return Deformation(np.array(dofs), B, np.ones(1))


@dataclass(frozen=True)
class Bar:
    """A pin-jointed truss bar between nodes ``a`` and ``b`` (1-D, 2-D or 3-D).

    Its unit matrix is ``(1 / L) [[c c^T, -c c^T], [-c c^T, c c^T]]`` with the
    direction cosines ``c`` and length ``L`` taken from the node coordinates:
    ``B = [-c^T, c^T]`` (the elongation), ``k = 1 / L``.
    """

    group: str | None
    a: int
    b: int
    scale: float = 1.0

    def deformation(self, points: np.ndarray | None, n_dof: int, label: str) -> Deformation:
        """The bar's elongation with unit stiffness ``1 / L``."""
        if points is None:
            raise ModelError(f"{label} is a Bar; pass the node coordinates to assemble()")
        n_nodes, dim = points.shape
        stride = n_dof // n_nodes  # DOFs per node: the translations come first
        a, b = (index_scalar(node, f"{label}: node", ModelError, upper=n_nodes) for node in (self.a, self.b))
        delta = points[b] - points[a]
        length = float(np.linalg.norm(delta))
        if length == 0.0:
            raise ModelError(f"{label} has zero length")
        cosines = delta / length
        dofs = [stride * a + c for c in range(dim)] + [stride * b + c for c in range(dim)]
        return Deformation(np.array(dofs), np.concatenate([-cosines, cosines])[None, :], np.array([1.0 / length]))


def assemble(
    elements: Iterable[Element],
    masses: Sequence[float] | np.ndarray,
    nominal: Mapping[str, float],
    *,
    coordinates: np.ndarray | Sequence[Sequence[float]] | None = None,
    constrained: Iterable[int] = (),
    dofs_per_node: int | None = None,
) -> ParameterizedModel:
    """Assemble springs and bars into a parameterized model (Eq. 3).

    Parameters
    ----------
    elements : iterable of Element
        Springs, bars or any object following the :class:`Element` protocol, each
        with its group name (or None for the fixed part).
    masses : (n_dof,) array_like
        Lumped mass of every DOF (a diagonal mass matrix); zero for massless DOFs.
    nominal : mapping of str to float
        The nominal value of every group. Its order is the order of the groups
        in the model.
    coordinates : (n_nodes, dim) array_like, optional
        Node coordinates, needed by bars and frames. DOF ``d * node + c`` is
        component ``c`` of ``node``, with ``d = dofs_per_node``: the translations
        along the axes first, then the rotations, so ``n_dof = d * n_nodes``.
    constrained : iterable of int, optional
        DOFs fixed to ground (supports). They are removed from the model; the
        remaining DOFs keep their order (see :func:`free_dofs`).
    dofs_per_node : int, optional
        DOFs per node ``d``; ``dim`` (translations only) when None. Plane
        frames have 3 (x, y, rotation z), space frames 6 (x, y, z, rotations
        about x, y, z); see :mod:`cvxupdate.frames`.

    Returns
    -------
    ParameterizedModel

    Raises
    ------
    ModelError
        On an element that names an unknown group or DOF, a bar of zero length,
        a bar without coordinates, or a group without elements.
    """
    masses = finite_vector(masses, "masses", ModelError)
    n_dof = masses.shape[0]
    if not isinstance(nominal, Mapping):
        raise ModelError(f"nominal must map each group name to its nominal value, got {type(nominal).__name__}")
    names = list(nominal)
    index = {name: j for j, name in enumerate(names)}
    points = _coordinates(coordinates, n_dof, dofs_per_node)
    parts: list[list[Deformation]] = [[] for _ in range(len(names) + 1)]
    try:
        elements = list(elements)
    except TypeError:
        raise ModelError(f"elements must be a list of Spring, Bar or other elements, got {elements!r}") from None
    for number, element in enumerate(elements):
        if not callable(getattr(element, "deformation", None)) or not hasattr(element, "group"):
            raise ModelError(
                f"element {number} is a {type(element).__name__}; expected Spring, Bar or an "
                "object with group, scale and deformation() (see cvxupdate.elements.Element)"
            )
        if element.group is not None and not isinstance(element.group, str):
            raise ModelError(f"element {number} has group {element.group!r}; a group is a name (str) or None")
        if element.group is not None and element.group not in index:
            raise ModelError(
                f"element {number} ({element!r}) names group {element.group!r}, "
                f"which is not in nominal (groups: {names})"
            )
        slot = len(names) if element.group is None else index[element.group]
        parts[slot].append(_element_deformation(element, number, n_dof, points))
    for name, group_parts in zip(names, parts[:-1], strict=True):
        if not group_parts:
            raise ModelError(f"group {name!r} has no element; give it elements or remove it from nominal")
    blocks = {name: _stack_deformations(group, n_dof) for name, group in zip(names, parts[:-1], strict=True)}
    fixed = _stack_deformations(parts[-1], n_dof) if parts[-1] else None
    return from_deformations(masses, blocks, nominal, fixed=fixed, constrained=constrained)


def from_deformations(
    masses: Sequence[float] | np.ndarray,
    deformations: Mapping[str, tuple[Any, Any]],
    nominal: Mapping[str, float],
    *,
    fixed: tuple[Any, Any] | None = None,
    constrained: Iterable[int] = (),
) -> ParameterizedModel:
    """Build a model from each group's element deformations: ``K_j = B_j^T diag(k_j) B_j`` (Eq. 3).

    The vectorized form of :func:`assemble`, for generators of large models:
    each group is given by one sparse ``B_j`` (one row per element
    deformation, one column per DOF) and the unit stiffnesses ``k_j``; the
    model keeps them (:attr:`ParameterizedModel.deformations`) for the
    element-deformation form of ``L`` in :func:`cvxupdate.build_system`.

    Parameters
    ----------
    masses : (n_dof,) array_like
        Lumped mass of every DOF.
    deformations : mapping of str to (B, k)
        ``B`` sparse ``(n_e, n_dof)``, ``k`` ``(n_e,)``, for every group of ``nominal``.
    nominal : mapping of str to float
        The nominal value of every group, in the model's order.
    fixed : (B, k), optional
        The elements that are not updated.
    constrained : iterable of int, optional
        DOFs fixed to ground; removed as in :func:`assemble`.

    Returns
    -------
    ParameterizedModel

    Raises
    ------
    ModelError
        If a group of ``nominal`` has no deformations, or ``B`` and ``k`` do not match.
    """
    masses = finite_vector(masses, "masses", ModelError)
    n_dof = masses.shape[0]
    if not isinstance(nominal, Mapping):
        raise ModelError(f"nominal must map each group name to its nominal value, got {type(nominal).__name__}")
    names = list(nominal)
    if not isinstance(deformations, Mapping):
        raise ModelError(f"deformations must map each group name to (B, k), got {type(deformations).__name__}")
    missing = [name for name in names if name not in deformations]
    if missing:
        raise ModelError(f"groups {missing} have no deformations")
    keep = free_dofs(n_dof, constrained)
    pairs = [_restricted(deformations[name], keep, n_dof, f"deformations[{name!r}]") for name in names]
    groups = [_gram(B, k) for B, k in pairs]
    for name, group in zip(names, groups, strict=True):
        if group.nnz == 0:
            raise ModelError(f"group {name!r} has no stiffness left after the supports; give it elements")
    n = keep.size
    fixed_matrix = None if fixed is None else _gram(*_restricted(fixed, keep, n_dof, "fixed"))
    return ParameterizedModel(
        mass=sp.diags_array(masses[keep]).tocsr(),
        groups=groups,
        nominal=[nominal[name] for name in names],
        fixed=sp.csr_array((n, n)) if fixed_matrix is None else fixed_matrix.tocsr(),
        names=names,
        deformations=pairs,
    )


def free_dofs(n_dof: int, constrained: Iterable[int] = ()) -> np.ndarray:
    """Return the DOFs that remain after removing ``constrained``, in order.

    ``free_dofs(n, c)[i]`` is the original number of DOF ``i`` of the assembled model.
    """
    try:
        constrained = list(constrained)
    except TypeError:
        raise ModelError(f"constrained must be a list of DOFs (0-based), got {constrained!r}") from None
    n_dof = integer_scalar(n_dof, "n_dof", ModelError, low=0, high=BUILD_DOF_LIMIT)
    removed = index_vector(constrained, "constrained", ModelError, upper=n_dof, unique=False)
    return np.setdiff1d(np.arange(n_dof), removed)


def _coordinates(coordinates: Any, n_dof: int, dofs_per_node: int | None = None) -> np.ndarray | None:
    if coordinates is None:
        if dofs_per_node is not None:
            raise ModelError("dofs_per_node needs the node coordinates")
        return None
    points = real_array(coordinates, "coordinates", ModelError, "must be a real (n_nodes, dim) array")
    if points.ndim == 1:
        points = points[:, None]
    if points.ndim != 2 or points.shape[1] not in (1, 2, 3):
        raise ModelError(f"coordinates must have shape (n_nodes, 1|2|3), got {points.shape}")
    per_node = points.shape[1] if dofs_per_node is None else dofs_per_node
    if isinstance(per_node, bool) or not isinstance(per_node, (int, np.integer)) or per_node < points.shape[1]:
        raise ModelError(f"dofs_per_node must be an integer >= the {points.shape[1]} coordinates, got {per_node!r}")
    if points.shape[0] * per_node != n_dof:
        raise ModelError(
            f"coordinates give {points.shape[0]} nodes x {per_node} DOFs = "
            f"{points.shape[0] * per_node} DOFs, but masses has {n_dof} entries"
        )
    if not np.all(np.isfinite(points)):
        raise ModelError("coordinates contain NaN or inf")
    return points


def _element_deformation(element: Element, number: int, n_dof: int, points: np.ndarray | None) -> Deformation:
    label = f"element {number} ({element!r})"
    try:
        scale = float(element.scale)
    except (TypeError, ValueError):
        raise ModelError(f"{label} has a non-numeric scale") from None
    if not np.isfinite(scale):
        raise ModelError(f"{label} has a non-finite scale")
    dofs, B, k = _checked_deformation(element.deformation(points, n_dof, label), n_dof, label)
    return Deformation(dofs, B, scale * k)


def _checked_deformation(deformation: Any, n_dof: int, label: str) -> Deformation:
    """Check what an element's ``deformation()`` returned: ``(d,)`` DOFs, ``(n_def, d)`` B, ``(n_def,)`` k."""
    try:
        dofs, B, k = deformation
    except (TypeError, ValueError):
        raise ModelError(f"{label}: deformation() must return (dofs, B, k), got {deformation!r}") from None
    dofs = index_vector(dofs, f"{label}: dofs", ModelError, upper=n_dof)
    B = real_array(B, f"{label}: B", ModelError, "must be a real (n_def, d) matrix")
    if B.ndim != 2 or B.shape[1] != dofs.size or not np.all(np.isfinite(B)):
        raise ModelError(f"{label}: B must be a finite (n_def, {dofs.size}) matrix, got shape {B.shape}")
    return Deformation(dofs, B, finite_vector(k, f"{label}: k", ModelError, length=B.shape[0]))


def _stack_deformations(parts: list[Deformation], n_dof: int) -> tuple[sp.csr_array, np.ndarray]:
    """One sparse ``B`` (a row per element deformation) and its ``k`` from per-element parts."""
    rows, cols, values, stiffnesses = [], [], [], []
    offset = 0
    for dofs, B, k in parts:
        n_def = B.shape[0]
        rows.append(np.repeat(np.arange(offset, offset + n_def), dofs.size))
        cols.append(np.tile(dofs, n_def))
        values.append(B.ravel())
        stiffnesses.append(k)
        offset += n_def
    B = sp.coo_array(
        (np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))), shape=(offset, n_dof)
    ).tocsr()
    return B, np.concatenate(stiffnesses)


def _restricted(pair: tuple[Any, Any], keep: np.ndarray, n_dof: int, label: str) -> tuple[sp.csr_array, np.ndarray]:
    """``(B, k)`` with the constrained DOFs' columns removed (their displacement is zero)."""
    try:
        B, k = pair
    except (TypeError, ValueError):
        raise ModelError(f"{label} must be a pair (B, k)") from None
    B = real_matrix(B, f"{label} B", ModelError).tocsc()
    k = finite_vector(k, f"{label} k", ModelError, length=B.shape[0])
    if B.shape[1] != n_dof:
        raise ModelError(f"{label}: B has {B.shape[1]} columns for {n_dof} DOFs")
    return sp.csr_array(B[:, keep]), k


def _gram(B: sp.csr_array, k: np.ndarray) -> sp.coo_array:
    """``B^T diag(k) B`` as a canonical COO array, element by element (no length-n work arrays)."""
    n = B.shape[1]
    lengths = np.diff(B.indptr)
    rows, cols, values = [], [], []
    for width in np.unique(lengths[lengths > 0]):
        chosen = np.flatnonzero(lengths == width)
        slots = B.indptr[chosen][:, None] + np.arange(width)
        dofs, entries = B.indices[slots], B.data[slots]
        rows.append(np.repeat(dofs, width, axis=1).ravel())
        cols.append(np.tile(dofs, (1, width)).ravel())
        values.append((k[chosen, None, None] * entries[:, :, None] * entries[:, None, :]).ravel())
    if not rows:
        return sp.coo_array((n, n))
    gram = sp.coo_array((np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
    gram.sum_duplicates()
    gram.eliminate_zeros()
    return gram
