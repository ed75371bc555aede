"""Malformed files raise a package error that names the file (the io stage of the fuzz corpus)."""

import json
from pathlib import Path

import numpy as np
import pytest
import scipy.io
import scipy.sparse as sp

import cvxupdate as cu
from cvxupdate.app import run_problem
from tests.fuzz.corpus_io import (
    HASH_FOLDERS,
    LABEL_FILES,
    MATRIX_FILES,
    MODE_FILES,
    NPZ_FILES,
    RESULT_FILES,
    RESULT_MUTATIONS,
    TOML_MUTATIONS,
    write_npz,
    write_uff,
)
from tests.problem_dir import write_problem


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("malformed")
    for name, text in {**MATRIX_FILES, **MODE_FILES}.items():
        if text is not None:
            write(folder / name, text)
    return folder


def write(path, content):
    """Write text, or bytes (for files that are not UTF-8)."""
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)


@pytest.mark.parametrize("name", [*MATRIX_FILES, "two.npz", "two.npz#C", "cube.npz", "words.npz", *NPZ_FILES, "."])
def test_malformed_matrix_files_raise_a_package_error(files, name):
    write_npz(files)
    with pytest.raises(cu.CvxUpdateError) as caught:
        cu.read_matrix(files / name if name != "." else files)
    assert name.split("#")[0].strip(".") in str(caught.value) or name == ".", str(caught.value)


@pytest.mark.parametrize("name", list(MODE_FILES))
def test_malformed_mode_files_raise_a_package_error(files, name):
    with pytest.raises(cu.CvxUpdateError) as caught:
        cu.read_modes(
            files / name, n_dof=8, test_dofs=[0, 1] if name.startswith(("unit", "nan", "neg", "num")) else None
        )
    assert name in str(caught.value), str(caught.value)


@pytest.mark.parametrize("label, old, new", TOML_MUTATIONS, ids=[m[0] for m in TOML_MUTATIONS])
def test_malformed_problem_files_raise_a_package_error(tmp_path, label, old, new):
    toml, _, _ = write_problem(tmp_path)
    text = toml.read_text()
    assert old in text, f"the mutation {label!r} does not apply"
    if isinstance(new, bytes):
        toml.write_bytes(text.replace(old, "\0", 1).encode().replace(b"\0", new))
    else:
        toml.write_text(text.replace(old, new, 1))
    with pytest.raises(cu.CvxUpdateError) as caught:
        cu.load_problem(toml)
    assert "problem.toml" in str(caught.value), str(caught.value)
    if label.split("-")[0] in ("lam", "tol", "iterate", "weights", "psd", "solver"):  # class 8: the key is named
        assert "[update]" in str(caught.value) and label.split("-")[0] in str(caught.value), str(caught.value)
    if label.startswith("output"):  # class 2: refused when the file is read, naming the key
        assert "[output] dir" in str(caught.value), str(caught.value)
    if label.startswith("huge-int"):  # the key is named
        key = label.removeprefix("huge-int-").replace("iterations", "max_iter").replace("option", "tol")
        assert key.replace("-", "_") in str(caught.value) or key in str(caught.value), str(caught.value)


@pytest.mark.parametrize("name", list(LABEL_FILES))
def test_malformed_label_files_raise_a_package_error(tmp_path, name):
    if LABEL_FILES[name] is not None:
        write(tmp_path / name, LABEL_FILES[name])
    with pytest.raises(cu.ModelError) as caught:
        cu.io.read_labels(tmp_path / name, 2)
    assert name in str(caught.value), str(caught.value)


@pytest.mark.parametrize("name", list(RESULT_FILES))
def test_malformed_result_files_raise_a_package_error(tmp_path, name):
    if RESULT_FILES[name] is not None:
        write(tmp_path / name, RESULT_FILES[name])
    with pytest.raises(cu.CvxUpdateError) as caught:
        cu.rebuild_model(tmp_path / name)
    assert name in str(caught.value), str(caught.value)


