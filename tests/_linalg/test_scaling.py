"""Column norms over the whole floating-point range (issue 18 class 11)."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate._linalg._scaling import column_norms, unit_columns


@pytest.mark.parametrize("scale", [1e-300, 1e-160, 1.0, 1e160, 1e300])
def test_column_norms_are_exact_where_numpy_norm_underflows_or_overflows(scale):
    matrix = np.array([[3.0, 0.0, 1.0], [4.0, 0.0, -1.0]])
    np.testing.assert_allclose(column_norms(matrix * scale) / scale, [5.0, 0.0, np.sqrt(2.0)], rtol=1e-15)
    unit, norms = unit_columns(matrix * scale)
    np.testing.assert_allclose(norms / scale, [5.0, 0.0, np.sqrt(2.0)], rtol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(unit, axis=0), [1.0, 0.0, 1.0], rtol=1e-15)


@pytest.mark.parametrize("scale", [1e-300, 1e300])
def test_a_model_in_extreme_units_updates_like_the_unit_one(scale):
    """A model scaled by 1e-300 was refused as 'groups do not act on the measured modes' (norms underflowed)."""
    problem = cu.problems.kabe_8dof()
    model = problem.model
    one = problem.simulated.select([0])
    scaled = cu.ParameterizedModel(model.mass * scale, [g * scale for g in model.groups], model.nominal)
    # the fit itself, not a printed number: the same theta as the unscaled model, to round-off
    np.testing.assert_allclose(cu.update(scaled, one).theta, cu.update(model, one).theta, rtol=1e-9)
