"""Bad input raises the package's own errors, with a message naming the input."""

import numpy as np
import pytest
import scipy.sparse as sp

import cvxupdate as cu
from cvxupdate.elements import Spring, assemble


def chain_with_series_springs():
    """Ground - 0 - (a) - 1 - (b) - 2; DOF 1 unmeasured: Guyan sees only a and b in series."""
    return assemble(
        [Spring("g", 0), Spring("a", 0, 1), Spring("b", 1, 2)],
        masses=[1.0, 0.5, 1.0],
        nominal={"g": 10.0, "a": 5.0, "b": 8.0},
    )


# ---- identifiability (Eq. 21 and the rank of L) ---------------------------------------------


def test_too_few_equations_names_the_missing_modes(tam):
    with pytest.raises(cu.IdentifiabilityError, match=r"5 equations for p = 6.*1 more mode"):
        cu.update(tam.model, tam.exact_modes(1))


def test_too_few_equations_from_build_system(tam):
    with pytest.raises(cu.IdentifiabilityError, match=r"Eq\. \(21\)"):
        cu.build_system(tam.model, tam.exact_modes(1))
    system = cu.build_system(tam.model, tam.exact_modes(1), check=False)
    assert system.matrix.shape == (5, 6)
    with pytest.raises(cu.IdentifiabilityError):
        cu.solve(system)


@pytest.mark.parametrize("method", ["normal", "lstsq", "cvxpy"])
def test_springs_in_series_under_guyan_are_not_identifiable(method):
    model = chain_with_series_springs()
    data = cu.normal_modes(model.with_nominal([12.0, 4.0, 9.0])).at_dofs([0, 2])
    with pytest.raises(cu.IdentifiabilityError, match=r"rank 2 < 3.*\['a', 'b'\]"):
        cu.update(model, data, method=method)


def test_duplicate_groups_are_not_identifiable(kabe):
    groups = [*kabe.model.groups, kabe.model.groups[0]]
    model = cu.ParameterizedModel(kabe.model.mass, groups, [*kabe.model.nominal, 1.0])
    with pytest.raises(cu.IdentifiabilityError, match=r"\['k1', 'k7'\]"):
        cu.update(model, kabe.exact_modes(2))


# ---- shapes, NaN, DOFs ----------------------------------------------------------------------


def test_shape_rows_disagree_with_model(kabe):
    with pytest.raises(cu.DataError, match="shapes has 5 rows but the model has 8 DOFs"):
        cu.update(kabe.model, cu.ModalData(np.ones((5, 1)), [1000.0]))


def test_eigenvalues_disagree_with_modes():
    with pytest.raises(cu.DataError, match="eigenvalues has 2 entries but shapes has 1 mode"):
        cu.ModalData(np.ones((8, 1)), [1.0, 2.0])


def test_nan_in_shapes():
    shapes = np.ones((8, 2))
    shapes[3, 1] = np.nan
    with pytest.raises(cu.DataError, match="shapes contain NaN or inf \\(first at row 3, mode 1\\)"):
        cu.ModalData(shapes, [1.0, 2.0])


@pytest.mark.parametrize("eigenvalues, match", [([0.0], "positive"), ([-4.0], "positive"), ([np.inf], "NaN or inf")])
def test_bad_eigenvalues(eigenvalues, match):
    with pytest.raises(cu.DataError, match=match):
        cu.ModalData(np.ones(3), eigenvalues)


@pytest.mark.parametrize(
    "dofs, match",
    [
        ([0, 0, 1], "repeated"),
        ([0, -1, 2], "non-negative"),
        ([0, 1], "one DOF per row"),
        (["a", "b", "c"], "integer"),
    ],
)
def test_bad_dofs(dofs, match):
    with pytest.raises(cu.DataError, match=match):
        cu.ModalData(np.ones((3, 1)), [1.0], dofs=dofs)


def test_dofs_out_of_model_range(kabe):
    with pytest.raises(cu.DataError, match=r"dofs \[8\] are out of range"):
        cu.update(kabe.model, cu.ModalData(np.ones((2, 1)), [1.0], dofs=[0, 8]))


def test_partial_dofs_without_reduction(tam):
    with pytest.raises(cu.DataError, match="reduction='guyan'"):
        cu.update(tam.model, tam.exact_modes(2), reduction=None)


