"""The scikit-fem adapter: one group per subdomain."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.errors import ModelError

skfem = pytest.importorskip("skfem")
from skfem.helpers import ddot, dot, sym_grad  # noqa: E402

from cvxupdate.fem import from_skfem  # noqa: E402


@skfem.BilinearForm
def unit_stiffness(u, v, w):
    return ddot(sym_grad(u), sym_grad(v))  # a simple elastic-like form for E = 1


@skfem.BilinearForm
def mass(u, v, w):
    return 1000.0 * dot(u, v)


@pytest.fixture(scope="module")
def plate():
    mesh = skfem.MeshTri.init_tensor(np.linspace(0.0, 1.0, 7), np.linspace(0.0, 0.3, 3))
    basis = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementTriP1()))
    centre = mesh.p[0, mesh.t].mean(axis=0)
    regions = {"a": centre < 0.4, "b": centre >= 0.4}
    clamped = basis.get_dofs(lambda x: np.isclose(x[0], 0.0)).all()
    return basis, regions, clamped


def test_groups_sum_to_the_whole_assembly(plate):
    basis, regions, clamped = plate
    model = from_skfem(basis, unit_stiffness, mass, regions, {"a": 3.0, "b": 5.0}, constrained=clamped)
    keep = cu.elements.free_dofs(basis.N, clamped)
    whole = skfem.asm(unit_stiffness, basis).tocsr()[keep][:, keep]
    assert abs(model.groups[0] + model.groups[1] - whole).max() < 1e-12 * abs(whole).max()
    assert model.n_dof == basis.N - len(clamped)
    # Elements left out go to the fixed part with the value of others=.
    partial = from_skfem(basis, unit_stiffness, mass, {"a": regions["a"]}, {"a": 3.0}, others=5.0, constrained=clamped)
    assert abs(partial.stiffness() - model.stiffness()).max() < 1e-9 * abs(whole).max()


def test_update_from_every_dof_recovers_the_subdomain_values(plate):
    basis, regions, clamped = plate
    model = from_skfem(basis, unit_stiffness, mass, regions, {"a": 1.0, "b": 1.0}, constrained=clamped)
    truth = [0.8, 1.1]
    measured = cu.normal_modes(model.with_nominal(truth), n_modes=2)
    assert np.allclose(cu.update(model, measured).theta, truth, rtol=1e-8)


def test_adapter_errors(plate):
    basis, regions, _ = plate
    with pytest.raises(ModelError, match="in no subdomain"):
        from_skfem(basis, unit_stiffness, mass, {"a": regions["a"]}, {"a": 1.0})
    with pytest.raises(ModelError, match="shares elements"):
        from_skfem(basis, unit_stiffness, mass, {"a": regions["a"], "b": np.ones_like(regions["a"])}, {"a": 1, "b": 1})
    with pytest.raises(ModelError, match="no subdomain 'left'"):
        from_skfem(basis, unit_stiffness, mass, {"a": "left"}, {"a": 1.0})
    with pytest.raises(ModelError, match="mismatched"):
        from_skfem(basis, unit_stiffness, mass, regions, {"a": 1.0})
