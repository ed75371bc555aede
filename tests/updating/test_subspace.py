"""The exact path's Galerkin subspace (``SubspaceCondensation``).

Its residual and Jacobian, its growth, compression, storage and memory limit.
"""

import dataclasses

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse as sp

import cvxupdate as cu
from cvxupdate._defaults import CONDENSATION_NEAR_BAND
from cvxupdate.updating import _dynamic_condensation as condensation_module
from cvxupdate.updating import _subspace as subspace_module
from cvxupdate.updating._subspace import SubspaceCondensation
from tests.helpers import assert_jacobian_by_central_differences, measured_at_few_dofs


def test_the_jacobian_is_exact(tam):
    """The analytic Jacobian of e(theta) against central differences, on a subspace holding every d direction."""
    data = tam.exact_modes(2)
    condensation = SubspaceCondensation(tam.model, data, tam.model.nominal, "auto")
    condensation.grow(np.eye(condensation.d.size))
    theta = tam.model.nominal * np.linspace(0.8, 1.2, tam.model.n_groups)
    _, jacobian, _ = condensation.evaluate(theta)
    assert_jacobian_by_central_differences(lambda t: condensation.evaluate(t)[0], jacobian, theta)


def test_the_residual_alone_is_the_residual_of_the_full_evaluation(tam):
    """``evaluate(theta, jacobian=False)``, used to judge a step again, returns the same residual and no Jacobian."""
    data = tam.exact_modes(2)
    condensation = SubspaceCondensation(tam.model, data, tam.model.nominal, "auto")
    condensation.grow(np.eye(condensation.d.size)[:, :2])
    theta = tam.model.nominal * np.linspace(0.9, 1.1, tam.model.n_groups)
    full, alone = condensation.evaluate(theta), condensation.evaluate(theta, jacobian=False)
    assert alone[1] is None
    np.testing.assert_array_equal(alone[0], full[0])
    np.testing.assert_array_equal(alone[2], full[2])


@pytest.mark.parametrize("tight", [False, True])
def test_the_element_form_of_the_reduced_group_matrices_equals_the_row_form(monkeypatch, tight):
    """For a model built from elements the reduced group matrices are formed from the element strains,
    (B_j,d V)^T diag(k_j) (B_j,d V); they equal V^T K_j,dd V from the group's rows to round-off, also where a
    tight memory limit leaves the storage no room to grow in place (the basis and strains are copied)."""
    if tight:
        monkeypatch.setattr(subspace_module, "subspace_memory_limit", lambda: 1.0)
    model = cu.problems.space_truss(20, 2, 6, booms=2, tied=True)
    exact = model.nominal * (1 + 0.1 * np.sin(1.7 * np.arange(1, 7)))
    data = cu.normal_modes(model.with_nominal(exact), n_modes=6).at_dofs(np.arange(0, model.n_dof, 9)[:60])
    reduced = []
    for elements in (True, False):
        condensation = SubspaceCondensation(model, data, model.nominal, "auto")
        assert condensation.strain_b  # fewer elements than the rows the groups reach
        if not elements:
            condensation.drop_strains()
        condensation.start(model.nominal, exact)
        storage = condensation._storage
        rng = np.random.default_rng(0)
        for _ in range(6):
            condensation.grow(rng.standard_normal((condensation.d.size, 20)))
        # In place within the reserve; with the tight limit past it (the storage was copied into a larger one).
        assert (condensation._storage is storage) is not tight
        assert np.shares_memory(condensation.basis, condensation._storage)
        reduced.append(condensation.kvv)
        if elements:
            strains = condensation._strains[:, : condensation.size]
            np.testing.assert_allclose(strains, sp.vstack(condensation.strain_b) @ condensation.basis, atol=1e-12)
    assert reduced[0].shape == reduced[1].shape and reduced[0].shape[1] > 120
    np.testing.assert_allclose(reduced[0], reduced[1], rtol=0, atol=1e-13 * np.abs(reduced[1]).max())


