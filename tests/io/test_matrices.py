"""Matrices from Matrix Market and .npz (dense and sparse) files; DOF labels. OP4: tests/io/test_nastran.py."""

import numpy as np
import pytest
import scipy.io
import scipy.sparse as sp

from cvxupdate.errors import DataError, ModelError
from cvxupdate.io import DofLabels, parse_label, read_labels, read_matrix

A = np.array([[4.0, -1.0, 0.0], [-1.0, 4.0, -2.5], [0.0, -2.5, 3.0]])


def test_matrix_market_general_and_symmetric(tmp_path):
    scipy.io.mmwrite(tmp_path / "a.mtx", sp.coo_array(A))
    scipy.io.mmwrite(tmp_path / "s.mtx", sp.coo_array(A), symmetry="symmetric")
    scipy.io.mmwrite(tmp_path / "d.mtx", A)  # dense "array" format
    for name in ("a.mtx", "s.mtx", "d.mtx"):
        matrix = read_matrix(tmp_path / name)
        assert isinstance(matrix, sp.csr_array) and matrix.dtype == np.float64
        assert np.array_equal(matrix.toarray(), A)


def test_npz_dense_named_and_scipy_sparse(tmp_path):
    np.savez(tmp_path / "one.npz", A)
    np.savez(tmp_path / "many.npz", M=np.eye(3), K=A)
    sp.save_npz(tmp_path / "sparse.npz", sp.csr_array(A))
    assert np.array_equal(read_matrix(tmp_path / "one.npz").toarray(), A)
    assert np.array_equal(read_matrix(f"{tmp_path / 'many.npz'}#K").toarray(), A)
    assert np.array_equal(read_matrix(tmp_path / "sparse.npz").toarray(), A)
    with pytest.raises(ModelError, match=r"holds \['M', 'K'\]; name one as 'many.npz#KEY'"):
        read_matrix(tmp_path / "many.npz", "[model] mass")
    with pytest.raises(
        ModelError, match=r"\[model\] mass \(.*many.npz#X\): no matrix 'X' in the file; it holds \['M', 'K'\]"
    ):
        read_matrix(f"{tmp_path / 'many.npz'}#X", "[model] mass")


def test_matrix_errors_name_the_field_and_file(tmp_path):
    np.savez(tmp_path / "vector.npz", np.ones(3))
    np.savez(tmp_path / "complex.npz", A + 1j)
    (tmp_path / "junk.mtx").write_text("not a matrix market file\n")
    cases = [
        ("vector.npz", "expected a 2-D matrix"),
        ("complex.npz", "complex"),
        ("junk.mtx", "not a readable Matrix Market file"),
        ("absent.mtx", "no such file"),
    ]
    for name, message in cases:
        with pytest.raises(ModelError, match=message) as info:
            read_matrix(tmp_path / name, "groups[0]")
        assert str(info.value).startswith(f"groups[0] ({tmp_path / name}")


def test_labels_parse_and_read(tmp_path):
    assert parse_label("12:3") == (12, 3)
    assert parse_label("12:rz") == (12, 6)
    assert parse_label([7, "y"]) == (7, 2)
    for bad in ("12", "12:7", "a:1", [1.5, 1], 12):
        with pytest.raises(DataError):
            parse_label(bad)
    (tmp_path / "dofs.csv").write_text("node,component\n1,x\n1,y\n2,1\n2,2\n")
    labels = read_labels(tmp_path / "dofs.csv", 4)
    assert labels.index(["2:y", "1:1"]).tolist() == [3, 0]
    with pytest.raises(ModelError, match="4 DOF labels for a model with 5 DOFs"):
        read_labels(tmp_path / "dofs.csv", 5)
    (tmp_path / "twice.csv").write_text("1,1\n1,1\n")
    with pytest.raises(ModelError, match="1:1 labels both DOF 0 and DOF 1"):
        read_labels(tmp_path / "twice.csv")
    with pytest.raises(DataError, match=r"no model DOF has the label\(s\) \['3:1'\]"):
        DofLabels.grid(2, (1, 2), node_ids=[1, 2]).index(["3:1"])
