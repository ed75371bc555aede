"""Malformed inputs to cvxupdate.reduction: Guyan, IRS and SEREP, the Reduction object, the expansions."""

from __future__ import annotations

import numpy as np

import cvxupdate as cu
from tests.fuzz.mutations import (
    GUYAN,
    MASS,
    TAM,
    TAM_DATA,
    TEST_DOFS,
    TYPE_MUTATIONS,
    Case,
    Corpus,
    array_mutations,
    index_mutations,
    matrix_mutations,
)


def cases(rng: np.random.Generator) -> list[Case]:
    corpus = Corpus()
    add = corpus.add

    # reductions
    add("guyan", "model", TYPE_MUTATIONS, lambda v: cu.guyan(v, TEST_DOFS))
    add("guyan", "dofs", [*index_mutations(TEST_DOFS, 8), ("empty", [])], lambda v: cu.guyan(TAM.model, v))
    add(
        "guyan", "theta", array_mutations(np.array(TAM.model.nominal), rng), lambda v: cu.guyan(TAM.model, TEST_DOFS, v)
    )
    add(
        "Reduction",
        "kind",
        [("none", None), ("number", 1), ("empty", "")],
        lambda v: cu.Reduction(v, [0, 1], np.eye(8)[:, :2]),
    )
    add(
        "Reduction",
        "dofs",
        [m for m in index_mutations(np.array([0, 1]), 8) if m[0] != "out-of-range"],
        lambda v: cu.Reduction("custom", v, np.eye(8)[:, :2]),
    )
    add("Reduction", "transform", array_mutations(np.eye(8)[:, :2], rng), lambda v: cu.Reduction("custom", [0, 1], v))
    add("Reduction.expand", "shapes", array_mutations(TAM_DATA.shapes, rng), GUYAN.expand)
    add("Reduction.project", "vectors", array_mutations(np.ones((8, 2)), rng), GUYAN.project)
    add("Reduction.apply", "matrix", matrix_mutations(MASS, rng), GUYAN.apply)
    add(
        "Reduction.reduced_model",
        "model",
        [*TYPE_MUTATIONS, ("other-size", cu.ParameterizedModel(np.eye(2), [np.eye(2)], [1.0]))],
        GUYAN.reduced_model,
        "model",
    )

    # reductions, expansions, identifiability, dynamic residual, iterated TAM (issue 4)
    for name in ("irs", "serep"):
        function = getattr(cu, name)
        add(name, "model", TYPE_MUTATIONS, lambda v, f=function: f(v, TEST_DOFS), "model")
        add(
            name, "dofs", [*index_mutations(TEST_DOFS, 8), ("empty", [])], lambda v, f=function: f(TAM.model, v), "dofs"
        )
        add(
            name,
            "theta",
            array_mutations(np.array(TAM.model.nominal), rng),
            lambda v, f=function: f(TAM.model, TEST_DOFS, v),
            "theta",
        )
    add(
        "serep",
        "n_modes",
        [("zero", 0), ("above-r", 6), ("fraction", 2.5), ("string", "2"), ("bool", True)],
        lambda v: cu.serep(TAM.model, TEST_DOFS, n_modes=v),
        "n_modes",
    )
    for name in ("expand_guyan", "expand_serep", "expand_dynamic"):
        function = getattr(cu, name)
        add(name, "model", TYPE_MUTATIONS, lambda v, f=function: f(v, TAM_DATA), "model")
        add(name, "data", TYPE_MUTATIONS, lambda v, f=function: f(TAM.model, v), "data")
        add(
            name,
            "theta",
            array_mutations(np.array(TAM.model.nominal), rng),
            lambda v, f=function: f(TAM.model, TAM_DATA, v),
            "theta",
        )

    add(
        "guyan",
        "backend",
        [("unknown", "mumps"), ("none", None)],
        lambda v: cu.guyan(TAM.model, TEST_DOFS, backend=v),
        "backend",
    )
    return corpus.cases
