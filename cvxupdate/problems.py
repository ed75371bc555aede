"""The paper's two problems, ready to use.

- :func:`kabe_8dof`: Problem 1, Kabe's 8-DOF spring-mass system (Fig. 2, Tables 1-9).
- :func:`kabe_tam`: Problem 2, the same connectivity with other masses and
  springs, measured at five DOFs through a Guyan test-analysis model (Tables 10-11).
- :func:`space_truss`, :func:`plate_lattice`: generators of large truss models
  (10^4-10^6 DOF) with element data, for the sparse path and its benchmark.

The masses of Problem 1 are not printed in the paper; they follow from its
Table 4 (``K phi = omega^2 M phi`` holds row by row to the printed digits).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from ._defaults import BUILD_DOF_LIMIT
from ._linalg._checks import flag, integer_scalar, readonly, real_scalar
from ._linalg._scaling import column_norms
from .errors import ModelError
from .modal._modal_data import ModalData
from .modal._normal_modes import normal_modes
from .model._parameterized import ParameterizedModel
from .model.elements import Spring, assemble, from_deformations

__all__ = ["PaperProblem", "kabe_8dof", "kabe_springs", "kabe_tam", "plate_lattice", "space_truss"]

GROUP_NAMES = ("k1", "k2", "k3", "k4", "k5", "k6")

#: Problem 1 (Table 2): exact and analytical spring constants.
KABE_EXACT = (1000.0, 10.0, 900.0, 100.0, 1.5, 2.0)
KABE_ANALYTICAL = (1500.0, 10.0, 450.0, 200.0, 2.0, 4.0)
KABE_MASSES = (0.001, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.002)

#: Table 4, modes 1 and 2 at DOFs 1-8, one column per mode.
SIMULATED_SHAPES = np.array(
    [
        [0.029, 0.015, 0.374, 0.595, 0.604, 0.356, 0.117, 0.551],
        [2.753, 0.909, 0.098, -0.080, 0.027, -0.127, -0.365, -0.539],
    ]
).T
ORTHOGONALIZED_SHAPES = np.array(
    [
        [0.112, 0.042, 0.356, 0.609, 0.600, 0.365, 0.076, 0.522],
        [2.774, 0.917, 0.138, -0.078, 0.050, -0.123, -0.330, -0.498],
    ]
).T

#: Problem 2 (Table 10): exact and analytical spring constants, masses, test DOFs.
TAM_EXACT = (50.0, 40.0, 60.0, 20.0, 30.0, 10.0)
TAM_ANALYTICAL = (40.0, 50.0, 40.0, 20.0, 45.0, 15.0)
TAM_MASSES = (0.05, 1.0, 0.05, 0.05, 1.0, 1.0, 1.0, 0.5)
TAM_TEST_DOFS = (1, 4, 5, 6, 7)  # the paper's DOFs 2, 5, 6, 7, 8


class PaperProblem(NamedTuple):
    """One of the paper's problems.

    Attributes
    ----------
    model : ParameterizedModel
        The analytical (corrupted) model; ``model.nominal`` is ``theta0``.
    exact_theta : numpy.ndarray
        The exact spring constants.
    exact_model : ParameterizedModel
        The same structure with the exact constants.
    simulated : ModalData or None
        Kabe's simulated modes 1-2 (Table 4) with the exact eigenvalues (Problem 1).
    orthogonalized : ModalData or None
        Kabe's orthogonalized modes 1-2 (Table 4) with the exact eigenvalues (Problem 1).
    test_dofs : numpy.ndarray or None
        The measured DOFs, 0-based; None when every DOF is measured.
    """

    model: ParameterizedModel
    exact_theta: np.ndarray
    exact_model: ParameterizedModel
    simulated: ModalData | None
    orthogonalized: ModalData | None
    test_dofs: np.ndarray | None

    def exact_modes(self, n_modes: int | None = None) -> ModalData:
        """The exact model's mass-normalized modes, at the test DOFs when there are any."""
        modes = normal_modes(self.exact_model, n_modes=n_modes)
        return modes if self.test_dofs is None else modes.at_dofs(self.test_dofs)


