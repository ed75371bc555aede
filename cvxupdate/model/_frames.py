"""Euler-Bernoulli frame elements, plane and space, for :func:`cvxupdate.elements.assemble`.

A frame element joins two nodes rigidly: it stretches, bends and (in space)
twists. Its group value is Young's modulus ``E`` (times ``scale``); the section
properties are given per element. The unit stiffness is written in the
element's natural deformations, ``B^T diag(k) B`` (the :class:`~cvxupdate.elements.Element`
protocol), which reproduces the standard cubic-Hermite beam matrices exactly:

- elongation ``e = c . (u_b - u_a)``, ``k = A / L``;
- the end rotations relative to the chord, ``alpha = theta_a - psi`` and
  ``beta = theta_b - psi`` with ``psi = (w_b - w_a) / L``, whose bending energy
  ``(EI / L) (2 alpha^2 + 2 alpha beta + 2 beta^2)`` is diagonal in
  ``alpha + beta`` (``k = 3 I / L``) and ``alpha - beta`` (``k = I / L``);
- twist ``t = x . (r_b - r_a)``, ``k = J / (2 (1 + nu) L)`` (``G = E / (2 (1 + nu))``).

DOF numbering: pass ``dofs_per_node=3`` (plane: x, y, rotation z) or
``dofs_per_node=6`` (space: x, y, z, rotations about x, y, z) to ``assemble``;
DOF ``d * node + c``. Bars in the same model use the translations.
``cvxupdate.io.DofLabels.grid(n_nodes, (1, 2, 6))`` and ``(1, 2, 3, 4, 5, 6)``
give the matching labels.

Reference: Przemieniecki, *Theory of Matrix Structural Analysis* (1968), Ch. 5
(the beam element matrices that these deformations reproduce).

Examples
--------
A cantilever of two plane frame elements: the tip deflection under a unit load
is ``L^3 / (3 E I)``.

>>> import numpy as np
>>> from cvxupdate.elements import assemble
>>> from cvxupdate.model import Frame2D
>>> model = assemble(
...     [Frame2D("E", 0, 1, area=1e-2, inertia=1e-4), Frame2D("E", 1, 2, area=1e-2, inertia=1e-4)],
...     masses=np.ones(9), nominal={"E": 2e11},
...     coordinates=[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], dofs_per_node=3, constrained=[0, 1, 2],
... )
>>> load = np.zeros(6); load[4] = 1.0                        # node 2, y
>>> tip = np.linalg.solve(model.stiffness().toarray(), load)[4]
>>> bool(np.isclose(tip, 2.0**3 / (3 * 2e11 * 1e-4)))
True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._defaults import PARALLEL_UP_RTOL, VERTICAL_AXIS_COSINE
from .._linalg._checks import index_scalar
from ..errors import ModelError
from .elements import Deformation

__all__ = ["Frame2D", "Frame3D"]


def _geometry(points: np.ndarray | None, n_dof: int, a: int, b: int, dim: int, per_node: int, label: str):
    kind = "Frame2D" if dim == 2 else "Frame3D"
    if points is None:
        raise ModelError(f"{label} is a {kind}; pass the node coordinates to assemble()")
    n_nodes = points.shape[0]
    if points.shape[1] != dim or n_dof != per_node * n_nodes:
        raise ModelError(
            f"{label} is a {kind}: it needs {dim}-D coordinates and assemble(..., dofs_per_node={per_node}); "
            f"got {points.shape[1]}-D coordinates and {n_dof // max(n_nodes, 1)} DOFs per node"
        )
    a, b = (index_scalar(node, f"{label}: node", ModelError, upper=n_nodes) for node in (a, b))
    delta = points[b] - points[a]
    length = float(np.linalg.norm(delta))
    if length == 0.0:
        raise ModelError(f"{label} has zero length")
    return a, b, delta / length, length


def _positive(value: Any, name: str, label: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = float("nan")
    if not number > 0 or not np.isfinite(number):
        raise ModelError(f"{label}: {name} must be a positive number, got {value!r}")
    return number


def _bending(w_row: np.ndarray, rotation_a: np.ndarray, rotation_b: np.ndarray, length: float, inertia: float):
    """Rows ``alpha + beta`` and ``alpha - beta`` and their unit stiffnesses, from the transverse row ``w_b - w_a``."""
    psi = w_row / length
    alpha = rotation_a - psi
    beta = rotation_b - psi
    return np.vstack([alpha + beta, alpha - beta]), np.array([3.0 * inertia / length, inertia / length])


@dataclass(frozen=True)
class Frame2D:
    """A plane Euler-Bernoulli frame element between nodes ``a`` and ``b`` (3 DOFs per node: x, y, rz).

    Parameters
    ----------
    group : str or None
        Its group (its value is ``E``); None for the fixed part.
    a, b : int
        The end nodes.
    area, inertia : float
        Section area ``A`` and second moment of area ``I``.
    scale : float, default 1
        Multiplies the element's stiffness (e.g. a known E when the group value is a factor).
    """

    group: str | None
    a: int
    b: int
    area: float
    inertia: float
    scale: float = 1.0

    def deformation(self, points: np.ndarray | None, n_dof: int, label: str) -> Deformation:
        """Elongation and the two bending deformations, with unit stiffnesses ``A/L, 3I/L, I/L``."""
        a, b, c, length = _geometry(points, n_dof, self.a, self.b, 2, 3, label)
        area, inertia = _positive(self.area, "area", label), _positive(self.inertia, "inertia", label)
        normal = np.array([-c[1], c[0]])
        zero = np.zeros(1)
        axial = np.concatenate([-c, zero, c, zero])
        transverse = np.concatenate([-normal, zero, normal, zero])
        rot_a, rot_b = np.eye(6)[2], np.eye(6)[5]
        bend, k_bend = _bending(transverse, rot_a, rot_b, length, inertia)
        dofs = np.array([3 * a, 3 * a + 1, 3 * a + 2, 3 * b, 3 * b + 1, 3 * b + 2])
        return Deformation(dofs, np.vstack([axial, bend]), np.concatenate([[area / length], k_bend]))


@dataclass(frozen=True)
class Frame3D:
    """A space Euler-Bernoulli frame element between nodes ``a`` and ``b`` (6 DOFs per node).

    Parameters
    ----------
    group : str or None
        Its group (its value is ``E``); None for the fixed part.
    a, b : int
        The end nodes.
    area : float
        Section area ``A``.
    iy, iz : float
        Second moments of area about the local y and z axes.
    torsion : float
        Torsion constant ``J``.
    poisson : float, default 0.3
        Poisson's ratio: ``G = E / (2 (1 + poisson))``.
    up : (3,) array_like, optional
        A vector in the local x-z plane that fixes the section's orientation:
        local y is along ``up x x``. Global z, or global y for an element along z, when omitted.
    scale : float, default 1
    """

    group: str | None
    a: int
    b: int
    area: float
    iy: float
    iz: float
    torsion: float
    poisson: float = 0.3
    up: tuple[float, float, float] | None = None
    scale: float = 1.0

    def axes(self, points: np.ndarray | None, n_dof: int, label: str = "Frame3D") -> tuple[np.ndarray, float]:
        """The local axes (rows x, y, z) and the length."""
        _, _, x, length = _geometry(points, n_dof, self.a, self.b, 3, 6, label)
        if self.up is None:
            up = np.array([0.0, 1.0, 0.0]) if abs(x[2]) > VERTICAL_AXIS_COSINE else np.array([0.0, 0.0, 1.0])
        else:
            up = np.asarray(self.up, dtype=float).reshape(3)
        y = np.cross(up, x)
        if not np.linalg.norm(y) > PARALLEL_UP_RTOL * max(float(np.linalg.norm(up)), 1e-300):
            raise ModelError(f"{label}: up {self.up!r} is parallel to the element; give a vector across it")
        y = y / np.linalg.norm(y)
        return np.vstack([x, y, np.cross(x, y)]), length

    def deformation(self, points: np.ndarray | None, n_dof: int, label: str) -> Deformation:
        """Elongation, twist and two bending deformations per plane."""
        axes, length = self.axes(points, n_dof, label)
        a, b, _, _ = _geometry(points, n_dof, self.a, self.b, 3, 6, label)
        area = _positive(self.area, "area", label)
        iy, iz = _positive(self.iy, "iy", label), _positive(self.iz, "iz", label)
        torsion = _positive(self.torsion, "torsion", label)
        nu = float(self.poisson)
        if not -1.0 < nu < 0.5:
            raise ModelError(f"{label}: poisson must be in (-1, 0.5), got {self.poisson!r}")
        x, y, z = axes
        zero = np.zeros(3)

        def translation(direction):  # direction . (u_b - u_a)
            return np.concatenate([-direction, zero, direction, zero])

        def rotation(direction, end):  # direction . r_end
            return (
                np.concatenate([zero, direction, zero, zero])
                if end == "a"
                else np.concatenate([zero, zero, zero, direction])
            )

        twist = rotation(x, "b") - rotation(x, "a")
        bend_xy, k_xy = _bending(translation(y), rotation(z, "a"), rotation(z, "b"), length, iz)
        # In the x-z plane dw/dx = -theta_y: the chord rotation of w is -psi about y.
        bend_xz, k_xz = _bending(-translation(z), rotation(y, "a"), rotation(y, "b"), length, iy)
        B = np.vstack([translation(x), twist, bend_xy, bend_xz])
        k = np.concatenate([[area / length, torsion / (2.0 * (1.0 + nu) * length)], k_xy, k_xz])
        dofs = np.concatenate([6 * a + np.arange(6), 6 * b + np.arange(6)])
        return Deformation(dofs, B, k)
