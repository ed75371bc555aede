"""Malformed files for cvxupdate.io: matrices, measured modes, problem files, results (issue 7).

``test_files.py`` writes them and reads them back; every one must raise a package error naming the file.
"""

import io
import json
import zipfile

import numpy as np

import cvxupdate as cu
from tests.fuzz.mutations import HUGE_INT, Case, Corpus

#: The public readers these files exercise (the corpus's coverage counts them).
ENTRY_POINTS = ("read_matrix", "read_modes", "load_problem", "rebuild_model")


def cases(rng: np.random.Generator) -> list[Case]:
    """Malformed arguments to the API of cvxupdate.io (not files): DofLabels (issue 18 classes 5 and 10)."""
    corpus = Corpus()
    add = corpus.add
    nodes = [
        ("fraction", [1.5, 2.7]),  # class 10: not truncated to nodes 1, 2
        ("bool", [True, 2]),
        ("bool-array", np.ones(2, dtype=bool)),
        ("huge-int", [HUGE_INT, 1]),  # class 5
        ("uint64-overflow", np.array([2**63 + 5, 1], dtype=np.uint64)),
        ("strings", ["1", "2"]),
        ("object-strings", np.array(["1", "2"], dtype=object)),
        ("nan", [np.nan, 1.0]),
        ("complex", [1 + 1j, 2]),
        ("2-D", [[1, 2]]),
        ("none", None),
        ("object", object()),
        ("ragged", [[1], [1, 2]]),
        ("one-long", [1, 2, 3]),
    ]
    add("DofLabels", "nodes", nodes, lambda v: cu.DofLabels(v, [1, 1]), "nodes")
    components = [
        ("fraction", [1.5, 1]),
        ("bool", [True, True]),
        ("huge-int", [HUGE_INT, 1]),
        ("zero", [0, 1]),
        ("seven", [7, 1]),
        ("strings", ["x", "y"]),
    ]
    add("DofLabels", "components", components, lambda v: cu.DofLabels([1, 2], v), "component")
    add("DofLabels", "nodes", [("repeated-label", [1, 1])], lambda v: cu.DofLabels(v, [1, 1]), "labels both")
    # class 10: a truthy string is not a flag (verify="no" used to verify)
    truthy = [("string-no", "no"), ("string-yes", "yes"), ("number", 0)]
    add("rebuild_model", "verify", truthy, lambda v: cu.rebuild_model("result.json", verify=v))
    return corpus.cases


MATRIX_FILES = {
    "missing.mtx": None,
    "empty.mtx": "",
    "garbage.mtx": "this is not a matrix\n1 2 3\n",
    "truncated.mtx": "%%MatrixMarket matrix coordinate real general\n3 3 4\n1 1 1.0\n",
    "nan.mtx": "%%MatrixMarket matrix array real general\n2 2\n1.0\nnan\nnan\n1.0\n",
    "complex.mtx": "%%MatrixMarket matrix coordinate complex general\n2 2 1\n1 1 1.0 2.0\n",
    "unknown.txt": "1 0\n0 1\n",
    "garbage.npz": "not a zip archive",
    "garbage.op4": "not an op4 file\n",
    # issue 18, class 7: no values, read as ones before
    "pattern.mtx": "%%MatrixMarket matrix coordinate pattern symmetric\n2 2 2\n1 1\n2 2\n",
    # issue 18, class 6: a header that declares more than the file holds (29.8 GiB allocated before)
    "huge-header.mtx": "%%MatrixMarket matrix coordinate real general\n4000000000 4000000000 1\n1 1 1.0\n",
    "huge-dense-header.mtx": "%%MatrixMarket matrix array real general\n4000000000 4000000000\n1.0\n",
    "huge-entries.mtx": "%%MatrixMarket matrix coordinate real general\n4 4 4000000000\n1 1 1.0\n",
}


