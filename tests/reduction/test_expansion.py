"""Expansions of measured modes to every model DOF: Guyan, SEREP and dynamic."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.elements import Spring, assemble


def test_dynamic_and_serep_expansions_of_exact_modes_are_exact(tam):
    measured = tam.exact_modes(3)
    full = cu.normal_modes(tam.exact_model, n_modes=3)
    for expanded in (
        cu.expand_dynamic(tam.exact_model, measured),
        cu.expand_serep(tam.exact_model, measured),
        cu.expand_serep(tam.model, measured, theta=tam.exact_theta, n_modes=3),
    ):
        assert expanded.dofs is None and expanded.n_rows == 8
        np.testing.assert_allclose(expanded.shapes, full.shapes, atol=1e-10)
        np.testing.assert_array_equal(expanded.eigenvalues, measured.eigenvalues)
    # Guyan is static: not exact, but the measured rows are kept as measured
    static = cu.expand_guyan(tam.exact_model, measured)
    np.testing.assert_array_equal(static.shapes[tam.test_dofs], measured.shapes)
    np.testing.assert_allclose(static.shapes, cu.guyan(tam.exact_model, tam.test_dofs).expand(measured.shapes))
    assert np.abs(static.shapes - full.shapes).max() > 1e-3


def test_expansion_follows_the_row_order_of_the_data(tam):
    measured = tam.exact_modes(2)
    shuffled = measured.at_dofs(tam.test_dofs[::-1])
    for expand in (cu.expand_guyan, cu.expand_dynamic, cu.expand_serep):
        np.testing.assert_allclose(expand(tam.model, shuffled).shapes, expand(tam.model, measured).shapes, atol=1e-12)


def test_dynamic_expansion_at_a_fixed_interface_eigenvalue_is_refused():
    model = assemble(
        [Spring("g", 0), Spring("a", 0, 1), Spring("b", 1, 2)],
        masses=[1.0, 2.0, 1.0],
        nominal={"g": 1.0, "a": 3.0, "b": 5.0},
    )
    data = cu.ModalData(np.array([[1.0], [0.5]]), [4.0], dofs=[0, 2])  # (3 + 5) / 2 = 4: K_dd - lambda M_dd = 0
    with pytest.raises(cu.ReductionError, match="mode 0: K_dd - lambda M_dd is singular"):
        cu.expand_dynamic(model, data)
    with pytest.raises(cu.DataError, match="ModalData"):
        cu.expand_guyan(model, data.shapes)
