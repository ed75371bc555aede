"""Measured modes from UFF dataset 55 (pyuff) and CSV, mapped to model DOFs by labels."""

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.errors import DataError
from cvxupdate.io import DofLabels, read_modes, write_modes_csv, write_modes_uff

pyuff = pytest.importorskip("pyuff")

# A 3-D model of 4 nodes (ids 10, 20, 30, 40), 3 translations each.
LABELS = DofLabels.grid(4, (1, 2, 3), node_ids=[10, 20, 30, 40])


def known_modes():
    """Shapes and frequencies with six significant digits: what UFF 55's ASCII format stores exactly."""
    rng = np.random.default_rng(7)
    shapes = np.round(rng.uniform(-1, 1, size=(5, 3)), 5)
    return cu.ModalData.from_hz(shapes, [3.51234, 12.0625, 20.5], dofs=[0, 4, 5, 9, 11])


def test_uff55_round_trip_is_identical(tmp_path):
    data = known_modes()
    path = write_modes_uff(tmp_path / "modes.uff", data, LABELS)
    assert [int(t) for t in dataset_types(path)] == [55, 55, 55]
    read = read_modes(path, n_dof=12, labels=LABELS, test_dofs=data.dofs.tolist())
    assert np.array_equal(read.data.shapes, data.shapes)
    assert np.array_equal(read.data.eigenvalues, data.eigenvalues)
    assert np.array_equal(read.data.dofs, data.dofs)
    # Without test DOFs: every non-zero measured direction, in file order (node-major).
    every = read_modes(path, n_dof=12, labels=LABELS)
    assert every.data.dofs.tolist() == [0, 4, 5, 9, 11]
    assert np.array_equal(every.data.shapes, data.shapes)
    # Test DOFs by label reorder the rows; the rest of the file is reported as unused.
    some = read_modes(path, n_dof=12, labels=LABELS, test_dofs=["40:z", "10:x"])
    assert some.data.dofs.tolist() == [11, 0]
    assert np.array_equal(some.data.shapes, data.shapes[[4, 0]])
    assert "20:2" in some.unused and "10:1" not in some.unused


def dataset_types(path):
    """The types of a UFF file's datasets (get_dataset_types from pyuff 2.8 on, get_set_types before)."""
    uff = pyuff.UFF(str(path))
    return uff.get_dataset_types() if hasattr(uff, "get_dataset_types") else uff.get_set_types()


def write_dataset(path, dataset):
    """Append one dataset through pyuff (write_datasets from pyuff 2.8 on, write_sets before)."""
    uff = pyuff.UFF(str(path))
    (uff.write_datasets if hasattr(uff, "write_datasets") else uff.write_sets)(dataset, mode="add")


def write_pyuff(path, nodes, per_node, shapes_by_mode, freqs, analysis_type=2, **extra):
    for k, (values, freq) in enumerate(zip(shapes_by_mode, freqs, strict=True)):
        dataset = dict(  # the fields pyuff.prepare_55 checks, built directly (older pyuff rejects complex r1)
            type=55, model_type=1, id1="t", id2="NONE", id3="NONE", id4="NONE", id5="NONE",
            analysis_type=analysis_type, data_ch=2, spec_data_type=8, data_type=2 if analysis_type == 2 else 5,
            n_data_per_node=per_node, node_nums=np.array(nodes), load_case=1, mode_n=k + 1, modal_m=0.0, freq=freq,
            modal_damp_vis=0.0, modal_damp_his=0.0, **{f"r{c + 1}": values[:, c] for c in range(per_node)}, **extra,
        )  # fmt: skip
        write_dataset(path, dataset)
    return path