def test_element_data_that_only_nearly_reproduce_the_groups_are_not_used():
    """A model's element data need match its group matrices only to 1e-10; the exact path's residual uses the
    group matrices, so reduced matrices from elements 4e-11 off left a 1,080-DOF truss 1e-6 off and not
    converged. The element form is taken only where the elements give each group's K_dd to round-off."""
    truss = cu.problems.space_truss(12, 2, 6, booms=2, tied=True)
    rng = np.random.default_rng(3)
    nudged = []
    for group in truss.groups:
        noise = sp.random_array(group.shape, density=0.01, random_state=rng)
        nudged.append(sp.csr_array(group + 4e-11 * abs(group).max() * (noise + noise.T) / 2))
    model = cu.ParameterizedModel(
        truss.mass, nudged, truss.nominal, fixed=truss.fixed, names=truss.names, deformations=truss.deformations
    )
    exact = model.nominal * (1 + 0.1 * np.sin(1.7 * np.arange(1, 7)))
    data = cu.normal_modes(model.with_nominal(exact), n_modes=6).at_dofs(np.arange(0, model.n_dof, 7)[:40])
    assert not SubspaceCondensation(model, data, model.nominal, "auto").strain_b
    assert SubspaceCondensation(truss, data, truss.nominal, "auto").strain_b
    res = cu.update(model, data, reduction="dynamic", elimination="subspace")
    assert res.converged
    np.testing.assert_allclose(res.theta, exact, rtol=1e-9)


def test_a_coupling_to_the_test_dofs_alone_enters_the_residual():
    """A matrix whose only entry at an unmeasured DOF couples it to a measured one (no K_dd entry there) still
    loads that DOF's row of (K - lambda M) psi: the exact values come back."""
    n = 6

    def spring(i, j):
        k = np.zeros((n, n))
        k[[i, j], [i, j]] = 1.0
        k[i, j] = k[j, i] = -1.0
        return k

    ground = [np.diag(np.eye(n)[i]) for i in range(n)]
    groups = [spring(0, 1) + spring(1, 2), spring(2, 3) + spring(3, 4), spring(4, 5) + ground[0] + ground[5]]
    fixed = np.zeros((n, n))
    fixed[4, 0] = fixed[0, 4] = 0.3  # unmeasured DOF 4 to measured DOF 0, nothing on K_dd
    model = cu.ParameterizedModel(np.eye(n), groups, [10.0, 12.0, 9.0], fixed=fixed)
    exact = np.array([11.0, 10.0, 8.0])
    data = cu.normal_modes(model.with_nominal(exact), n_modes=3).at_dofs(np.array([0, 1, 3]))
    result = cu.update(model, data, reduction="dynamic", elimination="subspace")
    assert result.converged
    np.testing.assert_allclose(result.theta, exact, rtol=1e-8)


def test_the_reserved_storage_fits_the_memory_limit(monkeypatch):
    """The basis and strains reserve as many columns as the memory limit admits (so that growths write in
    place), and no more than the unmeasured DOFs."""
    model = cu.problems.space_truss(20, 2, 6, booms=2, tied=True)
    data = cu.normal_modes(model, n_modes=6).at_dofs(np.arange(0, model.n_dof, 9)[:60])
    condensation = SubspaceCondensation(model, data, model.nominal, "auto")
    condensation.memory_limit = 1e15
    assert condensation._reserve(100) == 400  # four times what is asked
    assert condensation._reserve(1000) == condensation.d.size  # no more than the unmeasured DOFs
    condensation.memory_limit = float(condensation.bytes_at(300, strains=False))
    assert condensation._reserve(10) == 266  # 256 more than asked, the least reserve
    assert condensation._reserve(100) == 300  # what fits in the limit
    assert condensation._reserve(290) == 354  # at least 64 more than asked (for the unchecked first growths)


