"""Malformed inputs to cvxupdate.model.

ParameterizedModel and its methods, assemble and the elements, free_dofs, from_deformations.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

import cvxupdate as cu
from cvxupdate._defaults import COMPACT_GROUPS_LIMIT
from cvxupdate.elements import Bar, Spring, assemble, free_dofs, from_deformations
from tests.fuzz.mutations import (
    GROUPS,
    HUGE_INT,
    KABE,
    MASS,
    NAMES,
    NOMINAL,
    TYPE_MUTATIONS,
    Case,
    Corpus,
    Custom,
    StringFrame,
    array_mutations,
    baseline_model,
    index_mutations,
    matrix_mutations,
    object_strings,
)


def cases(rng: np.random.Generator) -> list[Case]:
    corpus = Corpus()
    add = corpus.add

    # ParameterizedModel and its methods
    add("ParameterizedModel", "mass", matrix_mutations(MASS, rng), lambda v: baseline_model(mass=v))
    add(
        "ParameterizedModel",
        "groups",
        matrix_mutations(GROUPS[2], rng),
        lambda v: baseline_model(groups=[*GROUPS[:2], v, *GROUPS[3:]]),
    )
    add("ParameterizedModel", "groups", TYPE_MUTATIONS[:-1], lambda v: baseline_model(groups=v))
    add(
        "ParameterizedModel",
        "groups",
        [("empty", []), ("all-zero", [np.zeros((8, 8))] * 6)],
        lambda v: baseline_model(groups=v),
    )
    add("ParameterizedModel", "nominal", array_mutations(NOMINAL, rng), lambda v: baseline_model(nominal=v))
    add("ParameterizedModel", "fixed", matrix_mutations(GROUPS[0], rng), lambda v: baseline_model(fixed=v))
    add(
        "ParameterizedModel",
        "names",
        [
            ("string", "k1"),
            ("short", NAMES[:-1]),
            ("repeated", ["k"] * 6),
            ("numbers", list(range(6))),
            ("empty", [""] * 6),
            ("object", object()),
        ],
        lambda v: baseline_model(names=v),
    )
    not_psd = np.array(MASS)
    not_psd[0, 1] = not_psd[1, 0] = 1.0
    add(
        "ParameterizedModel",
        "mass",
        [("negative", -MASS), ("zero", 0 * MASS), ("not-psd", not_psd)],
        lambda v: baseline_model(mass=v),
    )
    add("ParameterizedModel.stiffness", "theta", array_mutations(NOMINAL, rng), KABE.model.stiffness)
    add("ParameterizedModel.stiffness", "theta", [("overflow", np.full(6, 1.7e308))], KABE.model.stiffness, "overflow")
    add("ParameterizedModel.with_nominal", "theta", array_mutations(NOMINAL, rng), KABE.model.with_nominal)
    add(
        "ParameterizedModel.group_index",
        "group",
        [("unknown", "k9"), ("float", 1.0), ("bool", True), ("range", 6), ("none", None)],
        KABE.model.group_index,
    )

    # assemble, elements, free_dofs
    springs = cu.problems.kabe_springs()
    nominal_map = dict(zip(NAMES, NOMINAL, strict=True))
    add(
        "assemble", "masses", array_mutations(np.ones(8), rng, shape=False), lambda v: assemble(springs, v, nominal_map)
    )
    add("assemble", "masses", [("short", np.ones(3))], lambda v: assemble(springs, v, nominal_map), "DOF")
    add(
        "assemble",
        "nominal",
        [
            ("list", NOMINAL),
            ("none", None),
            ("nan", {**nominal_map, "k3": np.nan}),
            ("string", {**nominal_map, "k3": "x"}),
            ("missing", dict(list(nominal_map.items())[:-1])),
        ],
        lambda v: assemble(springs, np.ones(8), v),
        "nominal",
    )
    add(
        "assemble",
        "elements",
        [("none", None), ("number", 3.0), ("objects", [object()]), ("strings", ["spring"])],
        lambda v: assemble(v, np.ones(8), nominal_map),
        "element",
    )
    add(
        "assemble",
        "Spring",
        [
            ("dof-out-of-range", Spring("k1", 8)),
            ("dof-negative", Spring("k1", -1)),
            ("dof-fraction", Spring("k1", 0.5)),
            ("dof-string", Spring("k1", "0")),
            ("self-loop", Spring("k1", 2, 2)),
            ("scale-nan", Spring("k1", 0, scale=np.nan)),
            ("scale-string", Spring("k1", 0, scale="x")),
            ("group-unknown", Spring("k9", 0)),
            ("group-list", Spring(["k1"], 0)),
        ],
        lambda v: assemble([*springs, v], np.ones(8), nominal_map),
        "element",
    )
    add(
        "assemble",
        "Element.deformation",
        [
            ("not-a-triple", None),
            ("dofs-out-of-range", ([0, 8], [[1.0, -1.0]], [1.0])),
            ("B-wrong-width", ([0, 1], [[1.0, -1.0, 0.0]], [1.0])),
            ("B-nan", ([0, 1], [[1.0, np.nan]], [1.0])),
            ("k-wrong-length", ([0, 1], [[1.0, -1.0]], [1.0, 2.0])),
            ("k-complex", ([0, 1], [[1.0, -1.0]], [1.0j])),
        ],
        lambda v: assemble([*springs, Custom(v)], np.ones(8), nominal_map),
        "element",
    )
    add(
        "assemble",
        "Bar",
        [("no-coordinates", Bar("k1", 0, 1)), ("zero-length", Bar("k1", 0, 2)), ("node-out-of-range", Bar("k1", 0, 9))],
        lambda v: assemble(
            [v], np.ones(4), {"k1": 1.0}, coordinates=None if v.b == 1 else [[0.0], [1.0], [0.0], [2.0]]
        ),
        "element",
    )
    add(
        "assemble",
        "coordinates",
        array_mutations(np.array([[0.0], [1.0], [2.0], [3.0]]), rng, shape=False),
        lambda v: assemble([Bar("k1", 0, 1)], np.ones(4), {"k1": 1.0}, coordinates=v),
    )
    add(
        "assemble",
        "coordinates",
        [("wrong-count", [[0.0], [1.0]])],
        lambda v: assemble([Bar("k1", 0, 1)], np.ones(4), {"k1": 1.0}, coordinates=v),
        "DOF",
    )
    add(
        "assemble",
        "constrained",
        [m for m in index_mutations(np.array([0, 1]), 8) if m[0] != "repeated"],
        lambda v: assemble(springs, np.ones(8), nominal_map, constrained=v),
    )
    add(
        "free_dofs",
        "constrained",
        [m for m in index_mutations(np.array([0, 1]), 8) if m[0] != "repeated"] + [("number", 3.0)],
        lambda v: free_dofs(8, v),
    )

    chain = sp.csr_array(np.array([[1.0, 0.0, 0.0], [-1.0, 1.0, 0.0], [0.0, -1.0, 1.0]]))
    good = {"a": (chain, np.ones(3))}
    add(
        "from_deformations",
        "masses",
        array_mutations(np.ones(3), rng, shape=False),
        lambda v: from_deformations(v, good, {"a": 1.0}),
        "masses",
    )
    add(
        "from_deformations",
        "deformations",
        [
            ("missing", {}),
            ("k-short", {"a": (chain, np.ones(2))}),
            ("k-nan", {"a": (chain, np.array([1.0, np.nan, 1.0]))}),
            ("B-nan", {"a": (sp.csr_array(np.where(chain.toarray() == 1.0, np.nan, 0.0)), np.ones(3))}),
            ("B-wrong-width", {"a": (chain[:, :2], np.ones(3))}),
            ("not-a-pair", {"a": chain}),
            ("string", "a"),
        ],
        lambda v: from_deformations(np.ones(3), v, {"a": 1.0}),
        "deformation|group|B|k",
    )

    # issue 18 class 4: object arrays and data frames of strings are refused, never parsed
    for argument, valid in (("mass", MASS), ("nominal", NOMINAL)):
        add(
            "ParameterizedModel",
            argument,
            [("object-strings", object_strings(valid)), ("string-frame", StringFrame(valid))],
            lambda v, argument=argument: baseline_model(**{argument: v}),
            "str|not a number",
        )
    add(
        "ParameterizedModel",
        "groups",
        [("object-strings", [object_strings(GROUPS[0]), *GROUPS[1:]])],
        lambda v: baseline_model(groups=v),
        "groups[0]",
    )
    # ... also on the compact many-group path (p (n + 1) > COMPACT_GROUPS_LIMIT), which casts without warning
    n = 2001
    unit = sp.eye_array(n, format="csr")
    many = COMPACT_GROUPS_LIMIT // (n + 1) + 1
    add(
        "ParameterizedModel",
        "groups",
        [("compact-complex", sp.csr_array(unit * (1 + 1j))), ("compact-bool", sp.csr_array(unit, dtype=bool))],
        lambda v: cu.ParameterizedModel(unit, [v] + [unit] * (many - 1), np.ones(many)),
        "groups[0]",
    )
    # class 5: an integer no float holds, inside any array
    add(
        "ParameterizedModel",
        "mass",
        [("huge-int", [[HUGE_INT, *MASS[0, 1:].tolist()], *MASS[1:].tolist()])],
        lambda v: baseline_model(mass=v),
        "mass",
    )
    add("ParameterizedModel", "nominal", [("huge-int", [HUGE_INT, *NOMINAL[1:]])], lambda v: baseline_model(nominal=v))
    add("ParameterizedModel.group_index", "group", [("huge-int", HUGE_INT)], KABE.model.group_index, "group")
    return corpus.cases
