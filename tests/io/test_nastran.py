"""Nastran OP4 and DMIG punch files through pyyeti, on files Nastran wrote and on round trips."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.linalg

from cvxupdate.errors import ModelError
from cvxupdate.io import read_calculix, read_dmig, read_export, read_matrix
from tests.io.test_calculix import EXPORT, ROOT, ccx_eigenvalues

with np.printoptions():  # importing pyyeti.nastran sets numpy's printing to legacy="1.13" for everyone
    from pyyeti.nastran import bulk, op4

DATA = Path(__file__).parent / "data" / "nastran"

#: NX Nastran's eigenvalues of outboard.dat, "R E A L   E I G E N V A L U E S" in pyyeti's
#: tests/nas2cam_extseout/outboard.out: the 16 fixed-boundary modes (page 28, before augmentation)
#: and the 6 residual vectors (page 29), printed to 7 digits.
NASTRAN_EIGENVALUES = [
    1.074802e2, 1.075125e2, 1.106644e2, 1.107203e2, 1.948479e3, 1.948513e3, 4.701400e3, 4.702955e3,
    7.722058e3, 7.728621e3, 2.494068e4, 2.495103e4, 7.021386e4, 7.028270e4, 8.615690e4, 8.681761e4,
    1.888997e5, 3.022868e5, 4.851215e5, 7.653503e5, 9.148244e5, 8.818442e6,
]  # fmt: skip


def test_op4_written_by_nastran():
    k = read_matrix(f"{DATA / 'outboard.op4'}#KXX").toarray()
    m = read_matrix(f"{DATA / 'outboard.op4'}#mxx").toarray()  # names match without case
    assert k.shape == m.shape == (46, 46)
    assert np.abs(k - k.T).max() <= 1e-12 * np.abs(k).max()
    # Craig-Bampton: the modal block (DOFs 24-45) is diag(eigenvalues) over unit modal mass.
    np.testing.assert_allclose(np.diag(m)[24:], 1.0, rtol=1e-12)
    # KXX holds the eigenvalues rounded to 4-5 digits, against Nastran's 7 printed ones (6e-4 at most).
    np.testing.assert_allclose(np.diag(k)[24:], NASTRAN_EIGENVALUES, rtol=6e-4)
    with pytest.raises(ModelError, match=r"the OP4 file holds \['KXX', 'MXX', .*name one as 'outboard.op4#NAME'"):
        read_matrix(DATA / "outboard.op4")
    with pytest.raises(ModelError, match=r"no matrix 'KAAX' in the file"):
        read_matrix(f"{DATA / 'outboard.op4'}#KAAX")


@pytest.mark.parametrize("binary", [True, False])
def test_op4_round_trip_keeps_calculix_eigenvalues(tmp_path, binary):
    export = read_calculix(EXPORT / "nominal")
    k, m = export.stiffness.toarray(), export.mass.toarray()
    op4.write(tmp_path / "truss.op4", ["KAAX", "MAAX"], [k, m], binary=binary)
    k_read = read_matrix(f"{tmp_path / 'truss.op4'}#KAAX").toarray()
    m_read = read_matrix(f"{tmp_path / 'truss.op4'}#MAAX").toarray()
    assert np.array_equal(k_read, k) and np.array_equal(m_read, m)  # 16 digits either way
    computed = scipy.linalg.eigh(k_read, m_read, eigvals_only=True)
    np.testing.assert_allclose(computed[:5], ccx_eigenvalues(EXPORT / "frequency.dat"), rtol=1e-6)


def test_dmig_written_by_nastran():
    read = read_dmig(DATA / "ident.pch")
    assert np.array_equal(read.matrix.toarray(), np.eye(21))
    names = [read.labels.name(d) for d in range(21)]
    assert names[:7] == ["1:1", "1:2", "1:3", "1:4", "1:5", "1:6", "2:1"]
    assert names[-3:] == ["10:1", "11:1", "12:1"]  # scalar points: Nastran's component 0
    assert read_export(DATA / "ident.pch", key="IDENT").source.endswith("ident.pch#IDENT")


def test_dmig_round_trip_keeps_labels_and_calculix_eigenvalues(tmp_path):
    export = read_calculix(EXPORT / "nominal")
    index = pd.MultiIndex.from_arrays([export.labels.nodes, export.labels.components], names=["id", "dof"])
    with (tmp_path / "truss.pch").open("w") as handle:
        bulk.wtdmig(handle, {"KAAX": pd.DataFrame(export.stiffness.toarray(), index, index),
                             "MAAX": pd.DataFrame(export.mass.toarray(), index, index)})  # fmt: skip
    k = read_dmig(tmp_path / "truss.pch", "KAAX")
    m = read_dmig(tmp_path / "truss.pch", "MAAX")
    assert [k.labels.name(d) for d in range(25)] == [export.labels.name(d) for d in range(25)]
    np.testing.assert_allclose(k.matrix.toarray(), export.stiffness.toarray(), rtol=1e-15)
    computed = scipy.linalg.eigh(k.matrix.toarray(), m.align(k.labels).toarray(), eigvals_only=True)
    np.testing.assert_allclose(computed[:5], ccx_eigenvalues(EXPORT / "frequency.dat"), rtol=1e-6)
    assert abs(read_matrix(f"{tmp_path / 'truss.pch'}#KAAX") - k.matrix).max() == 0
    with pytest.raises(ModelError, match=r"holds DMIG \['KAAX', 'MAAX'\]; name one as 'truss.pch#NAME'"):
        read_dmig(tmp_path / "truss.pch")
    with pytest.raises(ModelError, match=r"no DMIG 'KGG' in the file; it holds \['KAAX', 'MAAX'\]"):
        read_dmig(tmp_path / "truss.pch", "KGG")


def test_reading_does_not_change_numpy_printing():
    # In a fresh interpreter: here the test module has imported pyyeti already.
    code = (
        "import numpy as np; before = np.get_printoptions(); from cvxupdate.io import read_dmig; "
        f"read_dmig({str(DATA / 'ident.pch')!r}); assert np.get_printoptions() == before, np.get_printoptions()"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})  # fmt: skip
    assert done.returncode == 0, done.stderr


def test_nastran_errors(tmp_path, monkeypatch):
    (tmp_path / "junk.op4").write_bytes(b"\x00\x01junk")
    with pytest.raises(ModelError, match=r"junk.op4.*not a readable OP4 file"):
        read_matrix(tmp_path / "junk.op4")
    with pytest.raises(ModelError, match="no such file"):
        read_dmig(tmp_path / "absent.pch")
    (tmp_path / "empty.pch").write_text("$ nothing\n")
    with pytest.raises(ModelError, match=r"empty.pch: not a readable DMIG punch file"):
        read_dmig(tmp_path / "empty.pch")
    monkeypatch.setitem(__import__("sys").modules, "pyyeti.nastran", None)  # as if pyyeti were absent
    with pytest.raises(ModelError, match=r"reading OP4 files needs pyyeti; pip install 'cvxupdate\[nastran\]'"):
        read_matrix(f"{DATA / 'outboard.op4'}#KXX")
