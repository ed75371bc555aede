"""Malformed files for cvxupdate.io: matrices, measured modes, problem files, results (issue 7).

``test_files.py`` writes them and reads them back; every one must raise a package error naming the file.
"""

import json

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
}


def write_npz(folder):
    np.savez(folder / "two.npz", A=np.eye(2), B=np.eye(3))
    np.savez(folder / "cube.npz", A=np.ones((2, 2, 2)))
    np.savez(folder / "words.npz", A=np.array([["a", "b"], ["c", "d"]]))
    return ["two.npz", "two.npz#C", "cube.npz", "words.npz"]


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
]

#: Result files ``rebuild_model`` must refuse, naming the file.
RESULT_FILES = {
    "missing.json": None,
    "empty.json": "",
    "garbage.json": "not json",
    "list.json": "[1]",
    "other-schema.json": json.dumps({"schema": "something-else/1"}),
}
