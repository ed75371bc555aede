"""Malformed inputs to cvxupdate.methods: the dynamic residual and the peer methods."""

from __future__ import annotations

import numpy as np

from cvxupdate.methods import (
    baruch,
    berman_nagy,
    count_new_nonzeros,
    dynamic_residual,
    kabe,
    sensitivity,
    white_maytum,
)
from tests.fuzz.mutations import (
    DATA,
    EIGENVALUES,
    HUGE_INT,
    ITERATION,
    KABE,
    TAM,
    TAM_DATA,
    TYPE_MUTATIONS,
    Case,
    Corpus,
    array_mutations,
    bound_mutations,
    index_mutations,
    matrix_mutations,
)


def cases(rng: np.random.Generator) -> list[Case]:
    corpus = Corpus()
    add = corpus.add
    # issue 18 class 10: truthy strings are not flags; class 5: 10**400 is no tolerance
    truthy = [("string-no", "no"), ("string-yes", "yes"), ("number", 0)]
    add("sensitivity", "shapes", truthy, lambda v: sensitivity(KABE.model, DATA, shapes=v))
    add("baruch", "orthogonalize_modes", truthy, lambda v: baruch(KABE.model, DATA, orthogonalize_modes=v))
    for option in ("tol", "residual_tol", "shape_weight", "damping", "n_modes", "max_iter"):
        add(
            "sensitivity",
            option,
            [("huge-int", HUGE_INT), ("bool", True)],
            lambda v, option=option: sensitivity(KABE.model, DATA, **{option: v}),
        )

    bound_cases = bound_mutations(rng)
    add("dynamic_residual", "model", TYPE_MUTATIONS, lambda v: dynamic_residual(v, TAM_DATA), "model")
    add("dynamic_residual", "data", TYPE_MUTATIONS, lambda v: dynamic_residual(TAM.model, v), "data")
    # (-1e308, 1e308) is legal, if odd: only the cvxpy path, which scales the bounds, must refuse it.
    legal = {"too-large"}
    add(
        "dynamic_residual",
        "bounds",
        [b for b in bound_cases if b[0] not in legal],
        lambda v: dynamic_residual(TAM.model, TAM_DATA, bounds=v),
        "bound",
    )
    add("dynamic_residual", "tol", ITERATION, lambda v: dynamic_residual(TAM.model, TAM_DATA, tol=v), "tol")
    add(
        "dynamic_residual",
        "max_iter",
        [*ITERATION, ("zero", 0), ("fraction", 2.5)],
        lambda v: dynamic_residual(TAM.model, TAM_DATA, max_iter=v),
        "max_iter",
    )

    # peer methods, consistency, strain energy, Monte Carlo (issue 3, issue 5)
    for name, function in (
        ("baruch", baruch),
        ("berman_nagy", berman_nagy),
        ("kabe", kabe),
        ("sensitivity", sensitivity),
    ):
        add(name, "model", TYPE_MUTATIONS, lambda v, f=function: f(v, DATA), "model")
        add(name, "data", TYPE_MUTATIONS, lambda v, f=function: f(KABE.model, v), "data")
    add("sensitivity", "bounds", bound_cases[:6], lambda v: sensitivity(KABE.model, DATA, bounds=v), "bound")
    add(
        "sensitivity",
        "max_iter",
        ITERATION,  # max_iter=0 is legal here: no step, converged=False
        lambda v: sensitivity(KABE.model, DATA, max_iter=v),
        "max_iter",
    )
    add("sensitivity", "tol", ITERATION, lambda v: sensitivity(KABE.model, DATA, tol=v), "tol")
    add(
        "sensitivity",
        "derivative",
        [("unknown", "exact"), ("none", None)],
        lambda v: sensitivity(KABE.model, DATA, derivative=v),
        "derivative",
    )
    add(
        "sensitivity",
        "shape_weight",
        [("nan", np.nan), ("negative", -1.0), ("string", "x")],
        lambda v: sensitivity(KABE.model, DATA, shape_weight=v),
        "shape_weight",
    )
    add("white_maytum", "model", TYPE_MUTATIONS, lambda v: white_maytum(v, EIGENVALUES, [0, 1]), "model")
    add(
        "white_maytum",
        "eigenvalues",
        array_mutations(EIGENVALUES, rng),
        lambda v: white_maytum(KABE.model, v, [0, 1]),
        "eigenvalues",
    )
    add(
        "white_maytum",
        "modes",
        index_mutations(np.array([0, 1]), 8),
        lambda v: white_maytum(KABE.model, EIGENVALUES, v),
        "modes",
    )
    add(
        "white_maytum",
        "exclude",
        [("unknown", ["k9"]), ("out-of-range", [6]), ("object", [object()])],
        lambda v: white_maytum(KABE.model, EIGENVALUES, [0, 1], exclude=v),
        "group",
    )
    # issue 18: count_new_nonzeros raised bare ValueError/TypeError or counted NaN as a new load path
    stiffness = KABE.model.stiffness().toarray()
    add("count_new_nonzeros", "reference", TYPE_MUTATIONS, lambda v: count_new_nonzeros(v, stiffness))
    add("count_new_nonzeros", "stiffness", TYPE_MUTATIONS, lambda v: count_new_nonzeros(stiffness, v))
    add(
        "count_new_nonzeros",
        "reference",
        matrix_mutations(stiffness, rng),
        lambda v: count_new_nonzeros(v, stiffness),
        "reference",
    )
    add(
        "count_new_nonzeros",
        "stiffness",
        matrix_mutations(stiffness, rng),
        lambda v: count_new_nonzeros(stiffness, v),
        "stiffness",
    )
    return corpus.cases
