"""Abaqus *MATRIX OUTPUT files (MATRIX INPUT, LABELS and COORDINATE forms) and the .mtx ambiguity.

No Abaqus-written file with a licence that allows copying was found, so the files are written
here in the exact formats of the Abaqus documentation ("Generating matrices", *MATRIX OUTPUT):
``node, dof, node, dof, value`` lines (one triangle) and ``row, column, value`` lines, from the
CalculiX truss, whose eigenvalues CalculiX printed (the second route).
"""

import numpy as np
import pytest
import scipy.io
import scipy.linalg

from cvxupdate.errors import ModelError
from cvxupdate.io import (
    LabelledMatrix,
    groups_from_differences,
    groups_from_sets,
    load_problem,
    read_abaqus_matrix,
    read_calculix,
    read_export,
    read_matrix,
)
from tests.io.test_calculix import EXPORT, SETS, THETA0, ccx_eigenvalues


def write_abaqus(path, matrix, labels, form="MATRIX INPUT", instance=None):
    """Write the lower triangle as Abaqus does: one entry per line, comments starting with '**'."""
    coo = matrix.tocoo()
    lines = [f"** ASSEMBLED {form} WRITTEN BY THE TESTS"]
    for i, j, v in sorted(zip(coo.row.tolist(), coo.col.tolist(), coo.data.tolist(), strict=True)):
        if j > i or v == 0:
            continue
        if form == "COORDINATE":
            lines.append(f"{i + 1} {j + 1}  {v:.15e}")
        else:
            ni, nj = labels.nodes[i], labels.nodes[j]
            if instance:
                ni, nj = f"{instance}.{ni}", f"{instance}.{nj}"
            lines.append(f"{ni},{labels.components[i]}, {nj},{labels.components[j]}, {v:.15e}")
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def truss():
    return read_calculix(EXPORT / "nominal")


@pytest.mark.parametrize(("form", "instance"), [("MATRIX INPUT", None), ("LABELS", "Truss-1"), ("COORDINATE", None)])
def test_round_trip_keeps_calculix_eigenvalues(tmp_path, truss, form, instance):
    k_file = write_abaqus(tmp_path / "job_STIF1.mtx", truss.stiffness, truss.labels, form, instance)
    m_file = write_abaqus(tmp_path / "job_MASS1.mtx", truss.mass, truss.labels, form, instance)
    k, m = read_abaqus_matrix(k_file), read_abaqus_matrix(m_file)
    if form == "COORDINATE":  # equation numbers: the labels are equation:1
        assert [k.labels.name(d) for d in (0, 24)] == ["1:1", "25:1"]
        k_matrix, m_matrix = k.matrix.toarray(), m.matrix.toarray()
    else:
        k_matrix, m_matrix = k.align(truss.labels).toarray(), m.align(truss.labels).toarray()
    np.testing.assert_allclose(k_matrix, truss.stiffness.toarray(), rtol=1e-15)
    computed = scipy.linalg.eigh(k_matrix, m_matrix, eigvals_only=True)
    np.testing.assert_allclose(computed[:5], ccx_eigenvalues(EXPORT / "frequency.dat"), rtol=1e-6)


def test_mtx_is_sniffed_and_format_is_explicit(tmp_path, truss):
    abaqus = write_abaqus(tmp_path / "job_STIF1.mtx", truss.stiffness, truss.labels)
    scipy.io.mmwrite(tmp_path / "K.mtx", truss.stiffness)
    by_suffix = read_matrix(abaqus)  # no %%MatrixMarket banner: Abaqus
    assert by_suffix.shape == (25, 25)
    assert abs(read_matrix(tmp_path / "K.mtx") - truss.stiffness).max() == 0
    assert abs(read_matrix(abaqus, format="abaqus") - by_suffix).max() == 0
    with pytest.raises(ModelError, match="not a readable Matrix Market file"):
        read_matrix(abaqus, "[model] mass", format="matrix-market")
    with pytest.raises(ModelError, match=r"unknown format 'abaqus-binary'"):
        read_matrix(abaqus, format="abaqus-binary")
    assert isinstance(read_export(abaqus), LabelledMatrix)
    with pytest.raises(ModelError, match="not an FE export"):
        read_export(tmp_path / "K.mtx")


