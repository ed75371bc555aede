"""`cvxupdate run` and `cvxupdate check` on a problem directory written by the test."""

import json

import numpy as np
import pytest

import cvxupdate as cu
from cvxupdate.app import main
from cvxupdate.io import rebuild_model
from tests.helpers import EXAMPLES
from tests.problem_dir import write_problem


def test_run_reproduces_the_library_call_exactly(tmp_path, capsys):
    toml, model, data = write_problem(tmp_path / "problem")
    out = tmp_path / "out"
    assert main(["run", str(toml), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    expected = cu.update(model, data, method="cvxpy", reduction="guyan", bounds=(0.0, None))
    result = json.loads((out / "result.json").read_text())
    assert result["schema"] == "cvxupdate-result/1"
    assert result["status"] == "optimal" and result["method"] == "cvxpy"
    assert [result["theta"][name] for name in model.names] == expected.theta.tolist()  # bit for bit
    assert [result["s"][name] for name in model.names] == expected.s.tolist()
    assert result["residual_norm"] == expected.residual_norm
    assert result["options"]["bounds"] == [0.0, "inf"]
    # The terminal summary holds the frequency and parameter tables.
    assert "measured Hz" in printed and "updated Hz" in printed and "change %" in printed
    for name, value in zip(model.names, expected.theta, strict=True):
        assert f"{value:.6g}" in printed, name
    # The JSON rebuilds the updated model.
    rebuilt = rebuild_model(out / "result.json")
    assert rebuilt.names == model.names
    assert np.array_equal(rebuilt.nominal, expected.theta)
    assert abs(rebuilt.stiffness() - expected.stiffness).max() == 0.0
    assert (out / "report.md").read_text().startswith("# Model update: problem.toml")
    for png in ("frequencies.png", "parameters.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_run_frequencies_match_the_model_modes(tmp_path):
    toml, model, data = write_problem(tmp_path, update='[update]\nmethod = "lstsq"\n')
    assert main(["run", str(toml), "--no-plots"]) == 0
    result = json.loads((tmp_path / "problem-results" / "result.json").read_text())
    expected = cu.update(model, data, method="lstsq")
    updated = cu.normal_modes(expected.model, n_modes=3).frequencies_hz
    initial = cu.normal_modes(model, n_modes=3).frequencies_hz
    assert np.allclose(result["frequencies_hz"]["measured"], data.frequencies_hz, rtol=1e-14)
    assert np.allclose(result["frequencies_hz"]["initial"], initial, rtol=1e-12)
    assert np.allclose(result["frequencies_hz"]["updated"], updated, rtol=1e-12)
    assert result["model_modes"] == "FE"
    assert not (tmp_path / "problem-results" / "frequencies.png").exists()


def test_rebuild_refuses_a_changed_matrix_file(tmp_path):
    toml, _, _ = write_problem(tmp_path)
    assert main(["run", str(toml), "--no-plots"]) == 0
    (tmp_path / "k2.mtx").write_text((tmp_path / "k3.mtx").read_text())
    with pytest.raises(cu.ModelError, match=r"k2\.mtx\) changed since the run"):
        rebuild_model(tmp_path / "problem-results" / "result.json")


def test_check_reports_identifiable(tmp_path, capsys):
    toml, _, _ = write_problem(tmp_path)
    assert main(["check", str(toml)]) == 0
    text = capsys.readouterr().out
    assert "q = r*m = 5*3 = 15 for p = 6" in text
    assert "identifiable: L has full column rank 6" in text
    assert not (tmp_path / "problem-results").exists()  # check solves nothing and writes nothing


def test_check_reports_too_few_equations_and_exits_1(tmp_path, capsys):
    toml, _, _ = write_problem(tmp_path, n_modes=1)
    assert main(["check", str(toml)]) == 1
    assert "NOT identifiable" in capsys.readouterr().out


def test_run_error_names_file_and_field(tmp_path, capsys):
    toml, _, _ = write_problem(tmp_path, test_dofs="[1, 4, 5, 6, 9]")
    assert main(["run", str(toml)]) == 2
    err = capsys.readouterr().err
    assert str(toml) in err and "test_dofs" in err and "[9]" in err


def test_frame_demo_from_matrix_market_and_uff(tmp_path, capsys):
    """The README's walk-through: Matrix Market export, DOF labels, UFF 55 file, one TOML, one command."""
    import runpy

    example = runpy.run_path(str(EXAMPLES / "problem_files.py"))
    toml = example["write"](tmp_path / "frame_demo")
    assert main(["run", str(toml), "--no-plots"]) == 0
    printed = capsys.readouterr().out
    result = json.loads((tmp_path / "frame_demo" / "problem-results" / "result.json").read_text())
    assert result["data"]["test_dof_labels"][:3] == ["21:1", "21:2", "22:1"]
    theta = result["theta"]
    # Columns 15 % softer, braces 10 % stiffer in the test; 0.2 % shape noise leaves a few percent.
    assert theta["columns"] / 210e9 == pytest.approx(0.85, abs=0.02)
    assert theta["beams"] / 210e9 == pytest.approx(1.0, abs=0.03)
    assert theta["braces"] / 210e9 == pytest.approx(1.10, abs=0.05)
    measured, initial, updated = (np.array(result["frequencies_hz"][k]) for k in ("measured", "initial", "updated"))
    assert np.max(np.abs(updated / measured - 1)) < np.max(np.abs(initial / measured - 1)) / 3
    assert "columns" in printed


def test_modes_are_paired_by_mac_not_by_order(tmp_path, capsys):
    """Measured modes listed out of order are compared with their MAC partners, and the table says so."""
    toml, model, data = write_problem(tmp_path, update='[update]\nmethod = "lstsq"\n')
    swapped = data.select([2, 0, 1])
    lines = ["eigenvalue_rad2_s2," + ",".join(repr(float(e)) for e in swapped.eigenvalues)]
    lines += [",".join(repr(float(v)) for v in row) for row in swapped.shapes]
    (tmp_path / "modes.csv").write_text("\n".join(lines) + "\n")
    assert main(["run", str(toml), "--no-plots"]) == 0
    printed = capsys.readouterr().out
    result = json.loads((tmp_path / "problem-results" / "result.json").read_text())
    assert result["paired_model_modes"]["updated"] == [2, 0, 1]
    updated = cu.update(model, swapped, method="lstsq").model
    modes = cu.normal_modes(updated, n_modes=3)
    assert np.allclose(result["frequencies_hz"]["updated"], modes.frequencies_hz[[2, 0, 1]], rtol=1e-12)
    expected_mac = np.diag(cu.mac(swapped.shapes, modes.shapes[swapped.dofs][:, [2, 0, 1]]))
    assert np.allclose(result["mac"]["updated"], expected_mac, rtol=1e-12)
    assert " (3) " in printed and "model mode paired by MAC" in printed


@pytest.mark.parametrize("update", ['method = "dynamic-residual"', 'method = "lstsq"\niterate = true'])
def test_run_passes_new_update_keywords(tmp_path, capsys, update):
    """Methods and keywords of cu.update beyond the issue's schema go through [update] unchanged."""
    toml, model, data = write_problem(tmp_path, update=f"[update]\n{update}\n")
    assert main(["run", str(toml), "--no-plots"]) == 0
    printed = capsys.readouterr().out
    options = {"method": "dynamic-residual"} if "dynamic" in update else {"method": "lstsq", "iterate": True}
    expected = cu.update(model, data, **options)
    result = json.loads((tmp_path / "problem-results" / "result.json").read_text())
    assert [result["theta"][name] for name in model.names] == expected.theta.tolist()
    assert f"iterations: {len(expected.history)}, converged: yes" in printed
    assert main(["check", str(toml)]) == 0


def test_run_without_matplotlib_skips_the_plots_and_says_so(tmp_path, capsys, monkeypatch):
    import sys

    toml, _, _ = write_problem(tmp_path)
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)  # import fails as if not installed
    assert main(["run", str(toml)]) == 0
    assert "plots skipped: cvxupdate's plots need matplotlib" in capsys.readouterr().out
    assert (tmp_path / "problem-results" / "result.json").exists()
    assert not (tmp_path / "problem-results" / "frequencies.png").exists()
    assert "![" not in (tmp_path / "problem-results" / "report.md").read_text()


def test_free_free_model_updates_and_reports_no_model_modes(tmp_path, capsys):
    """A free-free model (rigid-body mode) updates; its modes cannot be computed, and the report says so."""
    import scipy.io
    import scipy.linalg

    from cvxupdate.elements import Spring, assemble

    model = assemble([Spring("a", 0, 1), Spring("b", 1, 2)], masses=[1.0, 2.0, 1.0], nominal={"a": 10.0, "b": 20.0})
    values, vectors = scipy.linalg.eigh(model.stiffness([12.0, 18.0]).toarray(), model.mass.toarray())
    scipy.io.mmwrite(tmp_path / "M.mtx", model.mass)
    for name, group in zip(model.names, model.groups, strict=True):
        scipy.io.mmwrite(tmp_path / f"{name}.mtx", group)
    rows = ["eigenvalue_rad2_s2," + ",".join(repr(float(v)) for v in values[1:])]
    rows += [",".join(repr(float(v)) for v in row) for row in vectors[:, 1:]]
    (tmp_path / "modes.csv").write_text("\n".join(rows) + "\n")
    groups = "".join(
        f'[[model.group]]\nname = "{n}"\nmatrix = "{n}.mtx"\nnominal = {v}\n' for n, v in (("a", 10), ("b", 20))
    )
    (tmp_path / "free.toml").write_text(f'[model]\nmass = "M.mtx"\n{groups}[data]\nmodes = "modes.csv"\n')
    assert main(["run", str(tmp_path / "free.toml")]) == 0
    printed = capsys.readouterr().out
    assert "model modes: not computed: the model has 1 rigid-body mode" in printed
    result = json.loads((tmp_path / "free-results" / "result.json").read_text())
    assert result["theta"]["a"] == pytest.approx(12.0, rel=1e-10) and result["theta"]["b"] == pytest.approx(18.0)
    assert result["paired_model_modes"]["updated"] == [None, None]
    assert not (tmp_path / "free-results" / "mac.png").exists()


def test_run_with_a_noise_model_prints_standard_errors(tmp_path, capsys):
    update = '[update]\nrefine = "ml"\nnoise = {frequency = 0.005, shapes = 0.01}\n'
    toml, model, data = write_problem(tmp_path, update=update)
    assert main(["run", str(toml), "--no-plots"]) == 0
    printed = capsys.readouterr().out
    assert "std. error (crlb)" in printed
    result = json.loads((tmp_path / "problem-results" / "result.json").read_text())
    expected = cu.update(model, data, refine="ml", noise=cu.NoiseModel(frequency=0.005, shapes=0.01))
    assert result["method"] == "ml"
    assert [result["theta"][name] for name in model.names] == expected.theta.tolist()
    # The result's test against the noise model, in the report and the JSON.
    assert result["chi2"] == pytest.approx(expected.details["chi2"]) and result["chi2_dof"] > 0
    assert "output-error chi-square against the noise model" in printed
    for error in expected.standard_errors:
        assert f"{error:.3g}" in printed


def test_a_bad_noise_model_is_refused_when_the_file_is_loaded(tmp_path):
    toml, _, _ = write_problem(tmp_path, update='[update]\nrefine = "ml"\n')
    with pytest.raises(cu.ProblemFileError, match="noise="):
        cu.load_problem(toml)
