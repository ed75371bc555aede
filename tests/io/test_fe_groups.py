"""groups_from_elements and groups_from_sets: per-element matrices with a group map, per-set matrices."""

import numpy as np
import pytest
import scipy.sparse as sp

from cvxupdate.errors import ModelError
from cvxupdate.io import DofLabels, LabelledMatrix, groups_from_elements, groups_from_sets

SPRING = np.array([[1.0, -1.0], [-1.0, 1.0]])


def spring(a, b, k):
    """An axial spring of constant k between nodes a and b along x, labelled by its own DOFs."""
    return LabelledMatrix(sp.csr_array(k * SPRING), DofLabels([a, b], [1, 1]), f"spring {a}-{b}")


def chain():
    labels = DofLabels([1, 2, 3, 4], [1, 1, 1, 1])
    mass = LabelledMatrix(sp.csr_array(np.eye(4)), labels, "M")
    elements = {10: spring(1, 2, 3.0), 11: spring(2, 3, 3.0), 12: spring(3, 4, 5.0), 13: spring(1, 4, 7.0)}
    return labels, mass, elements


def test_elements_summed_by_group_and_the_rest_fixed():
    labels, mass, elements = chain()
    built = groups_from_elements(mass, elements, {10: "soft", 11: "soft", 12: "hard"}, {"soft": 3.0, "hard": 5.0})
    model = built.model
    assert model.names == ("soft", "hard") and built.no_effect == ()
    total = sum(e.align(labels) for e in elements.values())
    assert abs(model.stiffness() - total).max() == 0  # the assembled total
    assert model.groups[0].toarray()[1, 1] == 2.0  # two unit springs meet at node 2
    assert model.fixed.toarray()[0, 3] == -7.0  # element 13 is in no group


def test_sets_with_a_total():
    labels, mass, elements = chain()
    sets = {"a": elements[10], "b": elements[12]}  # each at its nominal constant
    total = LabelledMatrix(sum(e.align(labels) for e in elements.values()), labels, "K")
    built = groups_from_sets(mass, sets, {"a": 3.0, "b": 5.0}, total=total)
    assert abs(built.model.stiffness() - total.matrix).max() <= 1e-15
    assert built.model.fixed.nnz == 8 and built.model.fixed.toarray()[0, 3] == -7.0  # springs 11 and 13


def test_element_and_set_errors():
    _, mass, elements = chain()
    with pytest.raises(ModelError, match=r"group_of names element\(s\) \[99\]"):
        groups_from_elements(mass, elements, {99: "x"})
    bad = {10: LabelledMatrix(sp.csr_array(-SPRING), DofLabels([1, 2], [1, 1]), "negative")}
    with pytest.raises(ModelError, match=r"group 'x': the matrix is not positive semidefinite"):
        groups_from_elements(mass, bad, {10: "x"})
    outside = {10: spring(1, 9, 1.0)}
    with pytest.raises(ModelError, match=r"element 10: DOF\(s\) \['9:1'\] are not DOFs of the model"):
        groups_from_elements(mass, outside, {10: "x"})
    with pytest.raises(ModelError, match=r"theta0: give one value per group \['a'\]; missing \[\], unknown \['b'\]"):
        groups_from_sets(mass, {"a": elements[10]}, {"a": 1.0, "b": 2.0})
    zero = LabelledMatrix(sp.csr_array((2, 2)), DofLabels([1, 2], [1, 1]), "zero")
    built = groups_from_sets(mass, {"a": elements[10], "empty": zero})
    assert built.no_effect == ("empty",) and built.model.names == ("a",)
