"""Malformed inputs to cvxupdate.modal: ModalData, its constructors and methods, normal_modes."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

import cvxupdate as cu
from tests.fuzz.mutations import (
    DATA,
    EIGENVALUES,
    HUGE_INT,
    KABE,
    NOMINAL,
    SHAPES,
    TYPE_MUTATIONS,
    Case,
    Corpus,
    StringFrame,
    array_mutations,
    baseline_modal,
    index_mutations,
    object_strings,
)


def cases(rng: np.random.Generator) -> list[Case]:
    corpus = Corpus()
    add = corpus.add

    # ModalData, its constructors and methods
    add("ModalData", "shapes", array_mutations(SHAPES, rng, shape=False), lambda v: baseline_modal(shapes=v))
    add(
        "ModalData",
        "shapes",
        [("zero-mode", np.c_[SHAPES[:, :1], np.zeros(8)]), ("empty", np.empty((8, 0)))],
        lambda v: baseline_modal(shapes=v),
    )
    add("ModalData", "eigenvalues", array_mutations(EIGENVALUES, rng), lambda v: baseline_modal(eigenvalues=v))
    add(
        "ModalData",
        "eigenvalues",
        [("zero", [0.0, EIGENVALUES[1]]), ("negative", -EIGENVALUES)],
        lambda v: baseline_modal(eigenvalues=v),
    )
    ok_for_data = {"out-of-range"}  # ModalData alone does not know the model's size
    dof_cases = [m for m in index_mutations(np.arange(8), 8) if m[0] not in ok_for_data]
    add("ModalData", "dofs", dof_cases, lambda v: baseline_modal(dofs=v))
    add("ModalData", "dofs", [("one-short", np.arange(7))], lambda v: baseline_modal(dofs=v))
    add(
        "ModalData.from_hz",
        "frequencies_hz",
        array_mutations(np.sqrt(EIGENVALUES) / 6.28, rng, shape=False),
        lambda v: cu.ModalData.from_hz(SHAPES, v),
    )
    add(
        "ModalData.from_hz",
        "frequencies_hz",
        [("negative", [-1.0, 2.0]), ("overflow", [1e300, 2.0])],
        lambda v: cu.ModalData.from_hz(SHAPES, v),
    )
    for name, build in (("from_hz", cu.ModalData.from_hz), ("from_omega", cu.ModalData.from_omega)):
        add(
            f"ModalData.{name}",
            "length",
            [("one-short", [1.0]), ("one-long", [1.0, 2.0, 3.0])],
            lambda v, build=build: build(SHAPES, v),
            "entries",
        )
    add(
        "ModalData.from_omega",
        "omega",
        array_mutations(np.sqrt(EIGENVALUES), rng, shape=False),
        lambda v: cu.ModalData.from_omega(SHAPES, v),
    )
    add(
        "ModalData.from_omega",
        "omega",
        [("zero", [0.0, 2.0]), ("overflow", [1e200, 2.0])],
        lambda v: cu.ModalData.from_omega(SHAPES, v),
    )
    add("ModalData.select", "modes", [*index_mutations(np.array([0, 1]), 2), ("empty", [])], DATA.select)
    add("ModalData.at_dofs", "dofs", index_mutations(np.array([1, 4, 5]), 8), DATA.at_dofs)
    add(
        "ModalData.model_dofs",
        "n_dof",
        [("string", "8"), ("array", np.arange(8)), ("float", 8.5), ("bool", True)],
        DATA.model_dofs,
        "n_dof",
    )
    add("ModalData.model_dofs", "n_dof", [("fewer", 7), ("more", 9)], DATA.model_dofs, "DOFs")
    add(
        "ModalData.model_dofs",
        "n_dof",
        [("out-of-range", 4)],
        cu.ModalData(SHAPES[:5], EIGENVALUES, dofs=[0, 1, 2, 3, 6]).model_dofs,
        "dofs",
    )

    # normal_modes
    add("normal_modes", "model", TYPE_MUTATIONS, cu.normal_modes)
    add("normal_modes", "theta", array_mutations(NOMINAL, rng), lambda v: cu.normal_modes(KABE.model, v))
    add(
        "normal_modes",
        "n_modes",
        [("zero", 0), ("too-many", 9), ("fraction", 2.5), ("string", "2"), ("bool", True), ("negative", -1)],
        lambda v: cu.normal_modes(KABE.model, n_modes=v),
    )
    massless = cu.ParameterizedModel(np.diag([1.0, 0.0]), [np.eye(2)], [1.0])
    free_free = cu.ParameterizedModel(np.eye(2), [np.array([[1.0, -1.0], [-1.0, 1.0]])], [1.0])
    add("normal_modes", "model", [("massless", massless)], cu.normal_modes, "mass")
    large = cu.ParameterizedModel(sp.eye_array(2001).tocsr(), [sp.eye_array(2001).tocsr()], [1.0])
    add(
        "normal_modes",
        "n_modes",
        [("all-of-a-large-model", None), ("n", 2001)],
        lambda v: cu.normal_modes(large, n_modes=v),
    )
    add("normal_modes", "model", [("free-free", free_free)], cu.normal_modes, "rigid-body")

    # issue 18 class 4: object arrays and data frames of strings are refused, never parsed
    for argument, valid in (("shapes", SHAPES), ("eigenvalues", EIGENVALUES)):
        add(
            "ModalData",
            argument,
            [("object-strings", object_strings(valid)), ("string-frame", StringFrame(valid))],
            lambda v, argument=argument: baseline_modal(**{argument: v}),
            "str|not a number",
        )
    # class 5: integers no float holds
    add(
        "ModalData",
        "shapes",
        [("huge-int", [[HUGE_INT, 0.0], *SHAPES[1:].tolist()])],
        lambda v: baseline_modal(shapes=v),
    )
    add("ModalData", "eigenvalues", [("huge-int", [HUGE_INT, 1.0])], lambda v: baseline_modal(eigenvalues=v))
    add(
        "normal_modes",
        "n_modes",
        [("huge-int", HUGE_INT), ("int64-overflow", 2**63 + 5)],
        lambda v: cu.normal_modes(KABE.model, n_modes=v),
    )
    # class 11: a uint64 DOF above int64 is reported as it is, not wrapped to a negative number
    add(
        "ModalData",
        "dofs",
        [("uint64-overflow", np.array([*range(7), 2**63 + 5], dtype=np.uint64))],
        lambda v: baseline_modal(dofs=v),
        "9223372036854775813",
    )
    add("ModalData", "dofs", [("huge-int", [*range(7), HUGE_INT])], lambda v: baseline_modal(dofs=v))
    return corpus.cases