@pytest.mark.parametrize("folder", HASH_FOLDERS)
def test_a_problem_in_a_folder_with_a_hash_runs(tmp_path, folder):
    """Issue 18, class 13: every path was split at its last '#', the folder's own included."""
    toml, model, data = write_problem(tmp_path / folder, update='[update]\nmethod = "lstsq"\n')
    (toml.parent / "k#6.mtx").write_bytes((toml.parent / "k6.mtx").read_bytes())  # a file name with '#'
    np.savez(toml.parent / "k#5.npz", K5=cu.read_matrix(toml.parent / "k5.mtx").toarray())
    text = toml.read_text().replace('"k6.mtx"', '"k#6.mtx"').replace('"k5.mtx"', '"k#5.npz#K5"')
    toml.write_text(text)
    problem = cu.load_problem(toml)
    assert problem.files["groups"][-1].name == "k#6.mtx"
    assert np.array_equal(problem.update().theta, cu.update(model, data, method="lstsq").theta)
    run = run_problem(toml, plots=False)
    assert run.files["json"].parent == toml.parent / "problem-results"
    assert np.array_equal(cu.rebuild_model(run.files["json"]).nominal, problem.update().theta)


@pytest.fixture(scope="module")
def result_file(tmp_path_factory):
    toml, _, _ = write_problem(tmp_path_factory.mktemp("result"), update='[update]\nmethod = "lstsq"\n')
    return run_problem(toml, plots=False).files["json"]


@pytest.mark.parametrize("label, keys, value", RESULT_MUTATIONS, ids=[m[0] for m in RESULT_MUTATIONS])
def test_incomplete_result_files_raise_a_package_error(result_file, label, keys, value):
    document = json.loads(result_file.read_text())
    target = document
    for key in keys[:-1]:
        target = target[key]
    if value is None:
        del target[keys[-1]]
    else:
        target[keys[-1]] = value
    broken = result_file.with_name(f"{label}.json")
    broken.write_text(json.dumps(document))
    with pytest.raises(cu.ModelError) as caught:
        cu.rebuild_model(broken)
    message = str(caught.value)
    assert broken.name in message, message
    named = [str(k) for k in keys if isinstance(k, str)][-1]
    assert named in message, message


def test_uff_files_read_silently_wrong_are_refused(tmp_path):
    """Issue 18, class 7: a truncated last dataset lost a mode, complex "normal" modes lost their imaginary part."""
    pytest.importorskip("pyuff")
    data = cu.problems.kabe_8dof().exact_modes(3)
    labels = cu.io.DofLabels.grid(8, (1,))
    names = write_uff(tmp_path, data, labels)
    whole = cu.read_modes(tmp_path / "whole.uff", n_dof=8, labels=labels).data
    assert whole.n_modes == 3
    for name in names:
        with pytest.raises(cu.DataError) as caught:
            cu.read_modes(tmp_path / name, n_dof=8, labels=labels)
        assert name in str(caught.value), str(caught.value)


def _mutate(raw: bytes, rng: np.random.Generator) -> bytes:
    """One random damage: bytes overwritten, the file cut short, bytes inserted or deleted."""
    data = bytearray(raw)
    kind = int(rng.integers(4))
    if kind == 0:
        for _ in range(int(rng.integers(1, 5))):
            data[int(rng.integers(len(data)))] = int(rng.integers(256))
    elif kind == 1:
        data = data[: int(rng.integers(len(data)))]
    elif kind == 2:
        at = int(rng.integers(len(data)))
        data[at:at] = bytes(rng.choice(list(b'0123456789 -.e\n%"[]{}=,:#'), int(rng.integers(1, 8))).tolist())
    else:
        at = int(rng.integers(len(data)))
        del data[at : at + int(rng.integers(1, 20))]
    return bytes(data)


