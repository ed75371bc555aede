"""ANSYS .full / .emat / .cdb through ansys-mapdl-reader and mapdl-archive (the `ansys` extra).

The reader pulls in vtk (about 570 MB), so it is in no other extra and these tests are skipped
where it is absent (the README's test install does not have it); the error a user without it
gets is tested everywhere. The files are the ones ansys-mapdl-reader installs with itself
(ansys.mapdl.reader.examples: file.full and HexBeam.cdb, MIT licence), so nothing is copied.
"""

import os
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse.linalg

from cvxupdate.errors import ModelError
from cvxupdate.io import ansys_element_groups, read_ansys_emat, read_ansys_full, read_matrix

#: The natural frequencies (Hz) that ansys-mapdl-reader's own example checks for examples.fullfile
#: (ansys/mapdl/reader/examples/examples.py, load_km, known_result; np.allclose, rtol 1e-5).
READER_FREQUENCIES_HZ = [1283.20036921, 1283.20036921, 5781.97486169, 6919.39887714, 6919.39887714, 10172.61497694]


def test_without_the_reader_the_error_says_what_to_install(tmp_path, monkeypatch):
    (tmp_path / "file.full").write_bytes(b"\x00" * 16)
    monkeypatch.setitem(sys.modules, "ansys.mapdl", None)
    monkeypatch.setitem(sys.modules, "mapdl_archive", None)
    with pytest.raises(ModelError, match=r"needs ansys-mapdl-reader; pip install 'cvxupdate\[ansys\]'"):
        read_ansys_full(tmp_path / "file.full")
    with pytest.raises(ModelError, match=r"needs ansys-mapdl-reader"):
        read_matrix(tmp_path / "file.full", "[model] mass")
    (tmp_path / "model.cdb").write_text("/COM\n")
    with pytest.raises(ModelError, match=r"needs mapdl-archive"):
        ansys_element_groups(tmp_path / "model.cdb")
    with pytest.raises(ModelError, match=r"by='colour'; group elements by one of"):
        ansys_element_groups(tmp_path / "model.cdb", by="colour")


def test_full_file_constrained_rows_removed_and_the_readers_frequencies():
    pytest.importorskip("ansys.mapdl.reader")
    from ansys.mapdl import reader
    from ansys.mapdl.reader import examples

    export = read_ansys_full(examples.fullfile)
    raw = reader.read_binary(examples.fullfile)
    constrained = np.asarray(raw.const)
    assert len(export.labels) == raw.neqn - constrained.shape[0]  # the all-zero rows are gone
    assert all(export.labels.find(n, c + 1) is None for n, c in constrained)
    assert abs(export.stiffness - export.stiffness.T).max() == 0  # the upper triangle mirrored
    eigenvalues = scipy.sparse.linalg.eigsh(export.stiffness, k=6, M=export.mass, sigma=0, return_eigenvectors=False)
    hz = np.sqrt(np.sort(eigenvalues)) / (2 * np.pi)
    np.testing.assert_allclose(hz, READER_FREQUENCIES_HZ, rtol=1e-8)
    mass = read_matrix(f"{examples.fullfile}#mass")
    assert abs(mass - export.mass).max() == 0


def test_cdb_groups_by_material_and_type():
    pytest.importorskip("mapdl_archive")
    from ansys.mapdl.reader import examples

    by_material = ansys_element_groups(examples.hexarchivefile, "material")
    assert len(by_material) == 40 and set(by_material.values()) == {"material 1"}
    assert set(ansys_element_groups(examples.hexarchivefile, "type").values()) == {"type 1"}


@pytest.mark.skipif("CVXUPDATE_ANSYS_EMAT" not in os.environ, reason="no .emat file named (CVXUPDATE_ANSYS_EMAT)")
def test_emat_element_matrices_are_stiffnesses():
    # ansys-mapdl-reader ships no .emat file with the package (its tests/testfiles/file.emat, 2.5 MB,
    # is not copied here): name one in CVXUPDATE_ANSYS_EMAT to run this test.
    elements = read_ansys_emat(Path(os.environ["CVXUPDATE_ANSYS_EMAT"]))
    for element in list(elements.values())[:10]:
        matrix = element.matrix.toarray()
        eigenvalues = np.linalg.eigvalsh(matrix)
        assert np.abs(matrix - matrix.T).max() == 0
        assert eigenvalues[0] >= -1e-10 * eigenvalues[-1]
        for component in (1, 2, 3):  # a rigid translation strains no element: the labels and layout are right
            translation = (element.labels.components == component).astype(float)
            assert np.abs(matrix @ translation).max() <= 1e-9 * eigenvalues[-1]
