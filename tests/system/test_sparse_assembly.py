"""The sparse path (issue 6): the same numbers as the dense one, accurate at scale."""

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse as sp

import cvxupdate as cu
from cvxupdate._linalg.factorization import available_backends
from cvxupdate.model import _parameterized as model_module
from cvxupdate.system import _build as build_module


def dense_reference(model, data):
    """The paper's dense path: T (Eq. 11), K_jR = T^T K_j T, L_j = K_jR Phi, R = M_R Phi Lambda - K_R Phi."""
    K = model.stiffness().toarray()
    a = data.dofs
    d = np.setdiff1d(np.arange(model.n_dof), a)
    T = np.zeros((model.n_dof, a.size))
    T[a, np.arange(a.size)] = 1.0
    T[d] = -scipy.linalg.solve(K[np.ix_(d, d)], K[np.ix_(d, a)], assume_a="pos")
    phi = data.shapes
    L = np.column_stack([(T.T @ g.toarray() @ T @ phi).ravel(order="F") for g in model.groups])
    R = (T.T @ model.mass.toarray() @ T) @ phi * data.eigenvalues - (T.T @ K @ T) @ phi
    return L, R.ravel(order="F")


def truss_case(groups=6):
    model = cu.problems.space_truss(6, 1, groups, booms=2)
    exact = model.with_nominal(np.linspace(0.8, 1.2, model.n_groups))
    dofs = np.arange(0, model.n_dof, 5)
    return model, cu.normal_modes(exact, n_modes=4).at_dofs(dofs)


def relative(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


@pytest.mark.parametrize("assembly", ["auto", "elements", "columns", "adjoint"])
def test_sparse_path_equals_dense_path_on_a_small_truss(assembly):
    model, data = truss_case()
    L, R = dense_reference(model, data)
    system = cu.build_system(model, data, assembly=assembly)
    assert relative(system.matrix, L) < 1e-10
    assert relative(system.rhs, R) < 1e-10
    dense = np.linalg.lstsq(L, R, rcond=None)[0] + model.nominal
    assert relative(cu.solve(system).theta, dense) < 1e-10


@pytest.mark.parametrize("assembly", ["columns", "adjoint"])
def test_plain_matrices_take_the_column_forms_paper_problem_2(tam, assembly):
    data = tam.exact_modes(3)
    L, R = dense_reference(tam.model, data)
    system = cu.build_system(tam.model, data, assembly=assembly)
    assert relative(system.matrix, L) < 1e-10
    assert relative(system.rhs, R) < 1e-10


def test_auto_assembly_takes_the_ordering_with_fewer_solves(tam):
    model, data = truss_case(groups=3)  # r = 26 test DOFs, (p + 2) m = 20 solves: not < r / 2
    system = cu.build_system(model, data)
    assert system.reduction.transform is not None  # T formed, L from elements
    wide = cu.problems.space_truss(30, 1, 3)
    dofs = np.arange(0, wide.n_dof, 3)  # r = 120 > 2 (p + 2) m = 40
    data = cu.normal_modes(wide, n_modes=4).at_dofs(dofs)
    lazy = cu.build_system(wide, data)
    assert lazy.reduction.transform is None and lazy.reduction.condensation is not None
    elements = cu.build_system(wide, data, assembly="elements")
    assert relative(lazy.matrix, elements.matrix) < 1e-9
    assert lazy.reduction.dense_transform().shape == (wide.n_dof, dofs.size)
    assert cu.build_system(tam.model, tam.exact_modes(3)).reduction.transform is not None  # 24 > r / 2


@pytest.mark.parametrize("backend", available_backends())
def test_every_backend_gives_the_same_system(backend):
    model, data = truss_case()
    reference = cu.build_system(model, data, backend="superlu")
    system = cu.build_system(model, data, backend=backend)
    assert relative(system.matrix, reference.matrix) < 1e-10
    assert relative(system.rhs, reference.rhs) < 1e-10


def test_compact_group_storage_gives_the_same_model(monkeypatch):
    model, data = truss_case()
    monkeypatch.setattr(model_module, "COMPACT_GROUPS_LIMIT", 10)
    compact = cu.ParameterizedModel(model.mass, model.groups, model.nominal, names=model.names)
    assert all(sp.issparse(g) and g.format == "coo" for g in compact.groups)
    assert not compact.groups[0].data.flags.writeable
    assert abs(compact.stiffness() - model.stiffness()).max() == 0.0
    assert relative(cu.build_system(compact, data).matrix, cu.build_system(model, data).matrix) < 1e-12
    with pytest.raises(cu.ModelError, match="not symmetric"):
        cu.ParameterizedModel(model.mass, [sp.triu(model.groups[0]).tocoo()], [1.0])


def test_element_form_against_a_long_double_reference_on_a_slender_boom():
    """A 1000-bay boom (12,000 DOF) and its smooth lowest modes.

    With the same T, L evaluated in long double is the reference. Both forms
    lose digits to the elongations of smooth shapes; the K_j Psi-first form
    loses more, to the nodal forces of one group that nearly cancel (here 6e-11
    against 1.5e-9 of max|L|; on a 3,000-bay boom measured at every 120th
    DOF, 4e-11 against 1e-7).
    """
    model = cu.problems.space_truss(1000, 1, 6)
    modes = cu.normal_modes(model.with_nominal(np.linspace(0.9, 1.1, 6)), n_modes=4)
    data = modes.at_dofs(np.arange(0, model.n_dof, 61))
    system = cu.build_system(model, data, assembly="elements", check=False)
    wide = np.longdouble
    T = system.reduction.transform.astype(wide)
    psi = T @ data.shapes.astype(wide)
    blocks = []
    for B, k in model.deformations:
        B = sp.csr_array(B.astype(wide))
        blocks.append(((B @ T).T @ (k.astype(wide)[:, None] * (B @ psi))).ravel(order="F"))
    reference = np.column_stack(blocks)
    errors = {}
    for assembly in ("elements", "columns"):
        matrix = system.matrix if assembly == "elements" else cu.build_system(model, data, assembly=assembly).matrix
        errors[assembly] = float(np.abs(matrix - reference).max() / np.abs(reference).max())
    assert errors["elements"] < 1e-9
    assert errors["elements"] <= errors["columns"]


def test_element_assembly_without_storing_t_matches_the_formed_t(monkeypatch):
    """Issue 15, item 5: above TRANSFORM_BYTES_LIMIT the Guyan element assembly solves T a block at a time."""
    truss = cu.problems.space_truss(20, 2, 6, booms=2, tied=True)
    exact = truss.nominal * (1 + 0.1 * np.sin(np.arange(1, 7)))
    data = cu.normal_modes(truss.with_nominal(exact), n_modes=4).at_dofs(np.arange(0, truss.n_dof, 5))
    formed = cu.build_system(truss, data, assembly="elements")
    monkeypatch.setattr(build_module, "TRANSFORM_BYTES_LIMIT", 0)
    blocked = cu.build_system(truss, data, assembly="elements")
    assert formed.reduction.transform is not None and blocked.reduction.transform is None
    scale = np.abs(formed.matrix).max()
    np.testing.assert_allclose(blocked.matrix, formed.matrix, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(blocked.rhs, formed.rhs, rtol=0, atol=1e-12 * np.abs(formed.rhs).max())