def test_unknown_reduction_and_method(tam, kabe):
    with pytest.raises(cu.DataError, match="unknown reduction 'foo'"):
        cu.update(tam.model, tam.exact_modes(2), reduction="foo")
    with pytest.raises(cu.SolverError, match="unknown method 'qr'"):
        cu.update(kabe.model, kabe.exact_modes(1), method="qr")


def test_complex_shapes():
    with pytest.raises(cu.DataError, match="complex"):
        cu.ModalData(np.ones((3, 1)) * 1j, [1.0])


# ---- matrices --------------------------------------------------------------------------------


def test_non_symmetric_group(kabe):
    groups = list(kabe.model.groups)
    bad = groups[2].toarray()
    bad[3, 4] = 0.5
    groups[2] = bad
    with pytest.raises(cu.ModelError, match=r"groups\[2\] is not symmetric"):
        cu.ParameterizedModel(kabe.model.mass, groups, kabe.model.nominal)


@pytest.mark.parametrize(
    "mass, match",
    [
        (np.diag([1.0, -1.0]), "negative diagonal entries \\(first at DOF 1"),
        (np.array([[1.0, 2.0], [2.0, 1.0]]), "not positive semidefinite"),
        (np.zeros((2, 2)), "total mass must be positive"),
        (np.ones((2, 3)), "must be square"),
        (np.array([[1.0, np.nan], [np.nan, 1.0]]), "NaN or inf \\(first at row 0, column 1\\)"),
        (np.ones(2), "2-D"),
        ([["a", "b"], ["c", "d"]], "not a numeric matrix"),
    ],
)
def test_bad_mass(mass, match):
    with pytest.raises(cu.ModelError, match=match):
        cu.ParameterizedModel(mass, [np.eye(2)], [1.0])


def test_massless_dofs_are_allowed():
    model = cu.ParameterizedModel(np.diag([1.0, 0.0]), [np.eye(2)], [1.0])
    assert model.n_dof == 2


@pytest.mark.parametrize(
    "groups, nominal, names, match",
    [
        ([], [], None, "groups is empty"),
        ([np.eye(3)], [1.0], None, r"groups\[0\] has shape \(3, 3\), expected \(2, 2\)"),
        ([np.zeros((2, 2))], [1.0], None, "all zero"),
        ([np.eye(2)], [1.0, 2.0], None, "nominal has 2 entries, expected 1"),
        ([np.eye(2)], [np.nan], None, "nominal contains NaN"),
        ([np.eye(2), np.eye(2)], [1.0, 2.0], ["a", "a"], "unique"),
        ([np.eye(2)], [1.0], ["a", "b"], "names has 2 entries"),
        (np.eye(2), [1.0], None, "sequence of"),
    ],
)
def test_bad_groups(groups, nominal, names, match):
    with pytest.raises(cu.ModelError, match=match):
        cu.ParameterizedModel(np.eye(2), groups, nominal, names=names)


def test_bad_theta(kabe):
    with pytest.raises(cu.ModelError, match="theta has 2 entries, expected 6"):
        kabe.model.stiffness([1.0, 2.0])


# ---- reduction --------------------------------------------------------------------------------


def test_singular_dependent_block_names_the_dofs():
    # DOFs 2-3 form a floating pair that no spring ties to ground or to the test DOFs 0, 1.
    model = assemble(
        [Spring("k", 0), Spring("k", 0, 1), Spring("c", 2, 3)],
        masses=[1.0, 1.0, 1.0, 1.0],
        nominal={"k": 1.0, "c": 1.0},
    )
    with pytest.raises(cu.ReductionError, match=r"singular: DOFs \[2, 3\]"):
        cu.guyan(model, [0, 1])
    data = cu.ModalData(np.ones((2, 2)), [1.0, 2.0], dofs=[0, 1])
    with pytest.raises(cu.ReductionError):
        cu.update(model, data)


# ---- bounds ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "bounds, match",
    [
        ((1000.0, 500.0), "infeasible \\(k1: lower 1000 > upper 500"),
        (([0.0] * 5, None), "lower bound has shape \\(5,\\)"),
        ((np.nan, None), "NaN"),
        ((np.inf, None), "lower bound is \\+inf"),
        ((0.0,), "pair"),
        (5.0, "pair"),
    ],
)
def test_bad_bounds(kabe, bounds, match):
    with pytest.raises(cu.BoundsError, match=match):
        cu.update(kabe.model, kabe.exact_modes(1), method="cvxpy", bounds=bounds)


