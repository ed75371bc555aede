"""The TOML problem file: what it reads, and the error for every malformed input."""

import re

import numpy as np
import pytest
import scipy.io

import cvxupdate as cu
from cvxupdate.errors import DataError, ModelError, ProblemFileError
from cvxupdate.io import load_problem, update_options
from tests.problem_dir import write_problem


def edit(path, old, new):
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new, 1))
    return path


def test_reads_model_data_and_options(tmp_path):
    toml, model, data = write_problem(tmp_path)
    problem = load_problem(toml)
    assert problem.model.names == model.names
    assert np.array_equal(problem.model.nominal, model.nominal)
    for mine, theirs in zip(problem.model.groups, model.groups, strict=True):
        assert abs(mine - theirs).max() == 0
    assert np.array_equal(problem.data.shapes, data.shapes)
    assert np.array_equal(problem.data.eigenvalues, data.eigenvalues)
    assert problem.data.dofs.tolist() == [1, 4, 5, 6, 7]
    assert dict(problem.options) == {"method": "cvxpy", "reduction": "guyan", "bounds": (0.0, float("inf"))}


def test_update_keys_follow_the_signature_of_update():
    assert {"method", "reduction", "bounds", "solver_options"} <= set(update_options())
    assert "model" not in update_options() and "data" not in update_options()


def test_bounds_by_group_name_and_reduction_none(tmp_path):
    update = '[update]\nmethod = "cvxpy"\nbounds = [{k6 = 1.0}, [100, 100, 100, 100, 100, "inf"]]\n'
    toml, _, _ = write_problem(tmp_path, update=update)
    lower, upper = load_problem(toml).options["bounds"]
    assert lower == [-np.inf] * 5 + [1.0]
    assert upper == [100.0] * 5 + [np.inf]
    edit(toml, 'method = "cvxpy"', 'method = "cvxpy"\nreduction = "none"')
    assert load_problem(toml).options["reduction"] is None


def test_fixed_npz_keys_and_labels(tmp_path):
    """Matrices from one .npz archive (#KEY), a fixed part, CSV rows named by DOF label."""
    kabe = cu.problems.kabe_tam()
    model = kabe.model
    np.savez(tmp_path / "model.npz", M=model.mass.toarray(), K0=15.0 * model.groups[5].toarray(),
             **{name: g.toarray() for name, g in zip(model.names[:5], model.groups[:5], strict=True)})  # fmt: skip
    np.savetxt(tmp_path / "dofs.csv", np.column_stack([np.arange(101, 109), np.full(8, 3)]), fmt="%d", delimiter=",")
    data = kabe.exact_modes(3)
    rows = ["frequency_hz," + ",".join(repr(float(f)) for f in data.frequencies_hz)]
    rows += [
        f"{101 + d}:z," + ",".join(repr(float(v)) for v in row) for d, row in zip(data.dofs, data.shapes, strict=True)
    ]
    (tmp_path / "modes.csv").write_text("\n".join(rows) + "\n")
    groups = "".join(f'[[model.group]]\nname = "{n}"\nmatrix = "model.npz#{n}"\nnominal = {v}\n'
                     for n, v in zip(model.names[:5], model.nominal[:5], strict=True))  # fmt: skip
    text = (
        f'[model]\nmass = "model.npz#M"\nfixed = "model.npz#K0"\ndofs = "dofs.csv"\n{groups}'
        '[data]\nmodes = "modes.csv"\ntest_dofs = ["108:z", "102:3", "105:z", "106:z", "107:z"]\n'
    )
    (tmp_path / "p.toml").write_text(text)
    problem = load_problem(tmp_path / "p.toml")
    assert problem.model.n_groups == 5
    assert abs(problem.model.fixed - 15.0 * model.groups[5]).max() == 0  # K0 holds the unit k6 matrix
    assert problem.data.dofs.tolist() == [7, 1, 4, 5, 6]
    assert np.array_equal(problem.data.shapes[0], data.shapes[4])
    assert problem.labels.name(7) == "108:3"
    assert problem.modes.unused == ()