def test_damaged_files_raise_a_package_error_or_read(tmp_path):
    """Issue 18, class 6, as a property: valid files damaged at random (seeded) are read, or refused with a
    package error; never a foreign exception, a warning or an unclosed file (pytest makes those errors)."""
    pytest.importorskip("pyuff")
    rng = np.random.default_rng(20261218)
    model = cu.problems.kabe_8dof().model
    data = cu.problems.kabe_8dof().exact_modes(2)
    labels = cu.io.DofLabels.grid(8, (1,))
    group = model.groups[0]
    scipy.io.mmwrite(tmp_path / "coordinate.mtx", sp.coo_array(group))
    scipy.io.mmwrite(tmp_path / "dense.mtx", group.toarray())
    np.savez(tmp_path / "dense.npz", A=group.toarray())
    np.savez_compressed(tmp_path / "compressed.npz", A=group.toarray())
    sp.save_npz(tmp_path / "sparse.npz", sp.csr_array(group))
    cu.io.write_modes_uff(tmp_path / "modes.uff", data, labels)
    cu.io.write_modes_csv(tmp_path / "modes.csv", data)
    (tmp_path / "labels.csv").write_text("node,component\n" + "".join(f"{i},1\n" for i in range(8)))
    readers = {
        ".mtx": cu.read_matrix,
        ".npz": cu.read_matrix,
        ".uff": lambda path: cu.read_modes(path, n_dof=8, labels=labels),
        ".csv": lambda path: cu.io.read_labels(path, 8) if "labels" in path.name else cu.read_modes(path, n_dof=8),
    }
    for original in sorted(tmp_path.iterdir()):
        raw = original.read_bytes()
        for k in range(80):
            damaged = tmp_path / f"damaged-{k}-{original.name}"
            damaged.write_bytes(_mutate(raw, rng))
            try:
                readers[original.suffix](damaged)
            except cu.CvxUpdateError as exc:
                assert damaged.name in str(exc), str(exc)
            damaged.unlink()


EXPORT = Path(__file__).parents[2] / "examples" / "calculix_truss" / "export"
DMIG_FILE = Path(__file__).parents[1] / "io" / "data" / "nastran" / "ident.pch"


def test_damaged_fe_exports_raise_a_package_error_or_read(tmp_path):
    """The same property for issue 17's FE exports: the CalculiX truss's .sti/.mas/.dof (one file of the
    job damaged at a time), an Abaqus .mtx written from it (read directly and through read_matrix's
    sniffing of the banner) and a DMIG punch file written by Nastran (needs pyyeti)."""
    pytest.importorskip("pyyeti")
    rng = np.random.default_rng(20261217)
    truss = cu.io.read_calculix(EXPORT / "nominal")
    coo = sp.coo_array(sp.tril(truss.stiffness))
    nodes, components = truss.labels.nodes, truss.labels.components
    abaqus = "** ASSEMBLED MATRIX INPUT\n" + "".join(
        f"{nodes[i]},{components[i]}, {nodes[j]},{components[j]}, {v:.15e}\n"
        for i, j, v in zip(coo.row.tolist(), coo.col.tolist(), coo.data.tolist(), strict=True)
    )
    originals = {f"truss{suffix}": (EXPORT / f"nominal{suffix}").read_bytes() for suffix in (".sti", ".mas", ".dof")}
    originals["truss_STIF1.mtx"] = abaqus.encode()
    originals["ident.pch"] = DMIG_FILE.read_bytes()
    for name, raw in originals.items():
        suffix = Path(name).suffix
        for k in range(60):
            job = tmp_path / f"damaged-{k}"
            for other, content in originals.items():
                if other.startswith("truss.") and suffix in (".sti", ".mas", ".dof"):
                    (job.with_suffix(Path(other).suffix)).write_bytes(content)
            damaged = job.with_suffix(suffix) if suffix in (".sti", ".mas", ".dof") else tmp_path / f"{job.name}-{name}"
            damaged.write_bytes(_mutate(raw, rng))
            try:
                if suffix == ".pch":
                    cu.io.read_dmig(damaged)
                elif suffix == ".mtx":
                    (cu.read_matrix if k % 2 else cu.io.read_abaqus_matrix)(damaged)
                else:
                    cu.io.read_calculix(job)
            except cu.CvxUpdateError as exc:
                assert job.name in str(exc), str(exc)
            for file in tmp_path.iterdir():
                file.unlink()
