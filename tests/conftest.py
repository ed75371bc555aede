import numpy as np
import pytest

import cvxupdate as cu


@pytest.fixture(scope="session")
def kabe():
    return cu.problems.kabe_8dof()


@pytest.fixture(scope="session")
def tam():
    return cu.problems.kabe_tam()


def coefficients(stiffness, locations):
    """Stiffness coefficients at 1-based (i, j) locations."""
    dense = stiffness.toarray()
    return np.array([dense[i - 1, j - 1] for i, j in locations])


def assert_printed(computed, printed, label=""):
    """Assert each computed value rounds to its printed value (half a unit in the last digit)."""
    from paper_values import half_unit

    assert len(computed) == len(printed)
    for k, (value, text) in enumerate(zip(computed, printed, strict=True)):
        tolerance = half_unit(text)
        assert abs(value - float(text)) <= tolerance, (
            f"{label}[{k}]: computed {value:.6g}, printed {text} (tolerance {tolerance:.2g})"
        )
