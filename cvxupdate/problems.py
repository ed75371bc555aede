"""The paper's two problems, ready to use.

- :func:`kabe_8dof`: Problem 1, Kabe's 8-DOF spring-mass system (Fig. 2, Tables 1-9).
- :func:`kabe_tam`: Problem 2, the same connectivity with other masses and
  springs, measured at five DOFs through a Guyan test-analysis model (Tables 10-11).

The masses of Problem 1 are not printed in the paper; they follow from its
Table 4 (``K phi = omega^2 M phi`` holds row by row to the printed digits).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ._checks import readonly
from .elements import Spring, assemble
from .modal import ModalData, normal_modes
from .model import ParameterizedModel

__all__ = ["PaperProblem", "kabe_8dof", "kabe_springs", "kabe_tam"]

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
    layout = {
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