def test_a_compressed_subspace_keeps_the_expansions_and_its_reduced_matrices_are_its_own():
    """The compression (a thick restart) writes ``V Y`` over the basis and transforms every reduced matrix: the
    residual and the expansions at theta are those of the subspace before it (each mode's Galerkin solution
    lies in the smaller one), the basis stays orthonormal, and the reduced matrices and element strains equal
    those formed from the compressed basis afresh."""
    model, data, _ = measured_at_few_dofs()
    data = cu.ModalData(data.shapes[:, :2], data.eigenvalues[:2], dofs=data.dofs)
    theta = model.nominal * 1.05
    condensation = SubspaceCondensation(model, data, model.nominal, "auto")
    condensation.start(model.nominal, theta)
    assert condensation.strain_b
    before = condensation.evaluate(theta)
    psi = condensation.shapes(before[2])
    q = condensation.size
    transform = condensation.compress(theta, before[2], keep=q // 4)
    size = condensation.size
    assert transform.shape == (q, size) and 0 < size <= q // 4 + 2 < q
    after = condensation.evaluate(theta)
    np.testing.assert_allclose(after[2], transform.T @ before[2], rtol=0, atol=1e-9 * np.abs(before[2]).max())
    np.testing.assert_allclose(after[0], before[0], rtol=1e-8, atol=1e-10 * np.abs(before[0]).max())
    np.testing.assert_allclose(condensation.shapes(after[2]), psi, rtol=0, atol=1e-9 * np.abs(psi).max())
    basis = condensation.basis
    np.testing.assert_allclose(basis.T @ basis, np.eye(size), atol=1e-12)
    fresh = SubspaceCondensation(model, data, model.nominal, "auto")
    fresh.grow(np.asfortranarray(basis.copy()))
    rotation = basis.T @ fresh.basis  # the same span: fresh's basis is this one rotated
    np.testing.assert_allclose(rotation.T @ rotation, np.eye(size), atol=1e-10)
    transformed = {
        "kvv": rotation.T @ condensation.kvv @ rotation,
        "mvv": rotation.T @ condensation.mvv @ rotation,
        "kav": condensation.kav @ rotation,
        "mav": condensation.mav @ rotation,
        "kav_phi": np.einsum("qk,pqm->pkm", rotation, condensation.kav_phi),
        "strains": condensation._strains[:, :size] @ rotation,
    }
    for name, mine in transformed.items():
        theirs = fresh._strains[:, :size] if name == "strains" else getattr(fresh, name)
        np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-9 * np.abs(theirs).max(), err_msg=name)
    # The compressed subspace grows on: the next vectors are orthogonalized against the compressed basis.
    assert condensation.grow(np.random.default_rng(1).standard_normal((condensation.d.size, 3))) == 3
    np.testing.assert_allclose(condensation.basis.T @ condensation.basis, np.eye(size + 3), atol=1e-12)


def test_the_fixed_interface_ritz_values_bound_the_true_ones_at_an_indefinite_theta():
    """At a theta that makes K_dd indefinite (a group at -1) the lowest Ritz value is negative and, as at any
    theta, no lower than the true lowest eigenvalue of (K_dd(theta), M_dd)."""
    model, data, exact = measured_at_few_dofs()
    condensation = SubspaceCondensation(model, data, model.nominal, "auto")
    condensation.start(model.nominal, exact)
    theta = exact.copy()
    theta[0] = -1.0
    ratios, _ = condensation.fixed_interface(theta, CONDENSATION_NEAR_BAND)
    d = condensation.d
    stiffness, mass = model.stiffness(theta).toarray()[np.ix_(d, d)], model.mass.toarray()[np.ix_(d, d)]
    true = scipy.linalg.eigh(stiffness, mass, eigvals_only=True, subset_by_index=[0, 4]) / data.eigenvalues.max()
    assert true[0] < 0 and ratios[0] < 0
    assert np.all(ratios[:5] >= true[:5] - 1e-9 * np.abs(true).max())


