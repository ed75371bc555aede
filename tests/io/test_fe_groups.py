"""groups_from_elements and groups_from_sets: per-element matrices with a group map, per-set matrices."""

import numpy as np
import pytest
import scipy.sparse as sp

import cvxupdate.io._problem_export as problem_export
from cvxupdate.errors import ModelError, ProblemFileError
from cvxupdate.io import (
    DofLabels,
    FEMatrices,
    FEModel,
    LabelledMatrix,
    groups_from_differences,
    groups_from_elements,
    groups_from_sets,
    load_problem,
)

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


def test_constrained_dofs_of_elements_are_dropped():
    labels, _, elements = chain()
    free = DofLabels([2, 3, 4], [1, 1, 1])  # node 1 fixed: removed from the model, as ANSYS .full does
    free_mass = LabelledMatrix(sp.csr_array(np.eye(3)), free, "M")
    group_of = {10: "a", 11: "a", 12: "b", 13: "b"}
    with pytest.raises(ModelError, match=r"element 10: DOF\(s\) \['1:1'\] are not DOFs of the model"):
        groups_from_elements(free_mass, elements, group_of)
    built = groups_from_elements(free_mass, elements, group_of, constrained=DofLabels([1], [1]))
    total = sum(e.align(labels) for e in elements.values()).toarray()[1:, 1:]
    assert np.array_equal(built.model.stiffness().toarray(), total)


def test_problem_file_groups_by_element_archive(tmp_path, monkeypatch):
    # The ANSYS path of a problem file ([model] elements, archive, group_by) with the .emat and .cdb
    # readers replaced by the chain's elements: the files themselves need the `ansys` extra.
    labels, _, elements = chain()
    total = sum(e.align(labels) for e in elements.values())
    lines = [
        f"{labels.nodes[i]},1, {labels.nodes[j]},1, {float(v)!r}"
        for i, j, v in zip(*sp.find(sp.tril(total)), strict=True)
    ]
    (tmp_path / "K.mtx").write_text("\n".join(lines) + "\n")
    (tmp_path / "M.mtx").write_text("1,1, 1,1, 1.0\n2,1, 2,1, 1.0\n3,1, 3,1, 1.0\n4,1, 4,1, 1.0\n")
    (tmp_path / "modes.csv").write_text("frequency_hz,0.5\n2:1,1.0\n3:1,-1.0\n")
    monkeypatch.setattr(problem_export, "read_ansys_emat", lambda path: elements)
    groups = {10: "material 1", 11: "material 1", 12: "material 2", 13: "material 3"}
    monkeypatch.setattr(problem_export, "ansys_element_groups", lambda path, by: groups)
    toml = tmp_path / "problem.toml"
    toml.write_text(
        '[model]\nexport = "K.mtx"\nmass = "M.mtx"\nelements = "file.emat"\narchive = "model.cdb"\n'
        'group_by = "material"\n[[model.group]]\nname = "material 1"\nnominal = 3.0\n'
        '[[model.group]]\nname = "material 2"\nnominal = 5.0\n[data]\nmodes = "modes.csv"\n'
    )
    problem = load_problem(toml)
    assert problem.model.names == ("material 1", "material 2")
    assert abs(problem.model.stiffness() - total).max() == 0
    assert problem.model.fixed.toarray()[0, 3] == -7.0  # material 3 is not a group: fixed
    toml.write_text(toml.read_text().replace('name = "material 2"', 'name = "steel"'))
    with pytest.raises(ProblemFileError, match=r"group\(s\) \['steel'\] are not material groups of model.cdb"):
        load_problem(toml)


def test_record_types_check_their_fields():
    labels = DofLabels([1, 2], [1, 1])
    with pytest.raises(ModelError, match=r"^LabelledMatrix: labels must be DofLabels, got \[1, 2\]"):
        LabelledMatrix(sp.csr_array(SPRING), [1, 2])
    with pytest.raises(ModelError, match=r"^k.mtx: matrix has shape \(3, 3\), expected \(2, 2\)"):
        LabelledMatrix(sp.csr_array(np.eye(3)), labels, "k.mtx")
    with pytest.raises(ModelError, match=r"^k.mtx: matrix contains NaN or inf"):
        LabelledMatrix(sp.csr_array(np.full((2, 2), np.nan)), labels, "k.mtx")
    with pytest.raises(ModelError, match=r"^LabelledMatrix: source must be a string"):
        LabelledMatrix(sp.csr_array(SPRING), labels, 3)
    with pytest.raises(ModelError, match=r"^run: mass has shape \(1, 1\)"):
        FEMatrices(sp.csr_array(SPRING), sp.csr_array(np.eye(1)), labels, "run")
    with pytest.raises(ModelError, match=r"^run: constrained must be DofLabels"):
        FEMatrices(sp.csr_array(SPRING), None, labels, "run", constrained="1:1")
    model = groups_from_sets(chain()[1], {"a": chain()[2][10]}).model
    with pytest.raises(ModelError, match=r"^FEModel: 2 DOF labels for a model of 4 DOFs"):
        FEModel(model, labels)
    with pytest.raises(ModelError, match=r"^FEModel: model must be a ParameterizedModel"):
        FEModel(np.eye(4), chain()[0])


def test_group_builders_refuse_what_is_not_an_export():
    _, mass, elements = chain()
    with pytest.raises(ModelError, match=r"^mass must be a LabelledMatrix \(what the readers"):
        groups_from_sets(np.eye(4), {"a": elements[10]})
    with pytest.raises(ModelError, match=r"^sets\['a'\] must be a LabelledMatrix"):
        groups_from_sets(mass, {"a": np.eye(4)})
    with pytest.raises(ModelError, match=r"^labels must be DofLabels or None"):
        groups_from_sets(mass, {"a": elements[10]}, labels=[1, 2, 3, 4])
    with pytest.raises(ModelError, match=r"^elements must be a non-empty mapping"):
        groups_from_elements(mass, [elements[10]], {10: "a"})
    with pytest.raises(ModelError, match=r"^group_of must map element ids \(integers\) to group names"):
        groups_from_elements(mass, elements, {10: 1})
    with pytest.raises(ModelError, match=r"^nominal must be a FEMatrices"):
        groups_from_differences(mass, {"a": elements[10]}, 2.0)
    with pytest.raises(ModelError, match=r"theta0 of group 'a' is an integer of 401 digits, too large"):
        groups_from_sets(mass, {"a": elements[10]}, {"a": 10**400})


def test_a_theta0_that_overflows_the_group_matrix_is_refused():
    _, mass, elements = chain()
    with pytest.raises(ModelError, match=r"set 'a': dividing its matrix .* by theta0 = 1e-310 leaves no finite"):
        groups_from_sets(mass, {"a": elements[10]}, {"a": 1e-310})


def test_building_groups_does_not_change_the_exports():
    _, mass, elements = chain()
    before = {e: m.matrix.toarray() for e, m in elements.items()}
    groups_from_elements(mass, elements, {10: "soft", 11: "soft", 12: "hard"})
    assert all(np.array_equal(elements[e].matrix.toarray(), before[e]) for e in elements)
