"""Malformed inputs to cvxupdate._linalg: factorize."""

from __future__ import annotations

import numpy as np

import cvxupdate as cu
from tests.fuzz.mutations import (
    KABE,
    Case,
    Corpus,
    matrix_mutations,
)


def cases(rng: np.random.Generator) -> list[Case]:
    corpus = Corpus()
    add = corpus.add

    # large models (issue 6): factorization backends, assembly forms, generators, deformation form
    stiffness = KABE.model.stiffness()
    any_size = ("one-short", "one-long")  # an SPD matrix of any size can be factored
    factorizable = [m for m in matrix_mutations(stiffness.toarray(), rng) if not m[0].endswith(any_size)]
    add("factorize", "matrix", factorizable, cu.factorize, "matrix")
    add(
        "factorize",
        "matrix",
        [("singular", KABE.model.groups[0]), ("indefinite", -stiffness)],
        cu.factorize,
        "singular|positive|definite|pivot",
    )
    add(
        "factorize",
        "backend",
        [("unknown", "mumps"), ("none", None), ("number", 1)],
        lambda v: cu.factorize(stiffness, v),
        "backend",
    )
    add(
        "factorize",
        "labels",
        [("short", np.arange(3)), ("object", object())],
        lambda v: cu.factorize(stiffness, labels=v),
        "labels",
    )
    return corpus.cases
