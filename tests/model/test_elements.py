"""The element builder against the paper's Table 3 and against hand-computed bars."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.elements import Bar, Spring, assemble, free_dofs

# Table 3: nonzero upper-triangular coefficients of the unit submatrices, 1-based.
TABLE_3 = {
    "k1": {(2, 2): 1.0, (3, 3): 1.0, (6, 6): 1.0, (7, 7): 1.0},
    "k2": {(2, 2): 1.0, (2, 3): -1.0, (3, 3): 1.0, (6, 6): 1.0, (6, 7): -1.0, (7, 7): 1.0},
    "k3": {(4, 4): 1.0, (5, 5): 1.0},
    "k4": {(3, 3): 1.0, (3, 5): -1.0, (4, 4): 2.0, (4, 5): -1.0, (4, 6): -1.0, (5, 5): 2.0, (6, 6): 1.0},
    "k5": {(1, 1): 1.0, (1, 2): -1.0, (2, 2): 1.0, (7, 7): 1.0, (7, 8): -1.0, (8, 8): 1.0},
    "k6": {(6, 6): 1.0, (6, 8): -1.0, (8, 8): 1.0},
}


def test_builder_reproduces_table_3(kabe):
    for name, group in zip(kabe.model.names, kabe.model.groups, strict=True):
        expected = np.zeros((8, 8))
        for (i, j), value in TABLE_3[name].items():
            expected[i - 1, j - 1] = expected[j - 1, i - 1] = value
        np.testing.assert_array_equal(group.toarray(), expected, err_msg=name)


def test_builder_masses_and_fixed_part(kabe):
    np.testing.assert_array_equal(kabe.model.mass.diagonal(), [0.001, 1, 1, 1, 1, 1, 1, 0.002])
    assert kabe.model.fixed.nnz == 0


def test_fixed_elements_and_scale():
    model = assemble(
        [Spring("k", 0, 1, scale=2.0), Spring(None, 1, scale=7.0)],
        masses=[1.0, 1.0],
        nominal={"k": 3.0},
    )
    np.testing.assert_array_equal(model.stiffness().toarray(), [[6.0, -6.0], [-6.0, 13.0]])
    np.testing.assert_array_equal(model.fixed.toarray(), [[0, 0], [0, 7.0]])


def test_2d_bar_matches_hand_formula():
    # Bar from (0, 0) to (3, 4): L = 5, c = (0.6, 0.8).
    model = assemble([Bar("ea", 0, 1)], masses=np.ones(4), nominal={"ea": 10.0}, coordinates=[[0, 0], [3, 4]])
    c = np.array([0.6, 0.8])
    block = np.outer(c, c) / 5.0
    expected = 10.0 * np.block([[block, -block], [-block, block]])
    np.testing.assert_allclose(model.stiffness().toarray(), expected, rtol=1e-14)


def test_1d_bar_is_a_spring():
    model = assemble([Bar("ea", 0, 1, scale=2.0)], masses=[1.0, 1.0], nominal={"ea": 3.0}, coordinates=[0.0, 4.0])
    np.testing.assert_allclose(model.stiffness().toarray(), [[1.5, -1.5], [-1.5, 1.5]])


def test_space_truss_group_without_free_dofs_is_refused():
    nodes = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.3, 0.3, 1.0]]
    bars = [Bar("base", 0, 1), Bar("leg", 0, 3), Bar("leg", 1, 3), Bar("leg", 2, 3)]
    with pytest.raises(cu.ModelError, match="base"):
        assemble(
            bars,
            masses=np.ones(12),
            nominal={"base": 1.0, "leg": 1.0},
            coordinates=nodes,
            constrained=range(9),
        )


def tower(top=(1.0, 1.0, 3.0), middle=(1.0, 1.0, 1.5)):
    """A small space truss: four pinned base nodes, a middle node on four legs, a top node."""
    nodes = np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0], [2, 2, 0], middle, top], dtype=float)
    bars = [Bar("leg", a, 4) for a in range(4)] + [Bar("mast", 4, 5)] + [Bar("stay", a, 5) for a in range(4)]
    return assemble(
        bars,
        masses=np.ones(18),
        nominal={"leg": 1.0, "mast": 1.0, "stay": 1.0},
        coordinates=nodes,
        constrained=range(12),
    )


def test_space_truss_recovers_exact_parameters():
    model = tower(top=(1.2, 0.9, 3.0), middle=(0.8, 1.1, 1.5))
    assert model.n_dof == 6 and model.names == ("leg", "mast", "stay")
    exact = model.with_nominal([2.0, 0.5, 1.3])
    res = cu.update(model, cu.normal_modes(exact, n_modes=2))
    np.testing.assert_allclose(res.theta, [2.0, 0.5, 1.3], rtol=1e-9)


def test_symmetric_tower_sway_modes_do_not_see_the_legs():
    """The two lowest modes of the symmetric tower sway the top node alone: legs and mast are unseen."""
    model = tower()
    data = cu.normal_modes(model.with_nominal([2.0, 0.5, 1.3]), n_modes=2)
    with pytest.raises(cu.IdentifiabilityError, match=r"\['leg', 'mast'\]"):
        cu.update(model, data)


def test_free_dofs():
    np.testing.assert_array_equal(free_dofs(5, [0, 3]), [1, 2, 4])
    with pytest.raises(cu.ModelError, match="out of range"):
        free_dofs(3, [5])
    with pytest.raises(cu.ModelError, match="whole-number"):
        free_dofs(3, [1.7])


def test_builder_input_types():
    with pytest.raises(cu.ModelError, match="nominal must map"):
        assemble([Spring("k", 0)], masses=[1.0], nominal=[1.0])
    with pytest.raises(cu.ModelError, match="masses must be a vector"):
        assemble([Spring("k", 0)], masses=["heavy"], nominal={"k": 1.0})


@pytest.mark.parametrize(
    "elements, kwargs, match",
    [
        ([Spring("x", 0)], {}, "not in nominal"),
        ([Spring("k", 0, 9)], {}, "DOF 9"),
        ([Spring("k", 1, 1)], {}, "itself"),
        ([Bar("k", 0, 1)], {}, "coordinates"),
        ([Bar("k", 0, 1)], {"coordinates": [[0.0], [0.0]]}, "zero length"),
        ([Bar("k", 0, 5)], {"coordinates": [[0.0], [1.0]]}, "node 5"),
        ([Spring("k", 0)], {"coordinates": [[0.0, 0.0]] * 3}, "coordinates give"),
        ([Spring("k", 0.5, 1)], {}, "DOF 0.5 is not valid"),
        ([Spring("k", True)], {}, "DOF True is not valid"),
        ([Spring("k", "0")], {}, "DOF '0' is not valid"),
        ([Bar("k", 0, 1.5)], {"coordinates": [[0.0], [1.0]]}, "node 1.5 is not valid"),
        ([Spring("k", 0, scale="big")], {}, "non-numeric scale"),
        (["spring"], {}, "expected Spring, Bar"),
        ([Spring("k", 0)], {"coordinates": [["a"], ["b"]]}, "coordinates must be a real"),
    ],
)
def test_builder_errors(elements, kwargs, match):
    with pytest.raises(cu.ModelError, match=match):
        assemble(elements, masses=[1.0, 1.0], nominal={"k": 1.0}, **kwargs)


def test_custom_element_follows_the_protocol():
    """Any object with group, scale and deformation() assembles like the built-in ones."""
    from dataclasses import dataclass

    from cvxupdate.elements import Deformation

    @dataclass(frozen=True)
    class Shear:
        group: str
        scale: float = 1.0

        def deformation(self, points, n_dof, label):
            return Deformation(np.array([0, 1]), np.array([[2.0, -2.0]]), np.array([0.5]))

    model = assemble([Shear("g")], masses=[1.0, 1.0], nominal={"g": 3.0})
    np.testing.assert_allclose(model.stiffness().toarray(), 3.0 * 2.0 * np.array([[1.0, -1.0], [-1.0, 1.0]]))