def kabe_springs() -> list[Spring]:
    """The springs of Fig. 2 (0-based DOFs), grouped as in Table 3."""
    layout: dict[str, list[tuple[int, ...]]] = {
        "k1": [(1,), (2,), (5,), (6,)],
        "k2": [(1, 2), (5, 6)],
        "k3": [(3,), (4,)],
        "k4": [(2, 4), (3, 4), (3, 5)],
        "k5": [(0, 1), (6, 7)],
        "k6": [(5, 7)],
    }
    return [Spring(group, *dofs) for group, pairs in layout.items() for dofs in pairs]


def _spring_model(masses, values) -> ParameterizedModel:
    return assemble(kabe_springs(), masses, dict(zip(GROUP_NAMES, values, strict=True)))


def kabe_8dof() -> PaperProblem:
    """Problem 1: Kabe's 8-DOF spring-mass system (Fig. 2, Tables 1-9).

    Every DOF is measured. The "measured" data of Tables 7-9 are Kabe's
    simulated and orthogonalized shapes of Table 4, each paired with the exact
    model's eigenvalues; the exact modes of Tables 1, 2 and 6 come from
    :meth:`PaperProblem.exact_modes`.

    Returns
    -------
    PaperProblem
    """
    model = _spring_model(KABE_MASSES, KABE_ANALYTICAL)
    exact_model = model.with_nominal(KABE_EXACT)
    eigenvalues = normal_modes(exact_model, n_modes=2).eigenvalues
    return PaperProblem(
        model=model,
        exact_theta=readonly(np.array(KABE_EXACT)),
        exact_model=exact_model,
        simulated=ModalData(SIMULATED_SHAPES, eigenvalues),
        orthogonalized=ModalData(ORTHOGONALIZED_SHAPES, eigenvalues),
        test_dofs=None,
    )


def kabe_tam() -> PaperProblem:
    """Problem 2: the test-analysis model example (Tables 10-11).

    Kabe's connectivity with masses ``(0.05, 1, 0.05, 0.05, 1, 1, 1, 0.5)``,
    exact springs ``(50, 40, 60, 20, 30, 10)`` and analytical springs
    ``(40, 50, 40, 20, 45, 15)``, measured at the paper's DOFs 2, 5, 6, 7, 8.
    The measured data are the exact modes at those DOFs
    (:meth:`PaperProblem.exact_modes`); the Guyan reduction is built from the
    analytical stiffness.

    Returns
    -------
    PaperProblem
    """
    model = _spring_model(TAM_MASSES, TAM_ANALYTICAL)
    return PaperProblem(
        model=model,
        exact_theta=readonly(np.array(TAM_EXACT)),
        exact_model=model.with_nominal(TAM_EXACT),
        simulated=None,
        orthogonalized=None,
        test_dofs=readonly(np.array(TAM_TEST_DOFS)),
    )


# ---- generators of large models (issue 6) --------------------------------------------------


