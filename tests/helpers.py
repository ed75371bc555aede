"""Helpers the test modules share: paths, reference structures, comparisons with printed values."""

from pathlib import Path

import numpy as np

import cvxupdate as cu
from cvxupdate.elements import Spring, assemble
from tests.paper_values import half_unit

#: The repository's root, and its example scripts.
ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"

#: Every scipy.sparse format, for tests that feed each one.
SPARSE_FORMATS = ("csr", "csc", "coo", "lil", "dok", "bsr", "dia")


EXACT_SHEAR = (120.0, 90.0, 110.0, 80.0, 95.0, 70.0)
MEASURED_FLOORS = [1, 3, 5]  # floors 2, 4, 6: each unmeasured floor sits between two springs in series


def shear_building(floors=6):
    """A shear-building chain: floor i is joined to floor i-1 (or the ground) by its own storey spring k_i."""
    springs = [Spring("k1", 0)] + [Spring(f"k{i + 1}", i - 1, i) for i in range(1, floors)]
    masses = [1.0, 1.2, 0.9, 1.1, 1.0, 0.8][:floors]
    return assemble(springs, masses=masses, nominal={f"k{i + 1}": 100.0 for i in range(floors)})


def shear_data(n_modes):
    model = shear_building()
    return cu.normal_modes(model.with_nominal(EXACT_SHEAR), n_modes=n_modes).at_dofs(MEASURED_FLOORS)


def coefficients(stiffness, locations):
    """Stiffness coefficients at 1-based (i, j) locations."""
    dense = stiffness.toarray()
    return np.array([dense[i - 1, j - 1] for i, j in locations])


def assert_printed(computed, printed, label=""):
    """Assert each computed value rounds to its printed value (half a unit in the last digit)."""
    assert len(computed) == len(printed)
    for k, (value, text) in enumerate(zip(computed, printed, strict=True)):
        tolerance = half_unit(text)
        assert abs(value - float(text)) <= tolerance, (
            f"{label}[{k}]: computed {value:.6g}, printed {text} (tolerance {tolerance:.2g})"
        )


def assert_jacobian_by_central_differences(residual, jacobian, theta, rtol=1e-6):
    """Each column of ``jacobian`` at ``theta`` against central differences of ``residual`` (steps 1e-6 theta_j)."""
    for j in range(theta.size):
        step = 1e-6 * theta[j]
        plus, minus = theta.copy(), theta.copy()
        plus[j] += step
        minus[j] -= step
        central = (residual(plus) - residual(minus)) / (2 * step)
        np.testing.assert_allclose(jacobian[:, j], central, rtol=rtol, atol=1e-8 * np.abs(jacobian).max())


def measured_at_few_dofs():
    """A 1,080-DOF truss measured at 10 DOFs, its 6 lowest exact modes, and the exact theta: two eigenvalues of
    the model with those DOFs fixed lie in the measured band (the exact path's fixed-interface tests)."""
    model = cu.problems.space_truss(20, 2, 6, booms=2, tied=True)
    exact = model.nominal * (1 + 0.1 * np.sin(1.7 * np.arange(1, 7)))
    modes = cu.normal_modes(model.with_nominal(exact), n_modes=6)
    energy = np.sum(modes.shapes**2, axis=1)
    moving = np.flatnonzero(energy > 1e-3 * energy.max())
    dofs = np.sort(np.random.default_rng(0).choice(moving, size=10, replace=False))
    return model, modes.at_dofs(dofs), exact