def write_npz(folder):
    np.savez(folder / "two.npz", A=np.eye(2), B=np.eye(3))
    np.savez(folder / "cube.npz", A=np.ones((2, 2, 2)))
    np.savez(folder / "words.npz", A=np.array([["a", "b"], ["c", "d"]]))
    # issue 18, class 6: object arrays, a corrupt member, forged save_npz archives and headers
    np.savez(folder / "one.npz", A=np.eye(2))
    np.savez(folder / "objects.npz", A=np.array([1.0, None], dtype=object))
    raw = bytearray((folder / "two.npz").read_bytes())
    raw[120:140] = b"x" * 20
    (folder / "corrupt.npz").write_bytes(bytes(raw))
    np.savez(folder / "fake-sparse.npz", format=np.array("csr"), shape=np.array([2, 2]), data=np.array([1.0]))
    np.savez(
        folder / "huge-sparse.npz",
        format=np.array("coo"),
        shape=np.array([4_000_000_000, 4_000_000_000]),
        data=np.array([1.0]),
        row=np.array([0]),
        col=np.array([0]),
    )
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False, "shape": (40000, 40000)})
    with zipfile.ZipFile(folder / "forged.npz", "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("A.npy", header.getvalue() + b"0" * 80)
    for flag, name in ((0x1, "encrypted.npz"), (0x20, "patched.npz")):  # zip flags zipfile cannot read
        raw = bytearray((folder / "one.npz").read_bytes())
        for signature, offset in ((b"PK\x03\x04", 6), (b"PK\x01\x02", 8)):  # local and central headers
            at = raw.find(signature)
            while at >= 0:
                flags = int.from_bytes(raw[at + offset : at + offset + 2], "little") | flag
                raw[at + offset : at + offset + 2] = flags.to_bytes(2, "little")
                at = raw.find(signature, at + 1)
        (folder / name).write_bytes(bytes(raw))
    np.save(folder / "single.npy", np.eye(2))
    (folder / "single.npy").replace(folder / "single.npz")
    return ["two.npz", "two.npz#C", "cube.npz", "words.npz", *NPZ_FILES]


#: The .npz files of issue 18 that ``write_npz`` writes.
NPZ_FILES = [
    "objects.npz", "corrupt.npz", "fake-sparse.npz", "huge-sparse.npz", "forged.npz", "single.npz",
    "encrypted.npz",
    "patched.npz",
]  # fmt: skip


def write_uff(folder, data, labels):
    """UFF files of issue 18, class 7, that were read silently wrong: one mode fewer, imaginary parts dropped."""
    import pyuff

    from cvxupdate.io import write_modes_uff

    text = write_modes_uff(folder / "whole.uff", data, labels).read_text()
    (folder / "truncated.uff").write_text(text[: text.rindex("    -1") - 100])
    (folder / "cut-in-delimiter.uff").write_text(text[: text.rindex("    -1") + 4])
    writer = pyuff.UFF(str(folder / "complex.uff"))
    write = getattr(writer, "write_datasets", None) or writer.write_sets  # pyuff 2.8 renames write_sets
    for k in range(data.n_modes):
        shape = np.asarray(data.shapes[:, k], dtype=complex) * (1 + 0.5j)
        write(
            pyuff.prepare_55(
                model_type=1, id1="x", id2="NONE", id3="NONE", id4="NONE", id5="NONE", analysis_type=2, data_ch=2,
                spec_data_type=8, data_type=5, n_data_per_node=3, node_nums=labels.nodes[: data.n_rows], load_case=1,
                mode_n=k + 1, modal_m=0.0, freq=float(data.frequencies_hz[k]), modal_damp_vis=0.0,
                modal_damp_his=0.0, r1=shape, r2=np.zeros_like(shape), r3=np.zeros_like(shape),
            ),
            mode="add",
        )  # fmt: skip
    return ["truncated.uff", "cut-in-delimiter.uff", "complex.uff"]


#: Folder and file names with '#' that hold a valid problem (issue 18, class 13): '#KEY'
#: picks an array only at the end of a file name that does not exist as it is.
HASH_FOLDERS = ["run#1", "a#b#c", "#"]


MODE_FILES = {
    "empty.csv": "",
    "unit.csv": "frequency_khz,1.0\n0.5\n1.0\n",
    "header.csv": "eigenvalue_rad2_s2,one\n0.5\n1.0\n",
    "ragged.csv": "eigenvalue_rad2_s2,1.0,2.0\n0.5,1.0\n1.0\n",
    "nan.csv": "eigenvalue_rad2_s2,1.0\nnan\n1.0\n",
    "negative.csv": "frequency_hz,-1.0\n0.5\n1.0\n",
    "dof-repeated.csv": "eigenvalue_rad2_s2,1.0\n0,0.5\n0,1.0\n",
    "dof-fraction.csv": "eigenvalue_rad2_s2,1.0\n0.5,0.5\n1,1.0\n",
    "number-words.csv": "eigenvalue_rad2_s2,1.0\nhalf\none\n",
    "garbage.uff": "not a universal file\n",
    # issue 18, class 6: bytes that are not UTF-8, and a cell beyond csv's field size limit
    "not-utf8.csv": b"eigenvalue_rad2_s2,1.0\n0.5\xff\n1.0\n",
    "huge-cell.csv": "eigenvalue_rad2_s2,1.0\n" + '"' + "1" * 200_000 + '"\n1.0\n',
    "unknown.txt": "eigenvalue_rad2_s2,1.0\n0.5\n1.0\n",
}

#: (label, the text in problem.toml to replace, its replacement)
TOML_MUTATIONS = [
    ("not-toml", "[model]", "[model"),
    ("no-mass", 'mass = "M.mtx"\n', ""),
    ("missing-matrix-file", 'mass = "M.mtx"', 'mass = "nothing.mtx"'),
    ("mass-not-a-string", 'mass = "M.mtx"', "mass = 3"),
    ("unknown-key", "[model]\n", "[model]\nstiffnes = 1\n"),
    ("unknown-table", "[data]\n", "[dat]\n"),
    ("nominal-string", "nominal = 40.0", 'nominal = "forty"'),
    ("nominal-nan", "nominal = 40.0", "nominal = nan"),
    ("group-without-name", 'name = "k1"\n', ""),
    ("duplicate-group", 'name = "k2"', 'name = "k1"'),
    ("modes-missing", 'modes = "modes.csv"', 'modes = "none.csv"'),
    ("test-dofs-out-of-range", "test_dofs = [1, 4, 5, 6, 7]", "test_dofs = [1, 4, 5, 6, 70]"),
    ("test-dofs-repeated", "test_dofs = [1, 4, 5, 6, 7]", "test_dofs = [1, 4, 5, 6, 6]"),
    ("test-dofs-short", "test_dofs = [1, 4, 5, 6, 7]", "test_dofs = [1, 4, 5, 6]"),
    ("unknown-method", 'method = "cvxpy"', 'method = "magic"'),
    ("unknown-reduction", 'reduction = "guyan"', 'reduction = "gyuan"'),
    ("bounds-not-a-pair", 'bounds = [0.0, "inf"]', "bounds = [0.0]"),
    ("bounds-inverted", 'bounds = [0.0, "inf"]', "bounds = [100.0, 1.0]"),
    ("bounds-word", 'bounds = [0.0, "inf"]', 'bounds = ["zero", "inf"]'),
    # issue 18, class 5: integers beyond TOML's 64 bits, wherever they stand
    ("huge-int-nominal", "nominal = 40.0", "nominal = 4" + "0" * 400),
    ("huge-int-test-dof", "test_dofs = [1, 4, 5, 6, 7]", "test_dofs = [1, 4, 5, 6, 7" + "0" * 400 + "]"),
    ("huge-int-bound", 'bounds = [0.0, "inf"]', "bounds = [0, 1" + "0" * 400 + "]"),
    ("huge-int-option", 'method = "cvxpy"', 'method = "cvxpy"\ntol = 1' + "0" * 400),
    ("huge-int-iterations", 'method = "cvxpy"', 'method = "cvxpy"\nmax_iter = -1' + "0" * 400),
    # issue 18, class 8: [update] values that `cvxupdate check` passed (the last two: cvxpy tracebacks in run)
    ("lam-word", 'method = "cvxpy"', 'method = "cvxpy"\nregularization = "tikhonov"\nlam = "bogus"'),
    ("tol-negative", 'method = "cvxpy"', 'method = "cvxpy"\ntol = -1'),
    ("iterate-word", 'method = "cvxpy"', 'method = "cvxpy"\niterate = "yes"'),
    ("weights-word", 'method = "cvxpy"', 'method = "cvxpy"\nweights = "heavy"'),
    ("psd-word", 'method = "cvxpy"', 'method = "cvxpy"\npsd = "maybe"'),
    ("solver-method", 'method = "cvxpy"', 'method = "cvxpy"\nsolver_options = {method = "bogus"}'),
    ("solver-gp", 'method = "cvxpy"', 'method = "cvxpy"\nsolver_options = {gp = true}'),
    ("solver-unknown", 'method = "cvxpy"', 'method = "cvxpy"\nsolver_options = {tol_gap = 1e-9}'),
    # issue 18, class 2: a problem file decided where results were written
    ("output-absolute", "[update]\n", '[output]\ndir = "/tmp/results"\n[update]\n'),
    ("output-parent", "[update]\n", '[output]\ndir = "../.."\n[update]\n'),
    ("output-out-and-back", "[update]\n", '[output]\ndir = "results/../../x"\n[update]\n'),
    ("output-itself", "[update]\n", '[output]\ndir = "."\n[update]\n'),
    ("output-drive", "[update]\n", '[output]\ndir = "C:\\\\results"\n[update]\n'),
    # issue 18, class 6: not UTF-8 (a Latin-1 file name)
    ("not-utf8", 'mass = "M.mtx"', b'mass = "M\xe4.mtx"'),
]

#: DOF label files (``[model] dofs``, ``read_labels``) that must raise a ModelError naming the file.
LABEL_FILES = {
    "not-utf8-labels.csv": b"node,component\n1,1\n\xff\xfe,2\n",
    "huge-cell-labels.csv": "1," + "1" * 200_000 + "\n",
    "missing-labels.csv": None,
}

#: Result files ``rebuild_model`` must refuse, naming the file.
RESULT_FILES = {
    "missing.json": None,
    "empty.json": "",
    "garbage.json": "not json",
    "list.json": "[1]",
    "other-schema.json": json.dumps({"schema": "something-else/1"}),
    # issue 18, class 6
    "no-model.json": json.dumps({"schema": "cvxupdate-result/1"}),
    "deep.json": "[" * 100_000 + "]" * 100_000,
    "not-utf8.json": b'{"schema": "cvxupdate-result/1\xff"}',
}


#: (label, where in a real result.json, the value put there; None deletes the key): ``rebuild_model``
#: must refuse each with a ModelError naming the key (issue 18, class 6).
RESULT_MUTATIONS = [
    ("no-groups", ("model", "groups"), None),
    ("groups-empty", ("model", "groups"), []),
    ("groups-object", ("model", "groups"), {"k1": 1.0}),
    ("group-number", ("model", "groups", 0), 1.0),
    ("theta-missing", ("model", "groups", 0, "theta"), None),
    ("theta-word", ("model", "groups", 0, "theta"), "forty"),
    ("theta-list", ("model", "groups", 0, "theta"), [1.0]),
    ("theta-bool", ("model", "groups", 0, "theta"), True),
    ("theta-inf", ("model", "groups", 0, "theta"), float("inf")),
    ("name-number", ("model", "groups", 0, "name"), 3),
    ("mass-missing", ("model", "mass"), None),
    ("mass-string", ("model", "mass"), "M.mtx"),
    ("file-number", ("model", "mass", "file"), 3),
    ("sha-missing", ("model", "mass", "sha256"), None),
    ("fixed-list", ("model", "fixed"), [1]),
]