@pytest.mark.parametrize("lumped", [True, False])
def test_the_coupled_rows_and_the_mass_reproduce_the_dense_blocks(lumped):
    """``K_j,ad V`` is kept only on the test DOFs group j couples to, and a lumped ``M_dd`` multiplies as a
    column of weights: both give the dense blocks ``K_j[a, d] V`` and ``M_dd V``, and the scatter at a theta
    gives ``K_ad(theta) V``."""
    model = cu.problems.space_truss(20, 2, 6, booms=2, tied=True)
    if not lumped:  # a consistent-like mass: the lumped one plus a small symmetric coupling of neighbours
        mass = sp.csr_array(model.mass)
        coupling = 0.01 * sp.diags_array(mass.diagonal()[1:], offsets=1)
        model = dataclasses.replace(model, mass=mass + coupling + coupling.T)
    data = cu.normal_modes(model, n_modes=4).at_dofs(np.arange(0, model.n_dof, 9)[:60])
    condensation = SubspaceCondensation(model, data, model.nominal, "auto")
    assert (condensation.m_dd_diagonal is not None) is lumped
    assert condensation.coupled_rows.size < (model.n_groups + 1) * condensation.a.size
    condensation.grow(np.random.default_rng(0).standard_normal((condensation.d.size, 30)))
    a, d, basis = condensation.a, condensation.d, condensation.basis
    m_dd = sp.csr_array(model.mass)[d][:, d]
    np.testing.assert_allclose(condensation.mass_dd(basis), m_dd @ basis, atol=1e-14)
    np.testing.assert_allclose(
        condensation._mass_products(basis, basis[:, :7]), basis.T @ (m_dd @ basis[:, :7]), atol=1e-13
    )
    theta = model.nominal * np.linspace(0.7, 1.3, model.n_groups)
    expected = np.zeros((a.size, basis.shape[1]))
    for j, matrix in enumerate([*model.groups, model.fixed]):
        dense = sp.csr_array(matrix)[a][:, d] @ basis
        mine = np.zeros_like(dense)
        rows = condensation.coupled_group == j
        mine[condensation.coupled_rows[rows]] = condensation.kav[rows]
        np.testing.assert_allclose(mine, dense, atol=1e-12 * max(1.0, np.abs(dense).max()))
        expected += np.append(theta, 1.0)[j] * dense
    weights = np.append(theta, 1.0)[condensation.coupled_group][:, None]
    np.testing.assert_allclose(condensation.coupled_scatter @ (weights * condensation.kav), expected, atol=1e-10)


def test_the_fixed_interface_ritz_values_reuse_the_last_evaluation_only_at_its_theta(tam):
    """``fixed_interface`` takes the eigenpairs of the last evaluation where theta and the subspace are its,
    and solves them afresh elsewhere: the same values either way."""
    data = tam.exact_modes(2)
    condensation = SubspaceCondensation(tam.model, data, tam.model.nominal, "auto")
    condensation.grow(np.random.default_rng(1).standard_normal((condensation.d.size, 2)))
    theta = tam.model.nominal * 1.1
    condensation.evaluate(theta)
    reused, _ = condensation.fixed_interface(theta, 3.0)
    condensation._eigen = None
    fresh, _ = condensation.fixed_interface(theta, 3.0)
    np.testing.assert_allclose(reused, fresh, rtol=1e-12)
    condensation.evaluate(theta)
    elsewhere, _ = condensation.fixed_interface(0.9 * tam.model.nominal, 3.0)
    condensation._eigen = None
    np.testing.assert_allclose(elsewhere, condensation.fixed_interface(0.9 * tam.model.nominal, 3.0)[0], rtol=1e-12)
    assert not np.allclose(elsewhere, reused)
    condensation.grow(np.random.default_rng(2).standard_normal((condensation.d.size, 1)))
    assert condensation.fixed_interface(theta, 3.0)[0].size == condensation.size == 3


def test_the_orthonormalization_in_place_equals_the_product(monkeypatch):
    """The product ``w @ matrix`` written over ``w`` by blocks of rows (here 7 rows a block) equals the plain one,
    as does a sparse product with a column-major block taken a few columns at a time, and a growth that may
    overwrite its column-major input gives the basis of one that copies it."""
    monkeypatch.setattr(subspace_module, "CONDENSATION_BLOCK_BYTES", 7 * 8 * 5)
    rng = np.random.default_rng(3)
    w = np.asfortranarray(rng.standard_normal((50, 5)))
    matrix = rng.standard_normal((5, 3))
    expected = w @ matrix
    np.testing.assert_allclose(subspace_module._times_in_place(w, matrix), expected, rtol=1e-14)
    sparse = sp.random_array((30, 50), density=0.2, random_state=4, format="csr")
    column_major = np.asfortranarray(rng.standard_normal((50, 4)))  # one column a block here
    np.testing.assert_allclose(subspace_module._sparse_times(sparse, column_major), sparse @ column_major, rtol=1e-14)
    model = cu.problems.space_truss(20, 2, 6, booms=2, tied=True)
    data = cu.normal_modes(model, n_modes=4).at_dofs(np.arange(0, model.n_dof, 9)[:60])
    vectors = rng.standard_normal((model.n_dof - 60, 12))
    vectors[:, 4] = 0.0  # dropped: the kept columns move left within the workspace
    bases = []
    for overwrite in (False, True):
        condensation = SubspaceCondensation(model, data, model.nominal, "auto")
        given = np.asfortranarray(vectors)
        assert condensation.grow(given, overwrite=overwrite) == 11
        assert np.array_equal(given, vectors) is not overwrite  # the workspace only where allowed
        bases.append(condensation.basis.copy())
    np.testing.assert_allclose(bases[0], bases[1], atol=1e-13)
    np.testing.assert_allclose(bases[1].T @ bases[1], np.eye(11), atol=1e-13)


