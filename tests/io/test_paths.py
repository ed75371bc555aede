"""The shared path check of the readers: a non-path argument raises the reader's package error naming it."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.errors import DataError, ModelError, ProblemFileError
from cvxupdate.io._paths import exists, file_path, is_file


class _BytesPath(os.PathLike):
    def __fspath__(self):
        return b"bytes.mtx"


@pytest.mark.parametrize("value", [3, 1.5, None, [1, 2], np.array(["a.mtx"]), {"a": 1}, _BytesPath()])
def test_file_path_refuses_what_is_not_a_path(value):
    with pytest.raises(ModelError, match=r"^spec must be a file path \(str or pathlib.Path\), got "):
        file_path(value, "spec", ModelError)


def test_file_path_refuses_a_nul_character():
    with pytest.raises(DataError, match="NUL character"):
        file_path("a\x00b.csv", "path", DataError)


def test_file_path_passes_str_and_pathlike(tmp_path):
    assert file_path(str(tmp_path), "path", ModelError) == tmp_path
    assert file_path(tmp_path, "path", ModelError) is tmp_path


def test_a_name_too_long_for_the_file_system_is_no_file(tmp_path):
    long = tmp_path / ("a" * 5000 + ".mtx")
    assert not is_file(long)
    assert not exists(long)
    with pytest.raises(ModelError, match="no such file"):
        cu.read_matrix(long)


@pytest.mark.parametrize(
    ("call", "error", "name"),
    [
        (lambda v: cu.load_problem(v), ProblemFileError, "the problem file's path"),
        (lambda v: cu.read_matrix(v, "stiffness"), ModelError, "stiffness: spec"),
        (lambda v: cu.read_modes(v, n_dof=4), DataError, "modes: path"),
        (lambda v: cu.rebuild_model(v), ModelError, "the result file's path"),
        (lambda v: cu.io.read_labels(v), ModelError, "the DOF labels' path"),
    ],
)
def test_every_reader_names_its_path_argument(call, error, name):
    with pytest.raises(error, match=f"^{name} must be a file path"):
        call(10**400)


def test_read_modes_checks_n_dof_and_huge_test_dofs(tmp_path):
    modes = tmp_path / "modes.csv"
    modes.write_text("eigenvalue_rad2_s2,1.0\n0,1.0\n1,0.5\n")
    with pytest.raises(DataError, match="n_dof must be an integer >= 1"):
        cu.read_modes(modes, n_dof="8")
    with pytest.raises(DataError, match="too large"):
        cu.read_modes(modes, n_dof=8, test_dofs=[10**400, 1])


def test_read_matrix_refuses_an_array_as_format(tmp_path):
    with pytest.raises(ModelError, match="unknown format"):
        cu.read_matrix(Path(tmp_path / "K.mtx"), format=np.array(["npz", "op4"]))


EXPORT = Path(__file__).parents[2] / "examples" / "calculix_truss" / "export"


def test_fe_export_readers_check_their_other_arguments():
    with pytest.raises(ModelError, match="mass must be True or False, got 'no'"):
        cu.io.read_calculix(EXPORT / "nominal", mass="no")
    with pytest.raises(ModelError, match="names no job"):
        cu.io.read_calculix("")
    with pytest.raises(ModelError, match="names no CalculiX job"):
        cu.io.read_export("", format="calculix")
    with pytest.raises(ModelError, match="the DMIG name must be a non-empty string or None, got 5"):
        cu.io.read_dmig(Path(__file__).parent / "data" / "nastran" / "ident.pch", 5)
    with pytest.raises(ModelError, match=r"key must be a non-empty string \(a DMIG name\) or None"):
        cu.io.read_export(EXPORT / "nominal.sti", key=["K"])
    for reader in (cu.io.read_ansys_full, cu.io.read_ansys_emat, cu.io.ansys_element_groups):
        with pytest.raises(ModelError, match=r"^the ANSYS file must be a file path"):
            reader(None)