def test_abaqus_errors_name_the_line(tmp_path):
    cases = {
        "1,1, 1,1, 2.0\n1,1, 1, 3.0\n": r"line 2: 4 values, the first line has 5",
        "1,1, 1,1, 2.0\n1,x, 1,1, 3.0\n": r"line 2: '1 x 1 1 3.0' is not node, DOF, node, DOF, value",
        "** header\n1,1, 1,7, 2.0\n": r"line 2: DOF outside 1-6",
        "A-1.1,1, A-1.1,1, 2.0\nB-1.1,1, B-1.1,1, 2.0\n": r"line 2: nodes of part instances \['A-1', 'B-1'\]",
        "1,1, 1,2, 2.0\n1,2, 1,1, 3.0\n": r"both triangles are given and they differ",
        "** only a comment\n": r"holds no matrix entry",
        "1,1, 1,1, 2.0, 5\n": r"line 1: 6 values; Abaqus writes 5",
    }
    for number, (text, message) in enumerate(cases.items()):
        path = tmp_path / f"bad{number}.mtx"
        path.write_text(text)
        with pytest.raises(ModelError, match=message) as info:
            read_abaqus_matrix(path)
        assert str(info.value).startswith(str(path))


def test_per_set_matrices_give_the_differencing_model(tmp_path, truss):
    # Abaqus's *MATRIX GENERATE, ELSET=name: each set's stiffness at its nominal property, which
    # is theta0_j K_j of the CalculiX differencing; the whole model's K is the total.
    nominal = groups_from_differences(
        truss, {n: read_calculix(EXPORT / n, mass=False) for n in SETS}, 2.0, theta0=THETA0
    ).model
    files = {}
    for j, name in enumerate(SETS):
        files[name] = write_abaqus(tmp_path / f"job_STIF_{name}.mtx", THETA0[name] * nominal.groups[j], truss.labels)
    write_abaqus(tmp_path / "job_STIF1.mtx", truss.stiffness, truss.labels)
    write_abaqus(tmp_path / "job_MASS1.mtx", truss.mass, truss.labels)
    sets = {name: read_abaqus_matrix(path) for name, path in files.items()}
    built = groups_from_sets(read_abaqus_matrix(tmp_path / "job_MASS1.mtx"), sets, THETA0,
                             total=read_abaqus_matrix(tmp_path / "job_STIF1.mtx"))  # fmt: skip
    labels = built.labels
    for j in range(3):
        expected = LabelledMatrix(nominal.groups[j].tocsr(), truss.labels).align(labels)
        assert abs(built.model.groups[j] - expected).max() <= 1e-14
    assert built.model.fixed.nnz == 0
    toml = tmp_path / "problem.toml"
    groups = "".join(
        f'[[model.group]]\nname = "{n}"\nmatrix = "job_STIF_{n}.mtx"\nnominal = {THETA0[n]}\n' for n in SETS
    )
    (tmp_path / "modes.csv").write_text("frequency_hz,36.3\n2:y,1.0\n3:y,1.5\n")
    toml.write_text(f'[model]\nexport = "job_STIF1.mtx"\nmass = "job_MASS1.mtx"\nformat = "abaqus"\n{groups}'
                    '[data]\nmodes = "modes.csv"\n')  # fmt: skip
    problem = load_problem(toml)
    assert problem.model.names == SETS and problem.labels is not None
    assert abs(problem.model.stiffness() - built.model.stiffness()).max() <= 1e-14 * abs(truss.stiffness).max()