def test_uff_with_rotations_and_unmatched_nodes(tmp_path):
    """A 6-value UFF file on nodes 1, 2, 7 for a plane-frame model labelled x, y, rz on nodes 1-3."""
    labels = DofLabels.grid(3, (1, 2, 6), node_ids=[1, 2, 3])
    values = np.zeros((3, 6))
    values[:, 0] = [0.1, 0.2, 0.3]
    values[:, 5] = [0.01, 0.02, 0.03]  # rz
    path = write_pyuff(tmp_path / "frame.unv", [1, 2, 7], 6, [values], [5.5])
    read = read_modes(path, n_dof=9, labels=labels)
    assert read.data.dofs.tolist() == [0, 2, 3, 5]  # 1:x, 1:rz, 2:x, 2:rz
    assert np.allclose(read.data.shapes[:, 0], [0.1, 0.01, 0.2, 0.02])
    assert read.unmatched == ("7:1", "7:6")  # node 7 is not in the model (its zero directions are not listed)
    assert "1:2" in read.unused  # y measured as zero: not used without test DOFs
    assert read.data.frequencies_hz == pytest.approx([5.5], rel=1e-15)


def test_uff_errors(tmp_path):
    values = np.ones((2, 3))
    complex_file = write_pyuff(tmp_path / "c.uff", [10, 20], 3, [values + 0.5j], [4.0], analysis_type=3,
                               eig=-1 + 25j, modal_a=1j, modal_b=1 + 0j)  # fmt: skip
    with pytest.raises(DataError, match="not real normal modes"):
        read_modes(complex_file, n_dof=12, labels=LABELS)
    normal = write_pyuff(tmp_path / "n.uff", [10, 20], 3, [values], [4.0])
    with pytest.raises(DataError, match=r"test DOFs \['30:1'\] were not measured"):
        read_modes(normal, n_dof=12, labels=LABELS, test_dofs=["10:1", "30:1"])
    with pytest.raises(DataError, match="no DOF labels"):
        read_modes(normal, n_dof=12)
    nodes = pyuff.prepare_15(node_nums=[10, 20], def_cs=[0, 0], disp_cs=[0, 0], color=[1, 1],
                             x=[0.0, 1.0], y=[0.0, 0.0], z=[0.0, 0.0])  # fmt: skip
    write_dataset(tmp_path / "geometry.uff", nodes)
    with pytest.raises(DataError, match=r"no dataset 55 .*holds datasets \[15\]"):
        read_modes(tmp_path / "geometry.uff", n_dof=12, labels=LABELS)


def test_csv_round_trip_by_index_and_by_label(tmp_path):
    data = cu.ModalData.from_hz(np.random.default_rng(1).standard_normal((4, 2)), [2.0, 7.0], dofs=[3, 0, 8, 6])
    for labels in (None, LABELS):
        path = write_modes_csv(tmp_path / "m.csv", data, labels)
        read = read_modes(path, n_dof=12, labels=labels)
        assert np.array_equal(read.data.shapes, data.shapes)
        assert np.array_equal(read.data.dofs, data.dofs)
        assert np.allclose(read.data.eigenvalues, data.eigenvalues, rtol=1e-15)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("frequency_khz,1,2\n0.1,0.2\n", "row 1, column 1: unknown unit 'frequency_khz'"),
        ("frequency_hz,1,2\n0.1,0.2,0.3,0.4\n", "row 2 has 4 cells; expected 2"),
        ("frequency_hz,1,-2\n0.1,0.2\n", "row 1, column 3: frequency_hz must be positive, got '-2'"),
        ("frequency_hz,1,2\n3,0.1,0.2\n0.1,0.2\n", "row 3: either every row starts with its DOF or none does"),
        ("frequency_hz,1,2\n10:q,0.1,0.2\n", "row 2, column 1: '10:q' is neither"),
        ("frequency_hz,1\n", "needs a first row"),
    ],
)
def test_csv_errors_name_file_row_and_column(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(DataError, match=message) as info:
        read_modes(path, n_dof=12, labels=LABELS, test_dofs=[0])
    assert "bad.csv" in str(info.value)