def error(tmp_path, exc, *patterns, update=None, test_dofs=None, change=None):
    toml, _, _ = write_problem(tmp_path, **({"update": update} if update else {}), test_dofs=test_dofs)
    if change:
        change(tmp_path, toml)
    with pytest.raises(exc) as info:
        load_problem(toml)
    message = str(info.value)
    for pattern in patterns:
        assert re.search(pattern, message), f"{pattern!r} not in {message!r}"
    return message


def test_missing_and_unknown_keys(tmp_path):
    error(tmp_path / "a", ProblemFileError, "problem.toml", r"\[model\]: missing key 'mass'",
          change=lambda d, t: edit(t, 'mass = "M.mtx"\n', ""))  # fmt: skip
    error(tmp_path / "b", ProblemFileError, "problem.toml", r"\[\[model.group\]\] 2 \('k2'\) nominal",
          change=lambda d, t: edit(t, "nominal = 50.0\n", ""))  # fmt: skip
    error(tmp_path / "c", ProblemFileError, r"\[data\]: missing key 'modes'",
          change=lambda d, t: edit(t, 'modes = "modes.csv"\n', ""))  # fmt: skip
    error(tmp_path / "d", ProblemFileError, r"\[update\].*unknown key\(s\) \['methd'\]",
          update='[update]\nmethd = "cvxpy"\n')  # fmt: skip
    error(tmp_path / "e", ProblemFileError, r"the top level: unknown key\(s\) \['dta'\]",
          change=lambda d, t: edit(t, "[data]", "[dta]"))  # fmt: skip
    error(tmp_path / "g", ProblemFileError, r"missing table \[data\]",
          change=lambda d, t: t.write_text(t.read_text().split("[data]")[0]))  # fmt: skip
    error(
        tmp_path / "f", ProblemFileError, "not valid TOML", change=lambda d, t: edit(t, "nominal = 40.0", "nominal = ")
    )


def test_wrong_matrix_size_and_missing_file(tmp_path):
    def shrink(folder, toml):
        scipy.io.mmwrite(folder / "k3.mtx", np.eye(7))

    error(tmp_path / "a", ModelError, "problem.toml", r"\[\[model.group\]\] 3 \('k3'\) matrix \(k3.mtx\)",
          r"shape \(7, 7\), expected \(8, 8\)", change=shrink)  # fmt: skip
    error(tmp_path / "b", ModelError, r"\[model\] mass \(.*nothere.mtx\): no such file",
          change=lambda d, t: edit(t, 'mass = "M.mtx"', 'mass = "nothere.mtx"'))  # fmt: skip

    def text_file(folder, toml):
        (folder / "k1.txt").write_text("1 0\n0 1\n")
        edit(toml, 'matrix = "k1.mtx"', 'matrix = "k1.txt"')

    error(tmp_path / "c", ModelError, r"\('k1'\) matrix .*unknown matrix format '.txt'", change=text_file)

    def asymmetric(folder, toml):
        matrix = np.zeros((8, 8))
        matrix[0, 1] = 1.0
        scipy.io.mmwrite(folder / "k4.mtx", matrix)

    error(
        tmp_path / "d",
        ModelError,
        r"\[\[model.group\]\] 4 \('k4'\) matrix \(k4.mtx\) is not symmetric",
        change=asymmetric,
    )


def test_unknown_dof_label_and_out_of_range_dof(tmp_path):
    def labels(folder, toml):
        np.savetxt(folder / "dofs.csv", np.column_stack([np.arange(1, 9), np.ones(8)]), fmt="%d", delimiter=",")
        edit(toml, 'mass = "M.mtx"', 'mass = "M.mtx"\ndofs = "dofs.csv"')

    message = error(tmp_path / "a", DataError, "problem.toml", "test_dofs",
                    test_dofs='["2:1", "5:1", "6:1", "7:1", "9:1"]', change=labels)  # fmt: skip
    assert "['9:1']" in message
    error(tmp_path / "b", DataError, "labels", test_dofs='["2:1", "5:1", "6:1", "7:1", "8:1"]')
    error(tmp_path / "c", DataError, "test_dofs", r"\[12\] are out of range", test_dofs="[1, 4, 5, 6, 12]")


