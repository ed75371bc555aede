"""A scikit-fem adapter: one group per subdomain (``pip install cvxupdate[fem]``).

scikit-fem assembles a bilinear form over any subset of the mesh's elements,
so the submatrix of a subdomain is the unit stiffness form assembled over its
elements alone, and ``K(theta) = K_fixed + sum_j theta_j K_j`` (Eq. 3) holds
with ``theta_j`` the subdomain's material parameter (e.g. Young's modulus when
the form is written for ``E = 1``).

Examples
--------
A 1-D bar of two materials, fixed at the left end:

>>> import numpy as np, skfem
>>> from skfem.helpers import dot, grad
>>> from cvxupdate.fem import from_skfem
>>> mesh = skfem.MeshLine(np.linspace(0.0, 1.0, 11))
>>> basis = skfem.Basis(mesh, skfem.ElementLineP1())
>>> unit = skfem.BilinearForm(lambda u, v, w: dot(grad(u), grad(v)))
>>> mass = skfem.BilinearForm(lambda u, v, w: 7800.0 * u * v)
>>> left = np.flatnonzero(mesh.p[0, mesh.t].mean(axis=0) < 0.5)
>>> model = from_skfem(basis, unit, mass, {"left": left, "right": np.setdiff1d(np.arange(10), left)},
...                    {"left": 2e11, "right": 7e10}, constrained=[0])
>>> model.n_dof, model.names
(10, ('left', 'right'))
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import ModelError
from ._parameterized import ParameterizedModel
from .elements import free_dofs

__all__ = ["from_skfem", "subdomain_elements"]


def _skfem():
    try:
        import skfem
    except ImportError:
        raise ModelError("the scikit-fem adapter needs scikit-fem; pip install 'cvxupdate[fem]'") from None
    return skfem


def subdomain_elements(basis: Any, subdomain: Any, name: str) -> np.ndarray:
    """The element indices of a subdomain: an index array, a boolean mask, or a ``mesh.subdomains`` name.

    Raises
    ------
    ModelError
        If the name is not a subdomain of the mesh, or the indices are out of range or empty.
    """
    n_elements = basis.mesh.nelements
    if isinstance(subdomain, str):
        named = getattr(basis.mesh, "subdomains", None) or {}
        if subdomain not in named:
            raise ModelError(f"group {name!r}: the mesh has no subdomain {subdomain!r} (it has {sorted(named)})")
        subdomain = named[subdomain]
    array = np.asarray(subdomain)
    if array.dtype == bool:
        if array.shape != (n_elements,):
            raise ModelError(f"group {name!r}: a boolean mask needs {n_elements} entries, got {array.shape}")
        array = np.flatnonzero(array)
    if array.ndim != 1 or array.size == 0 or array.dtype.kind not in "iu":
        raise ModelError(
            f"group {name!r}: give a non-empty list of element indices, a boolean mask or a subdomain name"
        )
    if array.min() < 0 or array.max() >= n_elements:
        raise ModelError(f"group {name!r}: element indices must be in 0..{n_elements - 1}")
    return np.unique(array)


def _restricted(basis: Any, elements: np.ndarray) -> Any:
    """The same basis on some elements only (what ``CellBasis.with_elements`` does in recent scikit-fem)."""
    return type(basis)(basis.mesh, basis.elem, mapping=basis.mapping, quadrature=basis.quadrature, elements=elements)


def from_skfem(
    basis: Any,
    stiffness: Any,
    mass: Any,
    subdomains: Mapping[str, Any],
    nominal: Mapping[str, float],
    *,
    others: float | None = None,
    constrained: Sequence[int] | np.ndarray = (),
) -> ParameterizedModel:
    """Build a :class:`~cvxupdate.ParameterizedModel` from scikit-fem forms, one group per subdomain.

    Parameters
    ----------
    basis : skfem.CellBasis
        The basis on the whole mesh.
    stiffness : skfem.BilinearForm
        The stiffness form for a unit material parameter (``E = 1``).
    mass : skfem.BilinearForm
        The mass form (density included), assembled on the whole mesh.
    subdomains : mapping of str to element indices, boolean mask or subdomain name
        The elements of every group. Subdomains must not overlap.
    nominal : mapping of str to float
        The nominal material parameter of every group (the keys of ``subdomains``).
    others : float, optional
        The material parameter of the elements in no subdomain: they form the
        fixed, non-updated stiffness. None requires every element to be in a group.
    constrained : sequence of int, optional
        DOFs held at zero (e.g. ``basis.get_dofs("left").all()``); they are removed,
        the others keep their order (``cvxupdate.elements.free_dofs(basis.N, constrained)``).

    Returns
    -------
    ParameterizedModel

    Raises
    ------
    ModelError
        On unknown or overlapping subdomains, a group without a nominal value,
        elements left in no group without ``others``, or as ParameterizedModel.
    """
    skfem = _skfem()
    if not isinstance(subdomains, Mapping) or not subdomains:
        raise ModelError("subdomains must map every group name to its elements")
    if not isinstance(nominal, Mapping) or set(nominal) != set(subdomains):
        missing = sorted(set(subdomains) ^ set(nominal if isinstance(nominal, Mapping) else {}))
        raise ModelError(f"nominal must give a value for every subdomain and no other; mismatched: {missing}")
    owner = np.full(basis.mesh.nelements, -1)
    names = list(subdomains)
    groups = []
    for j, name in enumerate(names):
        elements = subdomain_elements(basis, subdomains[name], name)
        overlap = elements[owner[elements] >= 0]
        if overlap.size:
            raise ModelError(
                f"group {name!r} shares elements {overlap[:5].tolist()} with group {names[owner[overlap[0]]]!r}"
            )
        owner[elements] = j
        groups.append(skfem.asm(stiffness, _restricted(basis, elements)))
    rest = np.flatnonzero(owner < 0)
    fixed = None
    if rest.size:
        if others is None:
            raise ModelError(
                f"{rest.size} elements (first {rest[:5].tolist()}) are in no subdomain; "
                "add them to a group or give others= (their fixed material value)"
            )
        fixed = float(others) * skfem.asm(stiffness, _restricted(basis, rest))
    keep = free_dofs(basis.N, constrained)

    def restrict(matrix):
        return matrix.tocsr()[keep][:, keep]

    return ParameterizedModel(
        mass=restrict(skfem.asm(mass, basis)),
        groups=[restrict(g) for g in groups],
        nominal=[nominal[name] for name in names],
        fixed=None if fixed is None else restrict(fixed),
        names=names,
    )