def space_truss(
    bays: int,
    cells: int = 1,
    groups: int = 3,
    *,
    booms: int = 1,
    bay_length: float = 1.0,
    tied: bool = False,
) -> ParameterizedModel:
    """Cantilevered space-truss booms of square bays, the paper's motivating structure.

    Each boom runs along x for ``bays`` bays; its cross-section is ``cells x
    cells`` square cells (``cells = 1``: the classic four-longeron boom). Every
    bay has longerons (along x), battens (in the cross-section planes) and
    diagonals (one on every face of every cubic cell and in every
    cross-section cell), so every cell is a triangulated, rigid box. The nodes
    of each boom's first cross-section are fixed.

    A single slender boom is ill conditioned (its lowest eigenvalue relative
    to the largest falls like ``bays**-4``; at 10^5 bays it is below round-off).
    For large models use ``booms`` side-by-side booms of moderate length (boom
    ``b`` has bays ``1 + 0.2 b / booms`` times ``bay_length`` long, so that no
    two booms share a frequency) or a stockier section. Separate booms have
    local low modes: each of the lowest modes moves one or two booms, so the
    modes strain few members and many groups cannot be identified from them.
    With ``tied=True`` the booms have equal bays and their tips are joined by
    braced strips (straight bars as battens, diagonals across the gap), so that
    the lowest modes are global (the tip strip bends across the booms and every
    boom moves) while the factor stays that of separate booms plus a thin tip
    strip. Nodal masses are half
    the length of the bars meeting there (unit mass per length); every bar has
    ``EA = 1`` times its group value.

    Parameters
    ----------
    bays : int
        Number of bays along each boom (>= 1).
    cells : int, default 1
        Cells across each side of the square cross-section (>= 1).
    groups : int, default 3
        Number of groups ``p`` (>= 3): the three member types (longeron,
        batten, diagonal), each split into bands along the booms so that
        ``p`` groups result (type t gets ``p // 3`` bands, one more if ``t < p % 3``;
        a band holds an equal share of its type's members, by position along x).
    booms : int, default 1
        Number of booms, side by side along y (>= 1).
    bay_length : float, default 1.0
        Bay length of the first boom, in cross-section cell widths.
    tied : bool, default False
        Join the tips of neighbouring booms: at the tip, each node on a boom's
        +y side gets a batten to the facing node of the next boom and diagonals
        to that node's neighbours, across the gap and one bay back.

    Returns
    -------
    ParameterizedModel
        With ``3 * booms * (cells + 1)**2 * bays`` DOFs, element data
        (``deformations``), group names like ``"longeron0"``, and nominal values 1.
    """
    bays, cells, booms = (
        _positive_int(value, name) for value, name in ((bays, "bays"), (cells, "cells"), (booms, "booms"))
    )
    bay_length = real_scalar(bay_length, "bay_length", ModelError, low=0.0, low_open=True, expected="a positive number")
    tied = flag(tied, "tied", ModelError)
    _check_size(3 * booms * (bays + 1) * (cells + 1) ** 2, f"space_truss({bays}, {cells}, booms={booms})")
    side = cells + 1
    per_boom = (bays + 1) * side * side
    x, y, z = np.meshgrid(np.arange(bays + 1.0), np.arange(side), np.arange(side), indexing="ij")
    parts, fixed_nodes = [], []
    bars: dict[str, list[np.ndarray]] = {"longeron": [], "batten": [], "diagonal": []}
    for b in range(booms):
        stretch = bay_length * (1.0 if tied else 1.0 + 0.2 * b / booms)
        parts.append(np.column_stack([stretch * x.ravel(), y.ravel() + b * (side + 1.0), z.ravel()]))
        node = b * per_boom + np.arange(per_boom).reshape(bays + 1, side, side)
        fixed_nodes.append(node[0].ravel())
        for kind, a, c in (
            ("longeron", node[:-1], node[1:]),
            ("batten", node[:, :-1, :], node[:, 1:, :]),
            ("batten", node[:, :, :-1], node[:, :, 1:]),
            ("diagonal", node[:-1, :-1, :], node[1:, 1:, :]),  # xy faces
            ("diagonal", node[:-1, :, :-1], node[1:, :, 1:]),  # xz faces
            ("diagonal", node[:, :-1, :-1], node[:, 1:, 1:]),  # cross-section cells
        ):
            bars[kind].append(np.column_stack([a.ravel(), c.ravel()]))
        if tied and b > 0:
            # The tips of neighbouring booms, joined by a braced strip across the gap between them.
            left, right = node - per_boom, node  # boom b - 1 and boom b
            near, far = left[:, -1, :], right[:, 0, :]  # their facing sides, (bays + 1, side)
            bars["batten"].append(np.column_stack([near[-1], far[-1]]))
            crossing = ((near[-1, :-1], far[-1, 1:]), (near[-1, 1:], far[-1, :-1]))
            for a, c in (*crossing, (near[-1], far[-2]), (near[-2], far[-1])):
                bars["diagonal"].append(np.column_stack([a, c]))
    coordinates = np.vstack(parts)
    ends = {kind: np.vstack(pieces) for kind, pieces in bars.items()}
    return _bar_model(coordinates, ends, groups, np.concatenate(fixed_nodes))


