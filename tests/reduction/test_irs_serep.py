"""IRS and SEREP reductions, the reduction= forms of update, and all reductions on a large sparse model."""

import tracemalloc

import numpy as np
import pytest
import scipy.linalg

import cvxupdate as cu
from cvxupdate.elements import Spring, assemble


def tam_omega(reduction, model, theta=None):
    return np.sqrt(scipy.linalg.eigvalsh(reduction.apply(model.stiffness(theta)), reduction.apply(model.mass)))


def long_chain(n, groups=4):
    """A grounded spring chain of n DOFs whose springs fall in ``groups`` consecutive segments."""
    names = [f"s{j}" for j in range(groups)]
    springs = [Spring(names[0], 0)] + [Spring(names[i * groups // n], i - 1, i) for i in range(1, n)]
    nominal = {name: 1000.0 * (1 + 0.1 * j) for j, name in enumerate(names)}
    return assemble(springs, masses=np.linspace(1.0, 2.0, n), nominal=nominal)


# ---- IRS ------------------------------------------------------------------------------------


def test_irs_frequencies_lie_between_guyan_and_full_problem_2(tam):
    """The issue's target: on Problem 2, Guyan >= IRS >= full model, mode by mode (both TAMs are Rayleigh-Ritz)."""
    for model in (tam.model, tam.exact_model):
        full = cu.normal_modes(model).omega[:5]
        static = tam_omega(cu.guyan(model, tam.test_dofs), model)
        improved = tam_omega(cu.irs(model, tam.test_dofs), model)
        assert np.all(static >= improved - 1e-12) and np.all(improved >= full - 1e-12)
        # and IRS is much closer: at least 10 times less frequency error than Guyan on every mode
        assert np.all(improved - full <= 0.1 * (static - full) + 1e-12)


def test_irs_transform_is_the_published_formula(tam):
    """T_IRS = T_G + S M T_G M_G^{-1} K_G with S = [[0, 0], [0, K_dd^{-1}]] (O'Callahan 1989), densely."""
    a = tam.test_dofs
    d = np.setdiff1d(np.arange(8), a)
    K, M = tam.model.stiffness().toarray(), tam.model.mass.toarray()
    T = cu.guyan(tam.model, a).transform
    S = np.zeros((8, 8))
    S[np.ix_(d, d)] = np.linalg.inv(K[np.ix_(d, d)])
    expected = T + S @ M @ T @ np.linalg.solve(T.T @ M @ T, T.T @ K @ T)
    reduction = cu.irs(tam.model, a)
    assert reduction.kind == "irs"
    np.testing.assert_allclose(reduction.transform, expected, rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(reduction.transform[a], np.eye(5))


def test_irs_with_massless_test_dofs_is_refused():
    model = assemble(
        [Spring("g", 0), Spring("a", 0, 1), Spring("b", 1, 2)],
        masses=[0.0, 1.0, 0.0],
        nominal={"g": 1.0, "a": 1.0, "b": 1.0},
    )
    with pytest.raises(cu.ReductionError, match=r"M_G .* singular"):
        cu.irs(model, [0, 2])


# ---- SEREP ----------------------------------------------------------------------------------


@pytest.mark.parametrize("n_modes", [5, 3, 1])
def test_serep_reproduces_the_retained_modes_exactly(tam, n_modes):
    """T Phi_a = Phi, and the TAM's eigenpairs are the retained modes' (Kammer's modal TAM)."""
    model = tam.exact_model
    modes = cu.normal_modes(model, n_modes=n_modes)
    reduction = cu.serep(model, tam.test_dofs, n_modes=n_modes)
    assert reduction.kind == "serep"
    phi_a = modes.shapes[tam.test_dofs]
    np.testing.assert_allclose(reduction.expand(phi_a), modes.shapes, atol=1e-12)
    k_r, m_r = reduction.apply(model.stiffness()), reduction.apply(model.mass)
    np.testing.assert_allclose(k_r @ phi_a, m_r @ phi_a * modes.eigenvalues, atol=1e-10)
    np.testing.assert_allclose(phi_a.T @ m_r @ phi_a, np.eye(n_modes), atol=1e-12)  # still mass-normalized
    if n_modes == 5:
        np.testing.assert_array_equal(reduction.transform[tam.test_dofs], np.eye(5))
        np.testing.assert_allclose(tam_omega(reduction, model), modes.omega, rtol=1e-12)


def test_serep_default_keeps_as_many_modes_as_test_dofs(tam):
    default = cu.serep(tam.model, tam.test_dofs)
    five = cu.serep(tam.model, tam.test_dofs, n_modes=5)
    np.testing.assert_array_equal(default.transform, five.transform)


def test_serep_bad_inputs(tam):
    with pytest.raises(cu.DataError, match="n_modes 6") as caught:
        cu.serep(tam.model, tam.test_dofs, n_modes=6)
    assert "at most 5" in str(caught.value) and "0.." not in str(caught.value)  # 0 is not allowed either
    with pytest.raises(cu.DataError, match="at least 1"):
        cu.serep(tam.model, tam.test_dofs, n_modes=0)
    with pytest.raises(cu.DataError, match="empty"):
        cu.serep(tam.model, [])
    # Decoupled DOFs: the two lowest modes live on DOFs 2 and 3, the test DOFs 0 and 1 see nothing of them.
    model = cu.ParameterizedModel(np.eye(4), [np.diag([10.0, 20.0, 1.0, 2.0])], [1.0])
    with pytest.raises(cu.ReductionError, match="cannot tell the 2 retained modes apart"):
        cu.serep(model, [0, 1])
    rigid = cu.ParameterizedModel(np.eye(3), [np.diag([1.0, 1.0, 0.0])], [1.0])
    with pytest.raises(cu.ReductionError, match="SEREP needs the model's 2 lowest modes"):
        cu.serep(rigid, [0, 1])


# ---- every reduction, and the reduction= forms -----------------------------------------------


@pytest.mark.parametrize("name", ["guyan", "irs", "serep"])
def test_all_dofs_measured_leaves_the_model_unchanged(kabe, name):
    """With every DOF measured (in any order) no reduction is done, whatever is asked."""
    order = [3, 0, 7, 1, 6, 2, 5, 4]
    builder = getattr(cu, name)
    reduction = builder(kabe.model, order)
    assert reduction.kind == "none"
    np.testing.assert_array_equal(
        reduction.apply(kabe.model.stiffness()), kabe.model.stiffness().toarray()[np.ix_(order, order)]
    )
    data = kabe.exact_modes(2).at_dofs(order)
    plain = cu.update(kabe.model, data, reduction=None)
    for spec in (name, (name, {})):
        res = cu.update(kabe.model, data, reduction=spec)
        assert res.system.reduction.kind == "none"
        np.testing.assert_array_equal(res.theta, plain.theta)


def test_reduction_names_and_options_in_update(tam):
    data = tam.exact_modes(2)
    for name in cu.reduction.REDUCTIONS:
        assert cu.update(tam.model, data, reduction=name).system.reduction.kind == name
    with_options = cu.update(tam.model, data, reduction=("serep", {"n_modes": 4}))
    direct = cu.update(tam.model, data, reduction=cu.serep(tam.model, tam.test_dofs, n_modes=4))
    np.testing.assert_array_equal(with_options.theta, direct.theta)


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        (("serep",), "pair"),
        (("serep", 3), "pair"),
        (("sereq", {}), "unknown reduction 'sereq'"),
        (("serep", {"modes": 3}), "does not take options"),
        (("guyan", {"theta": [1.0] * 6}), "may not set theta"),
        (3, "must be None, a name"),
    ],
)
def test_bad_reduction_specs(tam, spec, match):
    with pytest.raises(cu.DataError, match=match):
        cu.update(tam.model, tam.exact_modes(2), reduction=spec)


# ---- expansions -----------------------------------------------------------------------------


# ---- sparse models --------------------------------------------------------------------------


def test_reductions_and_expansions_stay_sparse_on_a_large_model():
    """Above the dense-eigensolution limit; the peak memory stays far below one n x n dense array (72 MB)."""
    n = 3_000
    model = long_chain(n)
    dofs = np.linspace(0, n - 1, 12).astype(int)
    exact = model.with_nominal(model.nominal * [1.1, 0.9, 1.05, 0.95])
    tracemalloc.start()
    try:
        static = cu.guyan(model, dofs)
        improved = cu.irs(model, dofs)
        modal = cu.serep(model, dofs)
        measured = cu.normal_modes(exact, n_modes=2).at_dofs(dofs)
        expanded = cu.expand_dynamic(exact, measured)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 0.1 * n * n * 8
    full = cu.normal_modes(exact, n_modes=2)
    np.testing.assert_allclose(expanded.shapes, full.shapes, atol=1e-9)
    # The lowest TAM frequency: Guyan >= IRS >= full model; SEREP reproduces it.
    lowest = [tam_omega(reduction, model)[0] for reduction in (static, improved, modal)]
    nominal = cu.normal_modes(model, n_modes=1).omega[0]
    assert lowest[0] >= lowest[1] >= nominal * (1 - 1e-10)
    np.testing.assert_allclose(lowest[2], nominal, rtol=1e-9)


def test_serep_by_name_retains_a_bounded_number_of_modes(tam):
    """Issue 15: SEREP by name retains min(r, max(4 m, ceil(p / m) + 1)) modes, not always r."""
    assert cu.reduction.serep_modes(2, 6, 5) == 5  # Problem 2: all five test DOFs
    assert cu.reduction.serep_modes(10, 6, 300) == 40  # the benchmark truss: 300 would be ill-conditioned
    assert cu.reduction.serep_modes(10, 1000, 300) == 101  # enough equations for 1000 groups
    model = cu.problems.plate_lattice(6, groups=4)
    modes = cu.normal_modes(model, n_modes=2)
    data = modes.at_dofs(np.arange(0, model.n_dof, 3))  # 28 test DOFs, 2 modes: k = 8
    named = cu.build_system(model, data, "serep")
    explicit = cu.build_system(model, data, ("serep", {"n_modes": 8}))
    np.testing.assert_array_equal(named.matrix, explicit.matrix)
    every = cu.build_system(model, data, ("serep", {"n_modes": data.dofs.size}))
    assert not np.allclose(named.matrix, every.matrix)


@pytest.mark.parametrize("value", [0, -1, 2.5, "2", True, 10**400])
def test_n_measured_is_checked(tam, value):
    with pytest.raises(cu.DataError, match="n_measured"):
        cu.reduction.resolve_reduction("serep", tam.model, tam.test_dofs, n_measured=value)


@pytest.mark.parametrize("value", [0, -3, 1.5, float("nan"), "4", 10**400])
def test_serep_modes_refuses_what_is_not_a_count(value):
    with pytest.raises(cu.DataError, match="n_measured"):
        cu.reduction.serep_modes(value, 6, 300)