def test_bad_unit_and_bad_cells_in_the_modes(tmp_path):
    error(tmp_path / "a", DataError, "modes.csv", "row 1, column 1: unknown unit 'frequency_khz'",
          change=lambda d, t: edit(d / "modes.csv", "eigenvalue_rad2_s2", "frequency_khz"))  # fmt: skip

    def bad_cell(folder, toml):
        lines = (folder / "modes.csv").read_text().splitlines()
        cells = lines[2].split(",")
        lines[2] = ",".join([cells[0], "oops", *cells[2:]])
        (folder / "modes.csv").write_text("\n".join(lines))

    error(tmp_path / "b", DataError, "modes.csv", r"row 3, column 2: 'oops' is not a number", change=bad_cell)
    error(tmp_path / "c", DataError, "5 test_dofs|4 test_dofs", test_dofs="[1, 4, 5, 6]")


def test_bad_bounds_and_types(tmp_path):
    error(tmp_path / "a", ProblemFileError, r"\[update\] bounds: must be \[lower, upper\]",
          update='[update]\nbounds = [0.0]\n')  # fmt: skip
    error(tmp_path / "b", ProblemFileError, r"bounds\[0\]: unknown group\(s\) \['k9'\]",
          update='[update]\nbounds = [{k9 = 0.0}, "inf"]\n')  # fmt: skip
    error(tmp_path / "c", ProblemFileError, r"bounds\[1\]: must be a number, 'inf' or '-inf', got 'big'",
          update='[update]\nbounds = [0.0, "big"]\n')  # fmt: skip
    error(tmp_path / "d", ProblemFileError, r"\[update\] method: must be a string", update="[update]\nmethod = 3\n")
    error(tmp_path / "e", ProblemFileError, r"\[data\] test_dofs: give 0-based integers", test_dofs="[1.0, 4, 5, 6, 7]")


def test_reduction_table_passes_its_options(tmp_path):
    update = '[update]\nreduction = {name = "serep", n_modes = 4}\n'
    toml, model, data = write_problem(tmp_path, update=update)
    problem = load_problem(toml)
    spec = ("serep", {"n_modes": 4})
    assert problem.options["reduction"] == spec
    assert problem.update().theta.tolist() == cu.update(model, data, reduction=spec).theta.tolist()
    edit(toml, 'reduction = {name = "serep", n_modes = 4}', "reduction = 3")
    with pytest.raises(ProblemFileError, match=r"\[update\] reduction: give a name"):
        load_problem(toml)


def test_every_update_option_is_checked_when_the_file_is_loaded(tmp_path):
    # The [update] table goes through the same option check as cu.update, before any work.
    error(
        tmp_path / "a",
        ProblemFileError,
        r"\[update\] psd must be False, True, or eps >= 0",
        update="[update]\npsd = -1.0\n",
    )
    error(tmp_path / "b", ProblemFileError, r"\[update\] lam=0.5 needs regularization", update="[update]\nlam = 0.5\n")
    error(tmp_path / "c", ProblemFileError, r"\[update\] max_iter must be a positive integer",
          update="[update]\niterate = true\nmax_iter = 0\n")  # fmt: skip


def test_the_old_method_spellings_are_accepted(tmp_path):
    toml, _, _ = write_problem(tmp_path, update='[update]\nmethod = "dynamic_residual"\n')
    problem = load_problem(toml)
    assert problem.options["method"] == "dynamic-residual"
    assert problem.update().method == "dynamic-residual"