def plate_lattice(nx: int, ny: int | None = None, groups: int = 3) -> ParameterizedModel:
    """A plane, plate-like truss lattice of ``nx x ny`` square cells, fixed along its left edge.

    Horizontal and vertical bars on a unit grid and both diagonals of every
    cell (cross-bracing); two in-plane DOFs per node. Its sparse factor fills
    more than a beam's (the separators grow like ``sqrt(n)``). Nodal masses are
    half the length of the bars meeting there; ``EA = 1`` times the group value.

    Parameters
    ----------
    nx, ny : int
        Cells along x and y (``ny = nx`` when None).
    groups : int, default 3
        Number of groups ``p`` (>= 3): the three member types (horizontal,
        vertical, diagonal), each split into bands along x as in :func:`space_truss`.

    Returns
    -------
    ParameterizedModel
        With ``2 * nx * (ny + 1)`` DOFs and element data.
    """
    ny = nx if ny is None else ny
    nx, ny = _positive_int(nx, "nx"), _positive_int(ny, "ny")
    _check_size(2 * (nx + 1) * (ny + 1), f"plate_lattice({nx}, {ny})")
    x, y = np.meshgrid(np.arange(nx + 1.0), np.arange(ny + 1.0), indexing="ij")
    coordinates = np.column_stack([x.ravel(), y.ravel()])
    node = np.arange(coordinates.shape[0]).reshape(nx + 1, ny + 1)
    bars = {
        "horizontal": np.column_stack([node[:-1].ravel(), node[1:].ravel()]),
        "vertical": np.column_stack([node[:, :-1].ravel(), node[:, 1:].ravel()]),
        "diagonal": np.vstack(
            [
                np.column_stack([node[:-1, :-1].ravel(), node[1:, 1:].ravel()]),
                np.column_stack([node[1:, :-1].ravel(), node[:-1, 1:].ravel()]),
            ]
        ),
    }
    return _bar_model(coordinates, bars, groups, node[0])


def _positive_int(value: object, name: str) -> int:
    return integer_scalar(value, name, ModelError, low=1, expected="a positive integer")


def _check_size(n_dof: int, call: str) -> None:
    if n_dof > BUILD_DOF_LIMIT:
        raise ModelError(f"{call} would have {n_dof} DOFs, more than the generators build ({BUILD_DOF_LIMIT})")


def _bar_model(
    coordinates: np.ndarray, bars: dict[str, np.ndarray], groups: int, fixed_nodes: np.ndarray
) -> ParameterizedModel:
    """Bars of unit EA grouped by (type, band along x), vectorized; the fixed nodes removed."""
    types = list(bars)
    hint = f"one per member type {types}"
    groups = integer_scalar(
        groups, "groups", ModelError, low=len(types), expected=f"an integer >= {len(types)} ({hint})"
    )
    n_nodes, dim = coordinates.shape
    n_dof = dim * n_nodes
    deformations, masses = {}, np.zeros(n_dof)
    fixed = np.zeros(n_nodes, dtype=bool)
    fixed[np.asarray(fixed_nodes)] = True
    for t, kind in enumerate(types):
        ends = bars[kind]
        ends = ends[~(fixed[ends[:, 0]] & fixed[ends[:, 1]])]  # members between supports strain nothing
        delta = coordinates[ends[:, 1]] - coordinates[ends[:, 0]]
        length = column_norms(delta.T)  # scaled first: a bay_length of 1e300 does not overflow
        cosines = delta / length[:, None]
        midpoint = (coordinates[ends[:, 0], 0] + coordinates[ends[:, 1], 0]) / 2
        bands = groups // len(types) + (1 if t < groups % len(types) else 0)
        if bands > ends.shape[0]:
            raise ModelError(
                f"groups={groups} splits the {ends.shape[0]} {kind} members into {bands} bands; "
                "ask for fewer groups or a larger model"
            )
        # Bands of (nearly) equal member counts, in the order of the members' positions along x.
        band = np.empty(ends.shape[0], dtype=int)
        band[np.argsort(midpoint, kind="stable")] = np.arange(ends.shape[0]) * bands // ends.shape[0]
        dofs = np.hstack([dim * ends[:, [0]] + np.arange(dim), dim * ends[:, [1]] + np.arange(dim)])
        for c in range(dim):
            np.add.at(masses, dofs[:, c], length / 2)
            np.add.at(masses, dofs[:, dim + c], length / 2)
        for b in range(bands):
            chosen = np.flatnonzero(band == b)
            rows = np.repeat(np.arange(chosen.size), 2 * dim)
            values = np.hstack([-cosines[chosen], cosines[chosen]]).ravel()
            B = sp.csr_array((values, (rows, dofs[chosen].ravel())), shape=(chosen.size, n_dof))
            deformations[f"{kind}{b}"] = (B, 1.0 / length[chosen])
    constrained = (dim * np.asarray(fixed_nodes)[:, None] + np.arange(dim)).ravel()
    nominal = dict.fromkeys(deformations, 1.0)
    return from_deformations(masses, deformations, nominal, constrained=constrained)