def test_bounds_need_the_cvxpy_method(kabe):
    with pytest.raises(cu.BoundsError, match="method 'normal' does not take bounds"):
        cu.update(kabe.model, kabe.exact_modes(1), bounds=(0, None))
    # Free bounds are no bounds: accepted by every method.
    cu.update(kabe.model, kabe.exact_modes(1), bounds=(None, np.inf))


def test_errors_are_value_errors():
    for error in (
        cu.ModelError,
        cu.DataError,
        cu.ReductionError,
        cu.IdentifiabilityError,
        cu.BoundsError,
        cu.SolverError,
    ):
        assert issubclass(error, cu.CvxUpdateError) and issubclass(error, ValueError)


# ---- no mutation of the caller's arrays -------------------------------------------------------


def test_inputs_are_not_mutated_or_aliased(kabe):
    mass = kabe.model.mass.toarray()
    groups = [g.toarray() for g in kabe.model.groups]
    nominal = np.array(kabe.model.nominal)
    shapes = np.array(kabe.simulated.shapes)
    eigenvalues = np.array(kabe.simulated.eigenvalues)
    copies = [a.copy() for a in (mass, *groups, nominal, shapes, eigenvalues)]
    model = cu.ParameterizedModel(mass, groups, nominal)
    data = cu.ModalData(shapes, eigenvalues)
    res = cu.update(model, data, method="cvxpy", bounds=(0, None))
    for original, copy in zip((mass, *groups, nominal, shapes, eigenvalues), copies, strict=True):
        np.testing.assert_array_equal(original, copy)
    shapes[0, 0] = 99.0
    nominal[0] = -1.0
    assert data.shapes[0, 0] != 99.0 and model.nominal[0] == 1500.0
    assert res.theta is not None


# ---- indices, types and complex values that must not be coerced silently ------------------------


@pytest.mark.parametrize(
    "dofs, match",
    [
        ([1.5, 4.2, 5.9, 6.1, 7.7], "whole-number"),
        ([True, False], "integer"),
        (["a"], "integer"),
        ([[1], [4]], "1-D"),
        ([1, 8], "out of range"),
    ],
)
def test_guyan_rejects_bad_test_dofs(tam, dofs, match):
    with pytest.raises(cu.DataError, match=match):
        cu.guyan(tam.model, dofs)


def test_two_dimensional_float_dofs():
    with pytest.raises(cu.DataError, match="1-D"):
        cu.ModalData(np.ones((3, 1)), [1.0], dofs=[[0.0], [1.0], [2.0]])


@pytest.mark.parametrize("n_modes", [2.5, "3", 0, 9, True])
def test_normal_modes_rejects_bad_n_modes(kabe, n_modes):
    with pytest.raises(cu.ModelError, match="n_modes"):
        cu.normal_modes(kabe.model, n_modes=n_modes)


def test_model_arguments_must_be_models(kabe):
    for call in (
        lambda: cu.guyan(np.eye(3), [0]),
        lambda: cu.normal_modes(np.eye(2)),
        lambda: cu.build_system("model", kabe.exact_modes(1)),
    ):
        with pytest.raises(cu.ModelError, match="must be a ParameterizedModel"):
            call()


def test_free_free_model_has_no_elastic_data(kabe):
    free = cu.ParameterizedModel(np.eye(2), [np.array([[1.0, -1.0], [-1.0, 1.0]])], [3.0])
    with pytest.raises(cu.ModelError, match="rigid-body"):
        cu.normal_modes(free)


@pytest.mark.parametrize("function", [cu.ModalData.from_hz, cu.ModalData.from_omega])
def test_negative_frequencies(function):
    with pytest.raises(cu.DataError, match="must be positive"):
        function(np.ones((3, 1)), [-1.0])


def test_complex_values_are_rejected(kabe):
    with pytest.raises(cu.ModelError, match="complex"):
        cu.ParameterizedModel(np.eye(2), [np.eye(2)], np.array([1.0 + 1j]))
    with pytest.raises(cu.DataError, match="complex"):
        cu.ModalData(np.ones((3, 1)), np.array([1.0 + 2j]))
    with pytest.raises(cu.ModelError, match="complex"):
        cu.ParameterizedModel(np.eye(2), [sp.lil_array(np.eye(2) * (1 + 1j))], [1.0])
    with pytest.raises(cu.BoundsError, match="complex"):
        cu.update(kabe.model, kabe.exact_modes(1), method="cvxpy", bounds=(np.zeros(6) + 0j, None))