def test_the_first_subspace_from_guyans_transform_spans_the_solved_one():
    """With many groups the first subspace holds Guyan's T: taken from the T the one-shot start formed, or
    solved afresh, the same span."""
    model, data, exact = measured_at_few_dofs()
    assert model.n_groups * data.n_modes > data.dofs.size  # many groups: T joins the first subspace
    bases = []
    for formed in (False, True):
        condensation = SubspaceCondensation(model, data, model.nominal, "auto")
        transform = None
        if formed:
            reduction = condensation_module.Reduction("guyan", condensation.a, condensation=condensation.condensation)
            transform = reduction.dense_transform()
        condensation.start(model.nominal, exact, transform)
        bases.append(condensation.basis.copy())
    assert bases[0].shape == bases[1].shape
    cosines = np.linalg.svd(bases[0].T @ bases[1], compute_uv=False)
    np.testing.assert_allclose(cosines, 1.0, atol=1e-8)


def test_the_gradients_duals_are_the_galerkin_solution_and_exact_in_the_whole_space():
    """``dual_residual``: in a partial subspace the duals are ``V (V^T D_dd V)^{-1} V^T D_da e_i`` and their
    residuals ``D_dd z_i - D_da e_i`` (dense, to round-off); in the whole space they are exact (zero
    residual)."""
    model = cu.problems.space_truss(8, 1, 3)
    exact = model.nominal * np.array([1.1, 0.9, 1.05])
    data = cu.normal_modes(model.with_nominal(exact), n_modes=3).at_dofs(np.arange(0, model.n_dof, 4))
    condensation = SubspaceCondensation(model, data, model.nominal, "auto")
    condensation.start(model.nominal, model.nominal)
    theta = 0.97 * model.nominal  # not the answer: e is not zero
    errors = condensation.evaluate(theta)[0]
    duals, residual = condensation.dual_residual(theta, errors)
    a, d = condensation.a, condensation.d
    stiffness, mass = model.stiffness(theta).toarray(), model.mass.toarray()
    e = errors.reshape(data.n_modes, a.size).T
    basis = condensation.basis
    for i, lam in enumerate(data.eigenvalues):
        d_dd = stiffness[np.ix_(d, d)] - lam * mass[np.ix_(d, d)]
        load = (stiffness[np.ix_(d, a)] - lam * mass[np.ix_(d, a)]) @ e[:, i]
        galerkin = basis @ np.linalg.solve(basis.T @ d_dd @ basis, basis.T @ load)
        np.testing.assert_allclose(duals[:, i], galerkin, rtol=1e-8, atol=1e-10 * np.abs(galerkin).max())
        np.testing.assert_allclose(residual[:, i], d_dd @ galerkin - load, atol=1e-8 * np.abs(load).max())
    assert np.linalg.norm(residual) > 1e-6 * np.linalg.norm(errors)  # the first subspace misses them
    condensation.grow(np.eye(d.size))
    errors = condensation.evaluate(theta)[0]
    duals, residual = condensation.dual_residual(theta, errors)
    assert np.linalg.norm(residual) <= 1e-10 * np.linalg.norm(duals) * np.abs(stiffness).max()
    e = errors.reshape(data.n_modes, a.size).T
    for i, lam in enumerate(data.eigenvalues):
        d_dd = stiffness[np.ix_(d, d)] - lam * mass[np.ix_(d, d)]
        load = (stiffness[np.ix_(d, a)] - lam * mass[np.ix_(d, a)]) @ e[:, i]
        np.testing.assert_allclose(duals[:, i], np.linalg.solve(d_dd, load), rtol=1e-8, atol=1e-12)