def test_any_sparse_format_is_accepted(kabe):
    groups = [sp.dok_array(g.toarray()) for g in kabe.model.groups]
    model = cu.ParameterizedModel(sp.lil_array(kabe.model.mass.toarray()), groups, kabe.model.nominal)
    np.testing.assert_array_equal(model.stiffness().toarray(), kabe.model.stiffness().toarray())


def test_bad_names_and_group_index(kabe):
    with pytest.raises(cu.ModelError, match="sequence of strings"):
        cu.ParameterizedModel(np.eye(2), [np.eye(2)], [1.0], names=5)
    with pytest.raises(cu.ModelError, match="name or its integer index"):
        kabe.model.group_index(None)
    assert kabe.model.group_index("k3") == 2 and kabe.model.group_index(-1) == 5


def test_full_dof_data_still_checks_the_reduction_argument(kabe):
    with pytest.raises(cu.DataError, match="unknown reduction 'guyna'"):
        cu.update(kabe.model, kabe.exact_modes(1), reduction="guyna")
    with pytest.raises(cu.DataError, match="reduction must be"):
        cu.update(kabe.model, kabe.exact_modes(1), reduction=42)


def test_method_and_check_types(kabe):
    with pytest.raises(cu.SolverError, match="unknown method"):
        cu.update(kabe.model, kabe.exact_modes(1), method=np.array(["normal"]))
    with pytest.raises(cu.DataError, match="check must be True or False"):
        cu.build_system(kabe.model, kabe.exact_modes(1), check="no")


def test_resolve_bounds_is_robust():
    lower, upper = cu.resolve_bounds((0.0, None), [1.0, 2.0])
    assert lower.tolist() == [0.0, 0.0] and upper.tolist() == [np.inf, np.inf]
    with pytest.raises(cu.BoundsError, match="names has 1 entries for 2 groups"):
        cu.resolve_bounds((0.0, None), [1.0, 2.0], names=["a"])
    with pytest.raises(cu.BoundsError, match="1-D"):
        cu.resolve_bounds((0.0, None), [[1.0, 2.0]])


def test_groups_below_round_off_are_not_identifiable():
    """A group whose effect is 1e-14 of the others' is lost in round-off: say so, do not return noise."""
    big = np.diag([1.0, 1.0, 0.0])
    tiny = np.diag([0.0, 0.0, 1.0])
    model = cu.ParameterizedModel(np.eye(3), [big, tiny], [1.0, 1.0])
    data = cu.ModalData(np.array([[1.0], [1.0], [1e-14]]), [1.0])
    with pytest.raises(cu.IdentifiabilityError, match=r"\['k2'\].*below round-off"):
        cu.update(model, data)


def test_reduction_validates_its_transform(kabe):
    with pytest.raises(cu.ReductionError, match="shape"):
        cu.Reduction("custom", [0, 1], np.ones((8, 3)))
    with pytest.raises(cu.ReductionError, match="NaN"):
        cu.Reduction("custom", [0], np.full((8, 1), np.nan))


def test_results_do_not_alias_the_model(kabe):
    """The updated model shares matrices with the analytical one, so they must be read-only."""
    res = cu.update(kabe.model, kabe.simulated.select([0]))
    for array in (
        res.model.groups[0].data,
        res.stiffness.data,
        res.active_bounds,
        res.theta,
        res.s,
        kabe.model.mass.data,
        res.system.matrix,
        res.system.rhs,
    ):
        with pytest.raises(ValueError, match="read-only"):
            array[...] = 0


def test_sparse_inputs_are_not_mutated(kabe):
    mass = sp.csr_array(kabe.model.mass.toarray())
    groups = [sp.csr_array(g.toarray()) for g in kabe.model.groups]
    before = [m.toarray().copy() for m in (mass, *groups)]
    model = cu.ParameterizedModel(mass, groups, kabe.model.nominal)
    cu.update(model, kabe.exact_modes(1))
    for matrix, copy in zip((mass, *groups), before, strict=True):
        np.testing.assert_array_equal(matrix.toarray(), copy)
        assert matrix.data.flags.writeable  # the caller's matrix is left as it was
